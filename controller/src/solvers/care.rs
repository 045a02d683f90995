//! Continuous algebraic Riccati equation A'X + XA - X B R^-1 B' X + Q = 0.

use super::dense::{lstsq, mul, mul_to_scaled, view};
use super::lyapunov::{contracts, is_hurwitz, lyap};
use super::sda::{sda, Cayley, LOW_RANK};
use super::sign::sign_iteration;
use super::sylvester::sylvester;
use super::{accepted, asymmetry, check_shape, relative, symmetrize, SolveError};
use nalgebra::DMatrix;

/// The stabilising solution of a CARE and what was checked of it.
#[derive(Clone, Debug)]
pub struct Care {
    /// X = X' >= 0 with A - B K Hurwitz.
    pub x: DMatrix<f64>,
    /// Optimal gain K = R^-1 B' X for u = -K x.
    pub k: DMatrix<f64>,
    /// ||A'X + XA - XSX + Q||_F / (2 ||A'X||_F + ||XSX||_F + ||Q||_F).
    pub residual: f64,
    /// Doubling steps (or sign-function iterations) plus Newton-Kleinman refinements.
    pub iterations: usize,
}

/// Newton-Kleinman refinements after the sign function, at most.
const MAX_REFINEMENTS: usize = 4;
/// Residual below which no refinement is tried (two orders below the acceptance tolerance).
const REFINED: f64 = 1e-12;

/// Solves the CARE for the stabilising X (python-control's `care(A, B, Q, R)`; u = -K x).
///
/// Route: where some states are autonomous (no input reaches them, no other state drives
/// them: a reference generator, a disturbance model), by blocks (see `by_blocks`). Otherwise, or
/// where that answer does not verify: structure-preserving doubling on the Cayley transform of
/// the Hamiltonian [[A, -S], [-Q, -A']], S = B R^-1 B'; where that fails, the stable invariant
/// subspace from the Hamiltonian's matrix sign. Then Newton-Kleinman refinement (each step a
/// Lyapunov solve of the closed loop) while the residual is above 1e-12 and improving. The
/// answer is verified: relative residual <= 1e-9, symmetry, and A - S X Hurwitz.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Care, SolveError> {
    by_blocks(a, b, q, r).map_or_else(|| CareFamily::of(a.clone(), q.clone()).solve(b, r), Ok)
}

/// A thin F with F'F = Q to rounding, where Q's rank is at most `max_rank` (Q = C'C for a few
/// outputs): pivoted Cholesky, stopped where the rest of the diagonal is rounding (1e-14 of
/// the largest), checked entrywise. `None` for a Q of higher rank or not positive semidefinite.
fn low_rank_factor(q: &DMatrix<f64>, max_rank: usize) -> Option<DMatrix<f64>> {
    let n = q.nrows();
    let mut rest: Vec<f64> = (0..n).map(|i| q[(i, i)]).collect();
    let scale = rest.iter().copied().fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let mut rows: Vec<Vec<f64>> = Vec::new();
    loop {
        let (k, &pivot) = rest.iter().enumerate().max_by(|x, y| x.1.total_cmp(y.1))?;
        if pivot <= 1e-14 * scale {
            break;
        }
        if rows.len() == max_rank {
            return None;
        }
        let root = pivot.sqrt();
        let row: Vec<f64> = (0..n)
            .map(|j| (q[(k, j)] - rows.iter().map(|f| f[k] * f[j]).sum::<f64>()) / root)
            .collect();
        for (d, v) in rest.iter_mut().zip(&row) {
            *d -= v * v;
        }
        rows.push(row);
    }
    let f = DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j]);
    let err = (f.transpose() * &f - q).amax();
    (!rows.is_empty() && err <= 1e-13 * scale).then_some(f)
}

