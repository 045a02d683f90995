//! The state estimator: the sampled-data form of the paper's Kalman-Bucy filter.
//!
//! The plant is sampled every h with `y[k] = C z[k] + w[k]`, Var w = W, and driven by a held force,
//! so the exact discrete-time Kalman filter on (Ad, Bd, Qd) of the ZOH discretisation is the
//! Kalman-Bucy filter for that measurement (intensity W h) with no integration error. Unlike an
//! explicit integration of the Riccati ODE it is stable for any step and any stiffness.
//!
//! The covariance recursion does not depend on the data, so the gains `L[k]` are computed once,
//! before the run, until they converge; the control tick then only reads them.

use crate::crew::with_crew;
use crate::solvers::dense;
use esaa_model::Discrete;
use faer::{c64, Mat};
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;
use std::time::Instant;

/// Gains `L[0], L[1], ...` of the measurement update `z+ = z- + L[k] (y[k] - C z-)`; past the last
/// one the filter is in steady state and the last gain holds.
#[derive(Clone, Debug)]
pub struct KalmanGains {
    pub gains: Vec<DVector<f64>>,
    /// Whether the recursion converged (otherwise it stopped at the step cap).
    pub converged: bool,
}

/// The recursion was stopped at its deadline (the plan's budget, which the gains are part of).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Expired;

/// Why [`iterate`] stopped without gains.
enum Stopped {
    /// The step gave up (the modal route's rounding): another route may serve.
    GaveUp,
    Expired,
}

/// Relative change of L at which the recursion counts as converged.
const CONVERGED: f64 = 1e-12;

/// V's condition number beyond which the modal recursion is not trusted (its rounding grows
/// with it); the direct one takes over.
const MAX_CONDITION: f64 = 1e6;

/// Runs the Riccati recursion from P(0) = p0 I for a scalar measurement of state `output`
/// (C = e_output'), measurement variance `w`, for at most `max_steps` steps.
///
/// The recursion runs in the modal coordinates of Ad when they are well conditioned, where the
/// prediction Ad P Ad' is an elementwise product: O(N²) a step instead of O(N³), which at
/// n = 100 (N = 400, thousands of steps) is the difference between seconds and minutes.
///
/// Stopped with [`Expired`] once past `deadline`: at n = 200 the recursion of a 5 s run is about
/// a minute.
pub fn kalman_gains(
    disc: &Discrete,
    output: usize,
    w: f64,
    p0: f64,
    max_steps: usize,
    deadline: Option<Instant>,
) -> Result<KalmanGains, Expired> {
    let direct = || direct_gains(disc, output, w, p0, max_steps, deadline);
    match modal_gains(disc, output, w, p0, max_steps, deadline) {
        Ok(gains) => Ok(gains),
        Err(Stopped::GaveUp) => direct(),
        Err(Stopped::Expired) => Err(Expired),
    }
}

/// The gains `step` yields (one measurement update and prediction per call; `None` gives up)
/// until two in a row agree to [`CONVERGED`], or `max_steps` (at least one) are taken, or
/// `deadline` passes.
fn iterate(
    max_steps: usize,
    deadline: Option<Instant>,
    mut step: impl FnMut() -> Option<DVector<f64>>,
) -> Result<KalmanGains, Stopped> {
    let mut gains: Vec<DVector<f64>> = Vec::new();
    for _ in 0..max_steps.max(1) {
        if deadline.is_some_and(|d| Instant::now() > d) {
            return Err(Stopped::Expired);
        }
        let l = step().ok_or(Stopped::GaveUp)?;
        let done = gains
            .last()
            .is_some_and(|prev| (&l - prev).amax() <= CONVERGED * l.amax().max(f64::MIN_POSITIVE));
        gains.push(l);
        if done {
            return Ok(KalmanGains {
                gains,
                converged: true,
            });
        }
    }
    Ok(KalmanGains {
        gains,
        converged: false,
    })
}

