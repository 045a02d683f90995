//! The discounted LQG tracker on the state augmented with the reference generator.
//!
//! Z = [z; r], A_aug = diag(A, F), B_aug = [B G; 0], e = C_aug Z with C_aug = [C, -H]. The
//! discount e^{-gamma t} is absorbed by shifting A_aug by -gamma/2 I (paper eqs. 17-22), giving
//! the ARE A_g' P + P A_g - P S_aug P + Q~ = 0 with Q~ = C_aug' Q C_aug.
//!
//! The reference modes cannot be controlled, so the ARE is solved by blocks: the plant CARE for
//! P11, a Sylvester equation (A_g - S P11)' P12 + P12 F_g = C' Q H for the coupling, and a
//! Lyapunov equation F_g' P22 + P22 F_g + H'QH - P12' S P12 = 0 for the reference block.

use crate::solvers::dense::{complex_inverse, mul, symmetric_eigen, symmetric_eigenvalues, view};
use crate::solvers::{lyap, sylvester, sylvester_verified, CareFamily, SmallSide, SolveError};
use crate::{Design, Reference};
use esaa_model::Lti;
use nalgebra::{Complex, DMatrix, DVector};

/// One design: plant, reference, weights. Solving it for an actuator set gives the gain.
#[derive(Clone, Debug)]
pub struct TrackingProblem {
    /// The plant CAREs A_g' P11 + P11 A_g - P11 S P11 + C' Q C = 0, one per actuator set.
    plant: CareFamily,
    /// F_g in real Schur form and, per block shift s, (A_g' + s I)^-1: see [`Self::p12`].
    reference_side: Option<(SmallSide, Vec<ShiftedInverse>)>,
    a_g: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    f_g: DMatrix<f64>,
    h: DMatrix<f64>,
    q: f64,
    r: f64,
}

/// M^-1 and B' M^-1 for M = A_g' + s I, one shift s of F_g.
#[derive(Clone, Debug)]
struct ShiftedInverse {
    inv: DMatrix<Complex<f64>>,
    b_inv: DMatrix<Complex<f64>>,
}

/// The tracker for one actuator set.
#[derive(Clone, Debug)]
pub struct Tracker {
    /// Active actuators, 0-based, ascending.
    pub set: Vec<usize>,
    pub p11: DMatrix<f64>,
    pub p12: DMatrix<f64>,
    pub p22: DMatrix<f64>,
    /// u = -K Z, K (n x (4n + p)) with zero rows for inactive actuators.
    pub gain: DMatrix<f64>,
    /// J*(G) = Tr(Q~ P) + Tr(P B~ R^-1 B~' P), the paper's performance cost.
    pub cost: f64,
    /// Tr(Q~ P), the tracking part of `cost`: a lower bound on the cost of every subset of the
    /// set, since P only grows as actuators are removed and Q~ ≥ 0.
    pub tracking: f64,
    /// Relative residual of the plant CARE.
    pub residual: f64,
}

impl TrackingProblem {
    /// Bytes of the matrices it keeps between solves: what a controller that re-solves it
    /// (the thermal mode) holds for it.
    pub fn held_bytes(&self) -> usize {
        let real = |m: &DMatrix<f64>| m.len() * std::mem::size_of::<f64>();
        let complex = |m: &DMatrix<Complex<f64>>| m.len() * std::mem::size_of::<Complex<f64>>();
        let side = self.reference_side.as_ref().map_or(0, |(small, shifted)| {
            small.held_bytes()
                + shifted
                    .iter()
                    .map(|s| complex(&s.inv) + complex(&s.b_inv))
                    .sum::<usize>()
        });
        let own = [&self.a_g, &self.b, &self.c, &self.f_g, &self.h];
        self.plant.held_bytes() + side + own.into_iter().map(real).sum::<usize>()
    }