/// The states no input reaches and no other state drives: rows of B that are zero, and of A
/// zero outside the set (the largest such set, by removing states driven from outside it).
fn autonomous(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Vec<bool> {
    let n = a.nrows();
    let mut free: Vec<bool> = (0..n).map(|i| b.row(i).iter().all(|x| *x == 0.0)).collect();
    loop {
        let driven: Vec<usize> = (0..n)
            .filter(|&i| free[i] && (0..n).any(|j| !free[j] && a[(i, j)] != 0.0))
            .collect();
        if driven.is_empty() {
            return free;
        }
        for i in driven {
            free[i] = false;
        }
    }
}

/// The CARE by blocks, where states split into controlled ones (c) and autonomous ones (u,
/// [`autonomous`]): with A = [[A11, A12], [0, A22]], B = [B1; 0], X = [[X11, X12], [X12', X22]],
/// the equation's blocks are X11's CARE (A11, B1, Q11, R), the Sylvester equation
/// (A11 - S11 X11)' X12 + X12 A22 + X11 A12 + Q12 = 0 and the Lyapunov equation
/// A22' X22 + X22 A22 + A12'X12 + X12'A12 - X12' S11 X12 + Q22 = 0. A stabilising X needs A22
/// Hurwitz; the closed loop is then block triangular, Hurwitz as its diagonal blocks are. The
/// whole answer is verified on the whole equation (residual <= 1e-12, else `None` and the
/// general route answers), so this changes speed, never what is accepted.
fn by_blocks(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Option<Care> {
    let (n, m) = (a.nrows(), b.ncols());
    let shaped = a.shape() == (n, n) && b.nrows() == n && q.shape() == (n, n);
    if !shaped
        || r.shape() != (m, m)
        || [a, b, q, r]
            .iter()
            .any(|x| !x.iter().all(|v| v.is_finite()))
    {
        return None;
    }
    let free = autonomous(a, b);
    let u: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
    let c: Vec<usize> = (0..n).filter(|&i| !free[i]).collect();
    if u.is_empty() || c.is_empty() {
        return None;
    }
    let block =
        |m: &DMatrix<f64>, rows: &[usize], cols: &[usize]| m.select_rows(rows).select_columns(cols);
    let (a11, a12, a22) = (block(a, &c, &c), block(a, &c, &u), block(a, &u, &u));
    let (q11, q12, q22) = (block(q, &c, &c), block(q, &c, &u), block(q, &u, &u));
    let b1 = b.select_rows(&c);
    if !is_hurwitz(&a22, None) {
        return None;
    }
    let plant = CareFamily::of(a11.clone(), q11).solve(&b1, r).ok()?;
    let acl_t = (&a11 - &b1 * &plant.k).transpose();
    let x12 = sylvester(&acl_t, &a22, &-(&plant.x * &a12 + &q12)).ok()?;
    let chol = r.clone().cholesky()?;
    // K's autonomous columns R^-1 B1' X12; X12' S11 X12 = (B1' X12)' R^-1 (B1' X12).
    let bx12 = b1.transpose() * &x12;
    let k2 = chol.solve(&bx12);
    let at_x12 = a12.transpose() * &x12;
    let m22 = &at_x12 + at_x12.transpose() - bx12.transpose() * &k2 + q22;
    let mut x22 = lyap(&a22.transpose(), &m22).ok()?;
    symmetrize(&mut x22);
    let mut x = DMatrix::zeros(n, n);
    let mut k = DMatrix::zeros(m, n);
    for (i, &ci) in c.iter().enumerate() {
        for (j, &cj) in c.iter().enumerate() {
            x[(ci, cj)] = plant.x[(i, j)];
        }
        for (j, &uj) in u.iter().enumerate() {
            x[(ci, uj)] = x12[(i, j)];
            x[(uj, ci)] = x12[(i, j)];
        }
        k.set_column(ci, &plant.k.column(i));
    }
    for (i, &ui) in u.iter().enumerate() {
        for (j, &uj) in u.iter().enumerate() {
            x[(ui, uj)] = x22[(i, j)];
        }
        k.set_column(ui, &k2.column(i));
    }
    // S = D D' with D' = L^-1 B', for the residual.
    let d = chol.l().solve_lower_triangular(&b.transpose())?.transpose();
    let residual = care_residual(a, &d, q, &x);
    (residual <= REFINED).then_some(Care {
        x,
        k,
        residual,
        iterations: plant.iterations,
    })
}

/// CAREs that share A and Q and differ in B and R, as Phase 1's candidate actuator sets do:
/// what the doubling needs of A and Q alone is computed once, in [`CareFamily::new`].
#[derive(Clone, Debug)]
pub struct CareFamily {
    a: DMatrix<f64>,
    q: DMatrix<f64>,
    /// Why A or Q is unusable (a wrong shape, a non-finite entry), reported by every solve.
    defect: Option<SolveError>,
    /// `None` when A has no Cayley form (singular A): the sign route then serves.
    cayley: Option<Cayley>,
}

impl CareFamily {
    /// Bytes of the matrices it keeps: what a controller that keeps it for its re-solves holds.
    pub fn held_bytes(&self) -> usize {
        let kept = self.a.len() + self.q.len();
        kept * std::mem::size_of::<f64>() + self.cayley.as_ref().map_or(0, Cayley::held_bytes)
    }

    pub fn new(a: DMatrix<f64>, q: DMatrix<f64>) -> Self {
        Self::build(a, q, None)
    }

    /// As [`Self::new`], taking Q in factored form where its rank is low enough for the
    /// doubling to gain by it (pivoted Cholesky); the answer is verified against Q itself.
    pub fn of(a: DMatrix<f64>, q: DMatrix<f64>) -> Self {
        let n = a.nrows();
        let factor = (q.shape() == (n, n) && n >= LOW_RANK)
            .then(|| low_rank_factor(&q, n / LOW_RANK))
            .flatten();
        Self::build(a, q, factor.as_ref())
    }

    /// The family with Q = F'F, F (r x n) given: where r is small (one tracked output gives
    /// r = 1) the doubling keeps its iterate in factored form for its first steps.
    pub fn with_factor(a: DMatrix<f64>, f: &DMatrix<f64>) -> Self {
        Self::build(a, f.transpose() * f, Some(f))
    }

    fn build(a: DMatrix<f64>, q: DMatrix<f64>, factor: Option<&DMatrix<f64>>) -> Self {
        let n = a.nrows();
        let defect = check_shape("A", &a, (n, n))
            .and_then(|()| check_shape("Q", &q, (n, n)))
            .err();
        let cayley = defect
            .is_none()
            .then(|| Cayley::new(&a, &q, factor))
            .flatten();
        Self {
            a,
            q,
            defect,
            cayley,
        }
    }

    /// The stabilising solution for input matrix `b` and weight `r`, as [`care`].
    pub fn solve(&self, b: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Care, SolveError> {
        self.solve_refining(b, r, MAX_REFINEMENTS)
    }

    /// As [`Self::solve`] without the Newton-Kleinman refinement: the answer is verified at the
    /// residual the doubling reached (at most 1e-9, reported). For bounds whose margin
    /// follows the residual: a refinement step at 802 states is a Lyapunov solve that costs
    /// 20 times the doubling.
    pub fn solve_unrefined(&self, b: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Care, SolveError> {
        self.solve_refining(b, r, 0)
    }

    fn solve_refining(
        &self,
        b: &DMatrix<f64>,
        r: &DMatrix<f64>,
        refinements: usize,
    ) -> Result<Care, SolveError> {
        if let Some(defect) = &self.defect {
            return Err(defect.clone());
        }
        let (n, m) = (self.a.nrows(), b.ncols());
        check_shape("B", b, (n, m))?;
        check_shape("R", r, (m, m))?;
        let chol = r
            .clone()
            .cholesky()
            .ok_or(SolveError::NotPositiveDefinite { matrix: "R" })?;
        // S = B R^-1 B' = D D' with D' = L^-1 B', R = L L'.
        let dt = chol
            .l()
            .solve_lower_triangular(&b.transpose())
            .ok_or(SolveError::NotPositiveDefinite { matrix: "R" })?;
        let rinv_bt = chol.solve(&b.transpose());
        let s = dt.transpose() * &dt;
        let (x, iterations, residual) = self.solve_with_s(&s, &dt.transpose(), refinements)?;
        let k = rinv_bt * &x;
        Ok(Care {
            x,
            k,
            residual,
            iterations,
        })
    }

    /// X, the iteration count and the verified residual, with S = B R^-1 B' = D D' given,
    /// after at most `refinements` Newton-Kleinman steps.
    fn solve_with_s(
        &self,
        s: &DMatrix<f64>,
        d: &DMatrix<f64>,
        refinements: usize,
    ) -> Result<(DMatrix<f64>, usize, f64), SolveError> {
        let (a, q) = (&self.a, &self.q);
        let route = Route {
            a,
            s,
            d,
            q,
            refinements,
        };
        if let Some(cayley) = &self.cayley {
            if let Some((x, steps)) = sda(a, s, Some(d), cayley) {
                if let Ok(done) = refine_and_verify(&route, x, steps, Some(cayley)) {
                    return Ok(done);
                }
            }
        }
        let (x, iterations) = sign_subspace(a, s, q)?;
        refine_and_verify(&route, x, iterations, None)
    }
}

/// One CARE being solved: its matrices, S = D D', and how many refinements it may take.
struct Route<'m> {
    a: &'m DMatrix<f64>,
    s: &'m DMatrix<f64>,
    d: &'m DMatrix<f64>,
    q: &'m DMatrix<f64>,
    refinements: usize,
}

/// Newton-Kleinman refinement while it helps (at most `route.refinements` steps), then the
/// verification: relative residual, symmetry of the raw answer, A - S X Hurwitz. Returns
/// (X, iterations, residual).
fn refine_and_verify(
    route: &Route<'_>,
    mut x: DMatrix<f64>,
    mut iterations: usize,
    cayley: Option<&Cayley>,
) -> Result<(DMatrix<f64>, usize, f64), SolveError> {
    let Route { a, s, d, q, .. } = *route;
    let stage = "care";
    let raw_asymmetry = asymmetry(&x);
    symmetrize(&mut x);

    let mut residual = care_residual(a, d, q, &x);
    for _ in 0..route.refinements {
        if residual <= REFINED {
            break;
        }
        let acl = a - s * &x;
        let rhs = q + &x * s * &x;
        let Ok(mut next) = lyap(&acl.transpose(), &rhs) else {
            break; // the answer stands or falls by its own verification
        };
        symmetrize(&mut next);
        let next_residual = care_residual(a, d, q, &next);
        iterations += 1;
        if next_residual >= residual {
            break;
        }
        x = next;
        residual = next_residual;
    }
    // A - S X = A - D (X D)': its Cayley transform by a rank-k update where A's is known,
    // else the general certificate.
    let xd = mul(view(&x), view(d));
    let stable = cayley
        .and_then(|c| c.closed_loop(a, d, &xd))
        .is_some_and(contracts)
        || {
            let mut acl = a.clone();
            mul_to_scaled(&mut acl, view(d), view(&xd).transpose(), -1.0);
            is_hurwitz(&acl, cayley.map(|c| c.gamma))
        };
    if !accepted(residual) || raw_asymmetry > 1e-6 || !stable {
        return Err(SolveError::Unverified {
            stage,
            residual,
            asymmetry: raw_asymmetry,
            stable,
        });
    }
    Ok((x, iterations, residual))
}

/// The fallback route: X from the stable invariant subspace [I; X] of the Hamiltonian
/// [[A, -S], [-Q, -A']], read off its matrix sign W by the least-squares solve
/// [W12; W22 + I] X = -[W11 + I; W21].
fn sign_subspace(
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize), SolveError> {
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-s));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let (w, iterations) = sign_iteration("care", h, |_, _| {})?;
    let mut lhs = w.view((0, n), (2 * n, n)).into_owned();
    let mut rhs = -w.view((0, 0), (2 * n, n)).into_owned();
    for i in 0..n {
        lhs[(n + i, i)] += 1.0;
        rhs[(i, i)] -= 1.0;
    }
    let x = lstsq(&lhs, &rhs).ok_or(SolveError::Singular {
        stage: "care: stable subspace has no graph form (not stabilisable or detectable)",
    })?;
    Ok((x, iterations))
}

/// The relative residual of X, with S = D D' given by its factor (X S X = (X D)(X D)').
pub(crate) fn care_residual(
    a: &DMatrix<f64>,
    d: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    let atx = mul(view(a).transpose(), view(x));
    let xd = mul(view(x), view(d));
    let xsx = mul(view(&xd), view(&xd).transpose());
    let mut res = q.clone();
    for j in 0..res.ncols() {
        for i in 0..res.nrows() {
            res[(i, j)] += atx[(i, j)] + atx[(j, i)] - xsx[(i, j)];
        }
    }
    relative(&res, 2.0 * atx.norm() + xsx.norm() + q.norm())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn scalar(v: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, v)
    }

    #[test]
    fn scalar_closed_form() {
        // 2 a x - b² x² / r + q = 0  =>  x = r (a + sqrt(a² + b² q / r)) / b².
        for (a, b, q, r) in [
            (1.0, 1.0, 1.0, 1.0),
            (-2.0, 0.5, 3.0, 0.01),
            (0.0, 2.0, 60.0, 0.01),
        ] {
            let sol = care(&scalar(a), &scalar(b), &scalar(q), &scalar(r)).unwrap();
            let expected = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
            assert_relative_eq!(sol.x[(0, 0)], expected, max_relative = 1e-12);
            assert_relative_eq!(sol.k[(0, 0)], b * expected / r, max_relative = 1e-12);
        }
    }

    #[test]
    fn double_integrator_closed_form() {
        // x'' = u, Q = I, R = 1: X = [[sqrt 3, 1], [1, sqrt 3]], K = [1, sqrt 3].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let sol = care(&a, &b, &DMatrix::identity(2, 2), &scalar(1.0)).unwrap();
        let s3 = 3f64.sqrt();
        let expected = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
        assert!((&sol.x - expected).amax() < 1e-12);
        assert!(sol.residual < 1e-14);
    }

    #[test]
    fn doubling_solves_the_paper_plant_and_a_singular_a_falls_back_to_the_sign_route() {
        let lti = esaa_model::Lti::new(&esaa_model::Params::default());
        let a = &lti.a - DMatrix::identity(40, 40) * 0.25;
        let q = lti.c.transpose() * 60.0 * &lti.c;
        let s = &lti.b * lti.b.transpose() / 0.01;
        let (x, steps) = sda(&a, &s, None, &Cayley::new(&a, &q, None).unwrap()).unwrap();
        assert!(steps < 20 && care_residual(&a, &(&lti.b * 10.0), &q, &x) < 1e-12);
        // The double integrator's A is singular: no Cayley shift, yet care() solves it.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert!(Cayley::new(&a, &DMatrix::identity(2, 2), None).is_none());
    }

    #[test]
    fn the_anti_stabilising_root_is_refused_by_the_closed_loops_certificate() {
        // 2 a x - b² x² / r + q = 0 has two roots; the smaller leaves a - b² x / r > 0.
        let (a, b, q, r): (f64, f64, f64, f64) = (-2.0, 0.5, 3.0, 0.01);
        let root = |sign: f64| r * (a + sign * (a * a + b * b * q / r).sqrt()) / (b * b);
        let cayley = Cayley::new(&scalar(a), &scalar(q), None).unwrap();
        let d = scalar(b / r.sqrt());
        let s = &d * d.transpose();
        let (a_m, q_m) = (scalar(a), scalar(q));
        let route = Route {
            a: &a_m,
            s: &s,
            d: &d,
            q: &q_m,
            refinements: MAX_REFINEMENTS,
        };
        let verify = |x: f64| refine_and_verify(&route, scalar(x), 0, Some(&cayley));
        assert!(verify(root(1.0)).is_ok());
        let w = scalar(root(1.0)) * &d;
        assert!(cayley
            .closed_loop(&scalar(a), &d, &w)
            .is_some_and(contracts));
        assert!(matches!(
            verify(root(-1.0)),
            Err(SolveError::Unverified { stable: false, .. })
        ));
    }

    #[test]
    fn unstabilisable_input_is_a_typed_failure() {
        // An unstable mode that B cannot reach.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        assert!(care(&a, &b, &DMatrix::identity(2, 2), &scalar(1.0)).is_err());
        // An undamped oscillator with no input: Hamiltonian eigenvalues on the imaginary axis.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = DMatrix::zeros(2, 1);
        assert!(care(&a, &b, &DMatrix::identity(2, 2), &scalar(1.0)).is_err());
    }

    #[test]
    fn bad_r_and_shapes_are_errors() {
        let a = DMatrix::identity(2, 2);
        let b = DMatrix::identity(2, 2);
        let q = DMatrix::identity(2, 2);
        assert_eq!(
            care(&a, &b, &q, &(-DMatrix::identity(2, 2))).unwrap_err(),
            SolveError::NotPositiveDefinite { matrix: "R" }
        );
        assert!(matches!(
            care(&a, &DMatrix::identity(3, 2), &q, &q),
            Err(SolveError::Dimension { matrix: "B", .. })
        ));
    }

    /// Random stabilisable systems: a random controllable companion pair (one input always
    /// reaches every mode), extra random inputs, a well-conditioned random change of basis, and
    /// Q = C'C + eps I.
    fn system(
        n: usize,
        m: usize,
    ) -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
        (
            proptest::collection::vec(-2.0f64..2.0, n),
            proptest::collection::vec(-1.0f64..1.0, n * (m - 1)),
            proptest::collection::vec(-0.3f64..0.3, n * n),
            proptest::collection::vec(-1.0f64..1.0, n * n),
        )
            .prop_map(move |(coeffs, extra, basis, c)| {
                let mut ac = DMatrix::zeros(n, n);
                for i in 0..n - 1 {
                    ac[(i, i + 1)] = 1.0;
                }
                for (j, v) in coeffs.iter().enumerate() {
                    ac[(n - 1, j)] = *v;
                }
                let mut bc = DMatrix::zeros(n, m);
                bc[(n - 1, 0)] = 1.0;
                for (j, v) in extra.iter().enumerate() {
                    bc[(j % n, 1 + j / n)] = *v;
                }
                let t = DMatrix::identity(n, n) + DMatrix::from_vec(n, n, basis);
                let tinv = t.clone().try_inverse().unwrap();
                let c = DMatrix::from_vec(n, n, c);
                let q = c.transpose() * c + DMatrix::identity(n, n) * 1e-3;
                (&t * ac * tinv, t * bc, q)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_systems_are_solved_and_verified((a, b, q) in (1usize..8, 1usize..4).prop_flat_map(|(n, m)| system(n, m))) {
            let r = DMatrix::identity(b.ncols(), b.ncols());
            let sol = care(&a, &b, &q, &r).unwrap();
            prop_assert!(sol.residual < 1e-10, "residual {}", sol.residual);
            prop_assert_eq!(asymmetry(&sol.x), 0.0);
            prop_assert!(is_hurwitz(&(&a - &b * &sol.k), None));
            // Stabilising solution of a CARE with Q > 0 is positive definite.
            prop_assert!(sol.x.clone().cholesky().is_some());
        }

        #[test]
        fn the_closed_loops_cayley_transform_by_woodbury_is_the_direct_one((a, b, q) in (1usize..8, 1usize..4).prop_flat_map(|(n, m)| system(n, m))) {
            let Some(cayley) = Cayley::new(&a, &q, None) else { return Ok(()) };
            let sol = care(&a, &b, &q, &DMatrix::identity(b.ncols(), b.ncols())).unwrap();
            let n = a.nrows();
            let acl = &a - &b * b.transpose() * &sol.x;
            let shifted = |g: f64| &acl + DMatrix::identity(n, n) * g;
            let direct = crate::solvers::dense::lu_solve(&shifted(-cayley.gamma), &shifted(cayley.gamma)).unwrap();
            // Where A - gI is ill-conditioned the update is refused, and the LU route serves.
            if let Some(t) = cayley.closed_loop(&a, &b, &(&sol.x * &b)) {
                prop_assert!((&t - &direct).norm() <= 1e-7 * direct.norm().max(1.0), "{t} vs {direct}");
                prop_assert!(contracts(t));
            }
        }

        #[test]
        fn autonomous_states_are_solved_by_blocks_as_the_whole_equation_is(
            ((a1, b1, q1), p, extra, order) in (1usize..7, 1usize..3, 1usize..4).prop_flat_map(|(n, m, p)| {
                (system(n, m), Just(p), proptest::collection::vec(-1.0f64..1.0, p * p + n * p + p),
                 Just((0..n + p).collect::<Vec<usize>>()).prop_shuffle())
            }),
        ) {
            // A tracking problem's shape: a plant (a1, b1), an autonomous stable block the plant
            // does not drive (a22, a generator's), driving the plant through a12, and a cost on
            // the plant's states against the block's; then the states shuffled.
            let (n, m) = (a1.nrows(), b1.ncols());
            let a22 = DMatrix::from_vec(p, p, extra[..p * p].to_vec()) - DMatrix::identity(p, p) * 2.0;
            let a12 = DMatrix::from_vec(n, p, extra[p * p..p * p + n * p].to_vec());
            let h = DMatrix::from_vec(1, p, extra[p * p + n * p..].to_vec());
            let mut a = DMatrix::zeros(n + p, n + p);
            a.view_mut((0, 0), (n, n)).copy_from(&a1);
            a.view_mut((0, n), (n, p)).copy_from(&a12);
            a.view_mut((n, n), (p, p)).copy_from(&a22);
            let mut b = DMatrix::zeros(n + p, m);
            b.view_mut((0, 0), (n, m)).copy_from(&b1);
            let mut c = DMatrix::zeros(1, n + p);
            c.view_mut((0, 0), (1, n)).copy_from(&q1.row(0));
            c.view_mut((0, n), (1, p)).copy_from(&(-h));
            let mut q = c.transpose() * c;
            let plant_part = q.view((0, 0), (n, n)) + &q1;
            q.view_mut((0, 0), (n, n)).copy_from(&plant_part);
            let shuffle = |x: &DMatrix<f64>, rows: bool, cols: bool| {
                let x = if rows { x.select_rows(&order) } else { x.clone() };
                if cols { x.select_columns(&order) } else { x }
            };
            let (a, b, q) = (shuffle(&a, true, true), shuffle(&b, true, false), shuffle(&q, true, true));
            let r = DMatrix::identity(m, m) * 0.5;
            prop_assume!(is_hurwitz(&a22, None));
            let blocks = by_blocks(&a, &b, &q, &r);
            prop_assert!(blocks.is_some(), "the autonomous block was not split off");
            let blocks = blocks.unwrap();
            let whole = CareFamily::new(a.clone(), q.clone()).solve(&b, &r).unwrap();
            let scale = whole.x.amax().max(1.0);
            prop_assert!((&blocks.x - &whole.x).amax() / scale < 1e-8, "{:e}", (&blocks.x - &whole.x).amax() / scale);
            prop_assert!((&blocks.k - &whole.k).amax() / whole.k.amax().max(1.0) < 1e-8);
            prop_assert_eq!(asymmetry(&blocks.x), 0.0);
            prop_assert!(is_hurwitz(&(&a - &b * &blocks.k), None));
            // Driven by a controlled state, the block is no longer autonomous.
            let mut driven = a.clone();
            let (i, j) = (order.iter().position(|&s| s == n).unwrap(), order.iter().position(|&s| s == 0).unwrap());
            driven[(i, j)] = 0.5;
            prop_assert!(!autonomous(&driven, &b)[i]);
        }

        #[test]
        fn doubling_and_sign_routes_agree((a, b, q) in (1usize..8, 1usize..4).prop_flat_map(|(n, m)| system(n, m))) {
            let s = &b * b.transpose();
            let route = Route { a: &a, s: &s, d: &b, q: &q, refinements: MAX_REFINEMENTS };
            let sign = refine_and_verify(&route, sign_subspace(&a, &s, &q).unwrap().0, 0, None);
            let (x, _, _) = sign.unwrap();
            // Doubling needs A invertible; where it gives an answer, it is the same one.
            if let Some((y, _)) = Cayley::new(&a, &q, None).and_then(|c| sda(&a, &s, None, &c)) {
                let scale = x.amax().max(1.0);
                prop_assert!((&x - &y).amax() / scale < 1e-8, "{:e}", (&x - &y).amax() / scale);
            }
        }

        #[test]
        fn a_low_rank_factor_of_q_gives_the_same_solution(
            ((a, b, _), f) in (4usize..13, 1usize..4).prop_flat_map(|(n, m)| {
                let rows = (n / 4).min(m);
                (system(n, m), proptest::collection::vec(-1.0f64..1.0, rows * n))
                    .prop_map(move |(sys, f)| (sys, DMatrix::from_vec(rows, n, f)))
            }),
        ) {
            // rank(Q) = rows of F <= n / 4: the doubling starts from the factored form. A is
            // shifted to be Hurwitz, so a low-rank Q leaves no unstable mode unobserved.
            let n = a.nrows();
            let a = &a - DMatrix::identity(n, n) * (a.norm() + 1.0);
            // The doubling itself, not care(), whose fallbacks would mend a wrong answer.
            let (s, q) = (&b * b.transpose(), f.transpose() * &f);
            let solve = |f, d| sda(&a, &s, d, &Cayley::new(&a, &q, f).unwrap()).unwrap().0;
            let dense = solve(None, None);
            // H factored, then H and G factored (S = B B', so B is a factor of S).
            for factored in [solve(Some(&f), None), solve(Some(&f), Some(&b))] {
                let err = (&dense - &factored).amax() / dense.amax().max(1e-300);
                prop_assert!(err < 1e-8, "relative difference {:e}", err);
                prop_assert!(care_residual(&a, &b, &q, &factored) < 1e-12);
            }
            // care() finds the factor itself (rank at most that of F), and answers as the
            // dense route does.
            let found = low_rank_factor(&q, n / LOW_RANK).expect("a low-rank Q is factored");
            prop_assert!(found.nrows() <= f.nrows());
            prop_assert!((found.transpose() * &found - &q).amax() <= 1e-13 * q.amax());
            let r = DMatrix::identity(b.ncols(), b.ncols());
            let (of, new) = (care(&a, &b, &q, &r).unwrap(), CareFamily::new(a.clone(), q.clone()).solve(&b, &r).unwrap());
            prop_assert!((&of.x - &new.x).amax() / new.x.amax().max(1e-300) < 1e-8);
        }

        #[test]
        fn a_full_rank_q_has_no_low_rank_factor((_, _, q) in (2usize..9, 1usize..3).prop_flat_map(|(n, m)| system(n, m))) {
            // Q = C'C + 1e-3 I has full rank.
            let n = q.nrows();
            prop_assert!(low_rank_factor(&q, n / LOW_RANK).is_none());
            prop_assert!(low_rank_factor(&q, n).is_some_and(|f| f.nrows() == n));
        }
    }
}