/// The recursion on P itself: O(N³) a step.
fn direct_gains(
    disc: &Discrete,
    output: usize,
    w: f64,
    p0: f64,
    max_steps: usize,
    deadline: Option<Instant>,
) -> Result<KalmanGains, Expired> {
    let ns = disc.ad.nrows();
    let mut p = DMatrix::identity(ns, ns) * p0;
    iterate(max_steps, deadline, || {
        // Update: S = C P C' + W, L = P C' / S, P = (I - L C) P.
        let pc = p.column(output).into_owned();
        let s = pc[output] + w;
        let l = &pc / s;
        p -= &l * pc.transpose();
        // Predict: P = Ad P Ad' + Qd.
        p = &disc.ad * &p * disc.ad.transpose() + &disc.qd;
        p = (&p + p.transpose()) * 0.5;
        Some(l)
    })
    // The direct step never gives up: only the deadline stops it.
    .map_err(|_| Expired)
}

/// The same recursion on X = V⁻¹ P V⁻ᴴ, where Ad = V Λ V⁻¹: the update is the rank-one
/// X -= g gᴴ / s with g = X c, c = Vᴴ e_output, s = cᴴ X c + W, and L = Re(V g) / s; the
/// prediction is X_ij = λ_i conj(λ_j) X_ij + (V⁻¹ Qd V⁻ᴴ)_ij. [`Stopped::GaveUp`] when Ad has no
/// well conditioned eigenbasis, or the recursion loses it.
fn modal_gains(
    disc: &Discrete,
    output: usize,
    w: f64,
    p0: f64,
    max_steps: usize,
    deadline: Option<Instant>,
) -> Result<KalmanGains, Stopped> {
    let ns = disc.ad.nrows();
    let Frame { modal, q, x0 } = Frame::of(disc).ok_or(Stopped::GaveUp)?;
    let (v, lambda) = (&modal.v, &modal.values);
    let x = |i: usize, j: usize| x0[(i, j)] * p0;
    let c: Vec<c64> = (0..ns).map(|i| v[(output, i)].conj()).collect();
    // g = X c, kept up to date by each step's pass over X.
    let mut g = Split::zeros(ns);
    for (j, cj) in c.iter().enumerate() {
        for i in 0..ns {
            let t = x(i, j) * cj;
            g.re[i] += t.re;
            g.im[i] += t.im;
        }
    }
    // Rows of X, Q and V in blocks, one for each thread of the pool where the steps are long
    // enough to share; every element is computed as on one thread, so the gains are the same.
    let blocks = if ns >= SHARED_FROM {
        rayon::current_num_threads().min(ns / BLOCK_ROWS).max(1)
    } else {
        1
    };
    let mut rows: Vec<Rows> = (0..blocks)
        .map(|b| {
            let r = b * ns / blocks..(b + 1) * ns / blocks;
            Rows {
                x: Split::of(&r, ns, x),
                q: Split::of(&r, ns, |i, j| q[(i, j)]),
                v: Split::of(&r, ns, |i, j| v[(i, j)]),
                lambda: Split::of(&r, 1, |i, _| lambda[i]),
                next: Split::zeros(r.len()),
                rows: r,
            }
        })
        .collect();
    let columns = Arc::new(Columns {
        lambda: lambda.iter().map(|z| z.conj()).collect(),
        c,
    });
    let mut step = move |map: &Blocks| {
        let s = columns
            .c
            .iter()
            .zip(g.re.iter().zip(&g.im))
            .map(|(ci, (re, im))| (ci.conj() * c64::new(*re, *im)).re)
            .sum::<f64>()
            + w;
        // Not positive, or NaN: the recursion has lost its way.
        if s.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let shared = Arc::new(Step {
            g: std::mem::replace(&mut g, Split::zeros(ns)),
            scale: 1.0 / s,
            columns: columns.clone(),
        });
        let mut l = DVector::zeros(ns);
        for (block, part) in map(rows.drain(..).map(|r| (r, shared.clone())).collect()) {
            let r = block.rows.clone();
            l.rows_mut(r.start, r.len()).copy_from_slice(&part);
            g.re[r.clone()].copy_from_slice(&block.next.re);
            g.im[r].copy_from_slice(&block.next.im);
            rows.push(block);
        }
        l /= s;
        l.iter().all(|v| v.is_finite()).then_some(l)
    };
    // Each pass compiled for the widest lanes the CPU has (pulp's dispatch, as faer's): AVX2
    // on most x86-64, where a build for the baseline has only SSE2's two.
    let arch = pulp::Arch::new();
    let work = move |(mut block, shared): (Rows, Arc<Step>)| {
        let part = arch.dispatch(Pass {
            rows: &mut block,
            step: &shared,
        });
        (block, part)
    };
    if blocks == 1 {
        let alone = |items: Vec<_>| items.into_iter().map(work).collect();
        return iterate(max_steps, deadline, || step(&alone));
    }
    with_crew(&work, |crew| {
        iterate(max_steps, deadline, || step(&|items| crew.map(items)))
    })
}