    pub fn new(lti: &Lti, reference: &Reference, design: &Design) -> Self {
        let shift = design.gamma / 2.0;
        let ns = lti.states();
        let p = reference.dim();
        let a_g = &lti.a - DMatrix::identity(ns, ns) * shift;
        let plant = CareFamily::with_factor(a_g.clone(), &(&lti.c * design.q.sqrt()));
        let f_g = reference.f() - DMatrix::identity(p, p) * shift;
        let reference_side = SmallSide::new(&f_g).and_then(|side| {
            let b_t = lti.b.transpose().map(Complex::from);
            let inverses = side
                .shifts()
                .map(|s| {
                    let m = a_g.transpose().map(Complex::from) + DMatrix::identity(ns, ns) * s;
                    let inv = complex_inverse(&m)?;
                    let b_inv = &b_t * &inv;
                    Some(ShiftedInverse { inv, b_inv })
                })
                .collect::<Option<Vec<_>>>()?;
            Some((side, inverses))
        });
        Self {
            plant,
            reference_side,
            a_g,
            b: lti.b.clone(),
            c: lti.c.clone(),
            f_g,
            h: reference.h(),
            q: design.q,
            r: design.r,
        }
    }

    /// (states 4n, reference dimension p).
    pub fn dims(&self) -> (usize, usize) {
        (self.a_g.nrows(), self.h.ncols())
    }

    pub fn actuators(&self) -> usize {
        self.b.ncols()
    }

    /// Solves the tracking ARE with actuators `set` (0-based) active.
    pub fn solve(&self, set: &[usize]) -> Result<Tracker, SolveError> {
        self.solve_refining(set, &vec![self.r; set.len()], true)
    }