/// The recursion's frame: Ad = V Λ V⁻¹, and in its coordinates Q = V⁻¹ Qd V⁻ᴴ and X(0) / p0
/// = V⁻¹ V⁻ᴴ; None when Ad has no well conditioned eigenbasis.
struct Frame {
    modal: dense::Modal,
    q: Mat<c64>,
    x0: Mat<c64>,
}

impl Frame {
    fn of(disc: &Discrete) -> Option<Self> {
        let ns = disc.ad.nrows();
        let modal = dense::modal(&disc.ad, MAX_CONDITION)?;
        let v_inv = &modal.v_inv;
        let qd = Mat::<c64>::from_fn(ns, ns, |i, j| c64::new(disc.qd[(i, j)], 0.0));
        let q = v_inv * qd * v_inv.adjoint();
        let x0 = v_inv * v_inv.adjoint();
        Some(Self { modal, q, x0 })
    }
}

/// The state dimension from which a step's passes are shared among the pool's threads: below,
/// a step (about 3 ns an element of X) is too short for the hand-over.
const SHARED_FROM: usize = 128;

/// The fewest rows of a block: on a pool of many threads, a step is not cut finer than the
/// hand-over of its blocks is worth.
const BLOCK_ROWS: usize = 64;

/// A step's passes over the blocks, on one thread or the crew's: each block back with its
/// rows of L.
type Blocks<'a> = dyn Fn(Vec<(Rows, Arc<Step>)>) -> Vec<(Rows, Vec<f64>)> + 'a;

/// What every block reads in a step: g (whole) and 1 / s, and the columns' constants.
struct Step {
    g: Split,
    scale: f64,
    columns: Arc<Columns>,
}

/// conj(λ_j) and c_j of every column j.
struct Columns {
    lambda: Vec<c64>,
    c: Vec<c64>,
}

/// A block of rows of the recursion: its rows of X, Q and V (every column), of Λ, and of the
/// next g.
struct Rows {
    rows: std::ops::Range<usize>,
    x: Split,
    q: Split,
    v: Split,
    lambda: Split,
    next: Split,
}

/// One step on a block of rows: its rows of L (before the division by s), then of X = Λ (X -
/// g gᴴ / s) Λᴴ + Q and of the next g = X c, in one pass over X.
///
/// The complex products of num_complex written out on split parts: the same operations in the
/// same order as the recursion on `c64`, so the same bits (a test holds it to that), in lanes
/// of any width (IEEE operations give the same bits in any width; Rust fuses none).
struct Pass<'a> {
    rows: &'a mut Rows,
    step: &'a Step,
}

impl pulp::WithSimd for Pass<'_> {
    type Output = Vec<f64>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Vec<f64> {
        let Pass { rows, step } = self;
        let (g, m) = (&step.g, rows.rows.len());
        let columns = &step.columns;
        let mut l = vec![0.0; m];
        for (j, (gr, gi)) in g.re.iter().zip(&g.im).enumerate() {
            let col = j * m..(j + 1) * m;
            let (vr, vi) = (&rows.v.re[col.clone()], &rows.v.im[col]);
            for ((li, vr), vi) in l.iter_mut().zip(vr).zip(vi) {
                *li += vr * gr - vi * gi;
            }
        }
        let next = &mut rows.next;
        next.re.fill(0.0);
        next.im.fill(0.0);
        let (nr, ni) = (&mut next.re[..m], &mut next.im[..m]);
        let (lr, li) = (&rows.lambda.re[..m], &rows.lambda.im[..m]);
        let (gr, gi) = (&g.re[rows.rows.clone()], &g.im[rows.rows.clone()]);
        let (gr, gi) = (&gr[..m], &gi[..m]);
        for (j, (lj, cj)) in columns.lambda.iter().zip(&columns.c).enumerate() {
            let gj = g.at(j).conj() * step.scale;
            let col = j * m..(j + 1) * m;
            let (xr, xi) = (&mut rows.x.re[col.clone()], &mut rows.x.im[col.clone()]);
            let (qr, qi) = (&rows.q.re[col.clone()], &rows.q.im[col]);
            let (xr, xi, qr, qi) = (&mut xr[..m], &mut xi[..m], &qr[..m], &qi[..m]);
            for i in 0..m {
                let (br, bi) = (gr[i] * gj.re - gi[i] * gj.im, gr[i] * gj.im + gi[i] * gj.re);
                let (dr, di) = (xr[i] - br, xi[i] - bi);
                let (mr, mi) = (lr[i] * lj.re - li[i] * lj.im, lr[i] * lj.im + li[i] * lj.re);
                let (er, ei) = (mr * dr - mi * di, mr * di + mi * dr);
                let (yr, yi) = (er + qr[i], ei + qi[i]);
                xr[i] = yr;
                xi[i] = yi;
                nr[i] += yr * cj.re - yi * cj.im;
                ni[i] += yr * cj.im + yi * cj.re;
            }
        }
        l
    }
}

/// A complex matrix (column-major) or vector with its real and imaginary parts apart, so that
/// the recursion's loops run on plain f64 lanes.
struct Split {
    re: Vec<f64>,
    im: Vec<f64>,
}

impl Split {
    /// Rows `rows` of the matrix `at` with `cols` columns.
    fn of(rows: &std::ops::Range<usize>, cols: usize, at: impl Fn(usize, usize) -> c64) -> Self {
        let all: Vec<c64> = (0..cols)
            .flat_map(|j| rows.clone().map(move |i| (i, j)))
            .map(|(i, j)| at(i, j))
            .collect();
        Self {
            re: all.iter().map(|z| z.re).collect(),
            im: all.iter().map(|z| z.im).collect(),
        }
    }

    fn zeros(n: usize) -> Self {
        Self {
            re: vec![0.0; n],
            im: vec![0.0; n],
        }
    }

    fn at(&self, i: usize) -> c64 {
        c64::new(self.re[i], self.im[i])
    }
}