    /// As [`Self::solve`] with a weight of its own on each force: R = diag(`r`), `r[j]` the
    /// weight of actuator `set[j]` (the thermal mode's temperature-dependent weights).
    pub fn solve_weighted(&self, set: &[usize], r: &[f64]) -> Result<Tracker, SolveError> {
        if r.len() != set.len() {
            return Err(SolveError::Dimension {
                matrix: "R",
                expected: (set.len(), set.len()),
                got: (r.len(), r.len()),
            });
        }
        if r.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(SolveError::NotPositiveDefinite { matrix: "R" });
        }
        self.solve_refining(set, r, true)
    }

    /// As [`Self::solve`], the plant CARE unrefined ([`CareFamily::solve_unrefined`]): for
    /// bounds, whose margin follows [`Tracker::residual`].
    pub fn solve_unrefined(&self, set: &[usize]) -> Result<Tracker, SolveError> {
        self.solve_refining(set, &vec![self.r; set.len()], false)
    }

    fn solve_refining(
        &self,
        set: &[usize],
        weights: &[f64],
        refine: bool,
    ) -> Result<Tracker, SolveError> {
        let (ns, n, p) = (self.a_g.nrows(), self.b.ncols(), self.h.ncols());
        let bg = self.b.select_columns(set);
        let r = DMatrix::from_diagonal(&DVector::from_column_slice(weights));
        let plant = if refine {
            self.plant.solve(&bg, &r)
        } else {
            self.plant.solve_unrefined(&bg, &r)
        }?;
        let p11 = plant.x;
        // S P11 = B K with K = R^-1 B' P11: a rank-k product, not an n x n one.
        let acl_t = (&self.a_g - &bg * &plant.k).transpose();
        let ctq = self.c.transpose() * self.q;
        let p12 = self.p12(&acl_t, &plant.k, set, &(&ctq * &self.h))?;
        // P12' S P12 = (B'P12)' R^-1 (B'P12), and the active rows of the gain are
        // R^-1 B' [P11 P12] = [K, R^-1 B'P12].
        let bp12 = bg.transpose() * &p12;
        let mut scaled = bp12.clone();
        for (mut row, w) in scaled.row_iter_mut().zip(weights) {
            row /= *w;
        }
        let m22 = self.h.transpose() * self.q * &self.h - bp12.transpose() * &scaled;
        let p22 = lyap(&self.f_g.transpose(), &m22)?;

        let mut gain = DMatrix::zeros(n, ns + p);
        for (row, &i) in set.iter().enumerate() {
            gain.view_mut((i, 0), (1, ns)).copy_from(&plant.k.row(row));
            gain.view_mut((i, ns), (1, p)).copy_from(&scaled.row(row));
        }
        // Tr(Q~ P) = Q C_aug P C_aug'; Tr(P S_aug P) = Σ_i ||row i of B' [P11 P12]||² / R_i
        // = Σ_i R_i ||row i of the gain||².
        let tracking = self.q
            * ((&self.c * &p11 * self.c.transpose())[0]
                - 2.0 * (&self.c * &p12 * self.h.transpose())[0]
                + (&self.h * &p22 * self.h.transpose())[0]);
        let effort: f64 = set
            .iter()
            .zip(weights)
            .map(|(&i, w)| w * gain.row(i).norm_squared())
            .sum();
        Ok(Tracker {
            set: set.to_vec(),
            p11,
            p12,
            p22,
            gain,
            cost: tracking + effort,
            tracking,
            residual: plant.residual,
        })
    }

    /// P12 of (A_g - B K)' P12 + P12 F_g = C'QH. Its operator differs from the open loop's
    /// A_g' Y + Y F_g only by the rank-k term K'B'Y, so each shifted solve of Bartels-Stewart,
    /// (A_g' - K'B' + s I) z = r, is by Woodbury z = M^-1 (r + K' g) with M = A_g' + s I and
    /// (I - B'M^-1 K') g = B'M^-1 r: products with M^-1 and B'M^-1, kept for every actuator
    /// set, and a k x k solve. Verified like any Sylvester solve, the direct one the fallback.
    fn p12(
        &self,
        acl_t: &DMatrix<f64>,
        gain: &DMatrix<f64>,
        set: &[usize],
        rhs: &DMatrix<f64>,
    ) -> Result<DMatrix<f64>, SolveError> {
        if let Some(x) = self.p12_by_woodbury(gain, set, rhs) {
            if let Ok(x) = sylvester_verified(acl_t, &self.f_g, rhs, x) {
                return Ok(x);
            }
        }
        sylvester(acl_t, &self.f_g, rhs)
    }

    fn p12_by_woodbury(
        &self,
        gain: &DMatrix<f64>,
        set: &[usize],
        rhs: &DMatrix<f64>,
    ) -> Option<DMatrix<f64>> {
        let (side, inverses) = self.reference_side.as_ref()?;
        let kt = gain.transpose().map(Complex::from);
        side.solve(rhs, |block, _, r| {
            let ShiftedInverse { inv, b_inv } = &inverses[block];
            let bm = b_inv.select_rows(set);
            let capacitance = DMatrix::identity(set.len(), set.len()) - &bm * &kt;
            let r = DVector::from_column_slice(r);
            let g = capacitance.lu().solve(&(&bm * &r))?;
            Some((inv * (r + &kt * g)).as_slice().to_vec())
        })
    }

    /// A lower bound on J*(G) for every actuator set G with `part.set` ⊆ G ⊆ `upper.set`, given
    /// the trackers of both (Phase 1 stops on `upper` = all actuators, and prunes candidates
    /// by unions).
    ///
    /// Proof. (1) The trace of the ARE A_g'P + P A_g - P S P + Q~ = 0 gives
    /// Tr(P S P) = Tr(Q~) + 2 Tr(A_g P), so J*(G) = Tr(Q~ P) + Tr(P S P) = Tr(M P_G) + Tr(Q~)
    /// with M = Q~ + A_g + A_g', linear in P_G. (2) Z'P_G Z is the least discounted cost from
    /// Z with the inputs of G; more inputs can only lower it, so G' ⊆ G ⇒ P_G ≤ P_G'
    /// (Loewner order), and for such G: P_upper ≤ P_G ≤ P_part. (3) Write
    /// P_G = P_upper + Δ with 0 ≤ Δ ≤ D = P_part - P_upper, so Δ = D^½ W D^½ with 0 ≤ W ≤ I
    /// (W acts on the range of D), and Tr(M Δ) = Tr(N W) with N = D^½ M D^½. Over 0 ≤ W ≤ I,
    /// Tr(N W) is least at the projector on N's negative eigenvectors: the sum of N's negative
    /// eigenvalues. Hence J*(G) ≥ J*(upper) + Σ λ⁻(N). A margin of 1e-9 |J*(upper)| covers
    /// the rounding of the solutions; `tests/phase1_bound.rs` checks the bound against every
    /// set. -inf (no bound) when an eigenvalue iteration fails.
    pub fn floor(&self, part: &Tracker, upper: &Tracker) -> f64 {
        let (a, _, q) = self.augmented(&upper.set);
        let m = &q + &a + a.transpose();
        let mut d = part.p() - upper.p();
        d = (&d + d.transpose()) * 0.5;
        let Some((values, vectors)) = symmetric_eigen(&d) else {
            return f64::NEG_INFINITY;
        };
        // V diag(√λ⁺), column by column (not a product with a diagonal matrix, O(N³)).
        let mut scaled = vectors.clone();
        for (mut column, x) in scaled.column_iter_mut().zip(&values) {
            column *= x.max(0.0).sqrt();
        }
        let half = mul(view(&scaled), view(&vectors).transpose());
        let n = mul(view(&mul(view(&half), view(&m))), view(&half));
        let n = (&n + n.transpose()) * 0.5;
        let Some(values) = symmetric_eigenvalues(&n) else {
            return f64::NEG_INFINITY;
        };
        let negative: f64 = values.iter().filter(|l| **l < 0.0).sum();
        upper.cost + negative - 1e-9 * upper.cost.abs()
    }

    /// The augmented matrices (A_g, B~, Q~) of the full ARE, for checking a solution directly.
    pub fn augmented(&self, set: &[usize]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let (ns, p) = (self.a_g.nrows(), self.h.ncols());
        let mut a = DMatrix::zeros(ns + p, ns + p);
        a.view_mut((0, 0), (ns, ns)).copy_from(&self.a_g);
        a.view_mut((ns, ns), (p, p)).copy_from(&self.f_g);
        let mut b = DMatrix::zeros(ns + p, set.len());
        b.view_mut((0, 0), (ns, set.len()))
            .copy_from(&self.b.select_columns(set));
        let mut c_aug = DMatrix::zeros(1, ns + p);
        c_aug.view_mut((0, 0), (1, ns)).copy_from(&self.c);
        c_aug.view_mut((0, ns), (1, p)).copy_from(&(-&self.h));
        let q = c_aug.transpose() * self.q * c_aug;
        (a, b, q)
    }
}