impl KalmanGains {
    pub fn at(&self, k: usize) -> &DVector<f64> {
        &self.gains[k.min(self.gains.len() - 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use esaa_model::{discretize, Lti, Params, Plant};

    /// Largest relative difference between two gain sequences, and whether both have the
    /// same length.
    fn gap(a: &KalmanGains, b: &KalmanGains) -> (f64, bool) {
        let worst = a
            .gains
            .iter()
            .zip(&b.gains)
            .map(|(x, y)| (x - y).amax() / y.amax())
            .fold(0.0, f64::max);
        (worst, a.gains.len() == b.gains.len())
    }

    #[test]
    fn modal_recursion_matches_the_direct_one() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut cases = vec![
            Params::default(),
            Params {
                actuators: 1,
                ..Params::default()
            },
            // Undamped: every eigenvalue of Ad on the unit circle.
            Params {
                actuators: 4,
                c1: 0.0,
                c2: 0.0,
                ..Params::default()
            },
        ];
        for _ in 0..4 {
            cases.push(Params {
                actuators: rng.random_range(2..16),
                k1: rng.random_range(1.0..8.0),
                k2: rng.random_range(0.1..1.0),
                c1: rng.random_range(0.1..0.5),
                c2: rng.random_range(0.01..0.1),
                m: rng.random_range(1e-3..5e-3),
                ..Params::default()
            });
        }
        for params in &cases {
            let lti = Lti::new(params);
            let disc = discretize(&lti, params.v, 1e-3);
            let out = params.actuators * 2 - 1;
            let direct = direct_gains(&disc, out, params.w, 0.01, 3000, None).unwrap();
            let modal = modal_gains(&disc, out, params.w, 0.01, 3000, None)
                .ok()
                .expect("the chain has a well-conditioned eigenbasis");
            let (worst, same_length) = gap(&modal, &direct);
            assert!(
                worst < 1e-9 && same_length,
                "n = {}: gains differ by {worst:e} relative, {} vs {} steps",
                params.actuators,
                modal.gains.len(),
                direct.gains.len()
            );
        }
    }

    /// The modal recursion as it was written on `c64` (before its loops were split into real
    /// and imaginary lanes): the reference the split loops must meet to the bit.
    fn modal_gains_on_c64(
        disc: &Discrete,
        output: usize,
        w: f64,
        p0: f64,
        max_steps: usize,
        deadline: Option<Instant>,
    ) -> Result<KalmanGains, Stopped> {
        let ns = disc.ad.nrows();
        let Frame { modal, q, x0 } = Frame::of(disc).ok_or(Stopped::GaveUp)?;
        let (v, lambda) = (&modal.v, &modal.values);
        // Column-major copies: the loop below walks columns.
        let q: Vec<c64> = (0..ns * ns).map(|k| q[(k % ns, k / ns)]).collect();
        let mut x: Vec<c64> = (0..ns * ns).map(|k| x0[(k % ns, k / ns)] * p0).collect();
        let v: Vec<c64> = (0..ns * ns).map(|k| v[(k % ns, k / ns)]).collect();
        let c: Vec<c64> = (0..ns).map(|i| v[i * ns + output].conj()).collect();
        let mut g = vec![c64::new(0.0, 0.0); ns];
        iterate(max_steps, deadline, || {
            g.fill(c64::new(0.0, 0.0));
            for (col, cj) in x.chunks_exact(ns).zip(&c) {
                for (gi, xij) in g.iter_mut().zip(col) {
                    *gi += xij * cj;
                }
            }
            let s = c
                .iter()
                .zip(&g)
                .map(|(ci, gi)| (ci.conj() * gi).re)
                .sum::<f64>()
                + w;
            let mut l = DVector::zeros(ns);
            for (col, gj) in v.chunks_exact(ns).zip(&g) {
                for (li, vij) in l.iter_mut().zip(col) {
                    *li += vij.re * gj.re - vij.im * gj.im;
                }
            }
            l /= s;
            if !(s > 0.0 && l.iter().all(|v| v.is_finite())) {
                return None;
            }
            let scale = 1.0 / s;
            for (j, (col, qcol)) in x.chunks_exact_mut(ns).zip(q.chunks_exact(ns)).enumerate() {
                let (gj, lj) = (g[j].conj() * scale, lambda[j].conj());
                for (i, (xij, qij)) in col.iter_mut().zip(qcol).enumerate() {
                    *xij = lambda[i] * lj * (*xij - g[i] * gj) + qij;
                }
            }
            Some(l)
        })
    }

    #[test]
    fn the_split_loops_give_the_c64_recursions_gains_to_the_bit() {
        for (n, steps) in [(1, 3000), (3, 3000), (10, 2000), (17, 300), (40, 50)] {
            let params = Params {
                actuators: n,
                ..Params::default()
            };
            let disc = discretize(&Lti::new(&params), params.v, 1e-3);
            let out = params.actuators * 2 - 1;
            let split = modal_gains(&disc, out, params.w, 0.01, steps, None)
                .ok()
                .unwrap();
            let plain = modal_gains_on_c64(&disc, out, params.w, 0.01, steps, None)
                .ok()
                .unwrap();
            assert_eq!(split.converged, plain.converged, "n = {n}");
            let bits = |k: &KalmanGains| -> Vec<u64> {
                k.gains
                    .iter()
                    .flat_map(|g| g.iter().map(|x| x.to_bits()))
                    .collect()
            };
            assert_eq!(split.gains.len(), plain.gains.len(), "n = {n}");
            assert!(bits(&split) == bits(&plain), "n = {n}: not the same bits");
        }
    }

    #[test]
    fn a_defective_transition_takes_the_direct_route() {
        // A Jordan block has no eigenbasis: the modal route must refuse it, not mislead.
        let ad = DMatrix::from_row_slice(2, 2, &[0.9, 1.0, 0.0, 0.9]);
        assert!(dense::modal(&ad, MAX_CONDITION).is_none());
        let disc = Discrete {
            h: 1e-3,
            ad: ad.clone(),
            bd: DMatrix::zeros(2, 1),
            gamma: DMatrix::zeros(2, 2),
            qd: DMatrix::identity(2, 2) * 1e-3,
            qd_factor: DMatrix::identity(2, 2),
        };
        let gains = kalman_gains(&disc, 1, 0.01, 0.01, 500, None).unwrap();
        let direct = direct_gains(&disc, 1, 0.01, 0.01, 500, None).unwrap();
        assert_eq!(gains.gains, direct.gains);
    }

    #[test]
    fn the_recursion_stops_at_its_deadline_on_either_route() {
        let params = Params::default();
        let disc = discretize(&Lti::new(&params), params.v, 1e-3);
        let past = Some(Instant::now());
        let out = params.actuators * 2 - 1;
        assert_eq!(
            kalman_gains(&disc, out, params.w, 0.01, 1000, past).err(),
            Some(Expired)
        );
        assert_eq!(
            direct_gains(&disc, out, params.w, 0.01, 1000, past).err(),
            Some(Expired)
        );
        let later = Some(Instant::now() + std::time::Duration::from_secs(3600));
        assert!(kalman_gains(&disc, out, params.w, 0.01, 1000, later).is_ok());
    }

    #[test]
    fn estimate_converges_on_the_noisy_plant() {
        // Open loop with a known force: the estimation error shrinks well below the output noise.
        let params = Params {
            actuators: 3,
            ..Params::default()
        };
        let lti = Lti::new(&params);
        let h = 1e-3;
        let disc = discretize(&lti, params.v, h);
        let out = 2 * params.actuators - 1;
        let kg = kalman_gains(&disc, out, params.w, 0.01, 100_000, None).unwrap();
        assert!(kg.converged, "{} steps", kg.gains.len());
        let mut plant = Plant::new(params).unwrap();
        let mut z: DVector<f64> = DVector::zeros(lti.states());
        let u = DVector::from_vec(vec![0.1, 0.0, 0.05]);
        let mut sq = 0.0f64;
        let steps = 20_000;
        for k in 0..steps {
            let innov = plant.y() - z[out];
            z += kg.at(k) * innov;
            if k >= steps / 2 {
                sq += (z[out] - plant.y_true()).powi(2);
            }
            plant.step(u.as_slice(), h).unwrap();
            z = &disc.ad * &z + &disc.bd * &u;
        }
        let mse = sq / (steps / 2) as f64;
        assert!(
            mse < 0.2 * 0.01,
            "estimate mse {mse} vs noise variance 0.01"
        );
    }
}