impl Tracker {
    /// The full augmented P = [[P11, P12], [P12', P22]].
    pub fn p(&self) -> DMatrix<f64> {
        let (ns, p) = (self.p11.nrows(), self.p22.nrows());
        let mut m = DMatrix::zeros(ns + p, ns + p);
        m.view_mut((0, 0), (ns, ns)).copy_from(&self.p11);
        m.view_mut((0, ns), (ns, p)).copy_from(&self.p12);
        m.view_mut((ns, 0), (p, ns))
            .copy_from(&self.p12.transpose());
        m.view_mut((ns, ns), (p, p)).copy_from(&self.p22);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solvers::care;
    use esaa_model::Params;

    fn augmented_residual(problem: &TrackingProblem, t: &Tracker, r: f64) -> f64 {
        let (a, b, q) = problem.augmented(&t.set);
        let p = t.p();
        let atp = a.transpose() * &p;
        let psp = &p * &b * b.transpose() * &p / r;
        let res = &atp + atp.transpose() - &psp + &q;
        res.norm() / (2.0 * atp.norm() + psp.norm() + q.norm())
    }

    /// The step and the sinusoid reference (p = 1 and p = 2).
    fn references() -> [Reference; 2] {
        [
            Reference::default(),
            Reference::Sinusoid {
                amplitude: 1.0,
                frequency: 0.2,
            },
        ]
    }

    #[test]
    fn augmented_are_holds_for_step_and_sinusoid_at_several_discounts() {
        let lti = Lti::new(&Params::default());
        for reference in references() {
            for gamma in [0.5, 0.05, 1e-3] {
                let design = Design {
                    gamma,
                    ..Design::default()
                };
                let problem = TrackingProblem::new(&lti, &reference, &design);
                for set in [vec![0, 1, 2], (0..10).collect(), vec![9]] {
                    let t = problem.solve(&set).unwrap();
                    let res = augmented_residual(&problem, &t, design.r);
                    assert!(
                        res < 1e-10,
                        "{reference:?} gamma {gamma} set {set:?}: {res:e}"
                    );
                    assert!(t.cost.is_finite() && t.cost > 0.0);
                    // Inactive actuators get no gain.
                    for i in 0..10 {
                        if !set.contains(&i) {
                            assert_eq!(t.gain.row(i).amax(), 0.0);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn p12_by_woodbury_equals_the_direct_sylvester_solve() {
        let lti = Lti::new(&Params::default());
        for reference in references() {
            let problem = TrackingProblem::new(&lti, &reference, &Design::default());
            for set in [vec![9], vec![0, 4, 8], (0..10).collect()] {
                let bg = problem.b.select_columns(&set);
                let r = DMatrix::identity(set.len(), set.len()) * problem.r;
                let k = problem.plant.solve(&bg, &r).unwrap().k;
                let acl_t = (&problem.a_g - &bg * &k).transpose();
                let rhs = problem.c.transpose() * problem.q * &problem.h;
                let direct = sylvester(&acl_t, &problem.f_g, &rhs).unwrap();
                let fast = problem.p12_by_woodbury(&k, &set, &rhs).unwrap();
                let err = (&fast - &direct).amax() / direct.amax();
                assert!(err < 1e-10, "{reference:?} {set:?}: {err:e}");
            }
        }
    }

    #[test]
    fn blockwise_solution_equals_the_direct_augmented_care() {
        // The augmented pair is stabilisable after the discount shift (the reference modes sit
        // at -gamma/2 ± i w), so the generic CARE can solve it whole: both routes must agree.
        let lti = Lti::new(&Params {
            actuators: 3,
            ..Params::default()
        });
        let reference = Reference::Sinusoid {
            amplitude: 1.0,
            frequency: 0.2,
        };
        let design = Design::default();
        let problem = TrackingProblem::new(&lti, &reference, &design);
        let set = [0, 2];
        let t = problem.solve(&set).unwrap();
        let (a, b, q) = problem.augmented(&set);
        let r = DMatrix::identity(2, 2) * design.r;
        // care() splits the reference block off as the tracker does; the whole route must agree.
        let whole = crate::solvers::CareFamily::new(a.clone(), q.clone())
            .solve(&b, &r)
            .unwrap();
        for direct in [care(&a, &b, &q, &r).unwrap(), whole] {
            let err = (&direct.x - t.p()).amax() / direct.x.amax();
            assert!(err < 1e-8, "relative difference {err:e}");
        }
    }

    #[test]
    fn closed_loop_tracks_a_step_without_offset() {
        // u = -K [z; r] on the exact model: the end settles near the 1 cm reference.
        let lti = Lti::new(&Params {
            actuators: 2,
            ..Params::default()
        });
        let problem = TrackingProblem::new(&lti, &Reference::default(), &Design::default());
        let t = problem.solve(&[0, 1]).unwrap();
        let kz = t.gain.columns(0, 8).into_owned();
        let kr = t.gain.column(8).into_owned();
        let acl = &lti.a - &lti.b * kz;
        let z_ss = acl.lu().solve(&(&lti.b * kr)).unwrap();
        let y_ss = (&lti.c * z_ss)[0];
        assert!((y_ss - 1.0).abs() < 0.05, "steady output {y_ss}");
    }
}
