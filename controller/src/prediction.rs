//! What a design does in expectation, computed instead of simulated: the mean and the covariance
//! of esaa's own sampled loop from rest (the plant's exact step with its band-limited noise, the
//! time-varying Kalman filter, one fixed tracker gain, the reference generator), and from them
//! the expected temperature of every actuator and the expected tracking error.
//!
//! The loop is linear and its noises Gaussian, so both are exact (up to rounding), with no force
//! limit. Per step, with e = z - ẑ⁻ the prior's error, d the prior's deviation from its mean, L
//! the step's Kalman gain, C the measured output and K_z the gain's plant columns:
//! - e' = Ad (I - L C) e - Ad L v + w: the filter's error, whatever the gain;
//! - d' = (Ad - Bd K_z) m with m = d + L (C e + v), the estimate's deviation after the update;
//! - u = ū - K_z m, so Var(u_i) = (K_z M K_z')_ii with M = Var(m);
//! - z - E z = d + e, so E[(y - y_ref)²] = (ȳ - y_ref)² + Var(d + e)_yy;
//! - E T_i follows the thermal model's exact step with E u_i² = ū_i² + Var(u_i) (it is linear in
//!   u²).
//!
//! The mean loop is the noise-free run (E ẑ = E z from rest). The covariance stops being
//! propagated once the Kalman gains have converged and it no longer changes; its last value then
//! holds to the end.

use crate::estimator::{kalman_gains, KalmanGains};
use crate::solvers::dense::{mul, mul_to, view};
use crate::solvers::SolveError;
use crate::{Design, Reference, TrackingProblem, MAX_R};
use esaa_model::{discretize, Discrete, Lti, Params, Thermal};
use nalgebra::{DMatrix, DVector};

/// Why a design could not be predicted.
#[derive(Debug, thiserror::Error)]
pub enum PredictionError {
    #[error("the tracker: {0}")]
    Tracker(#[from] SolveError),
    #[error("dt = {dt} s is not a whole number of the plant's noise intervals of {noise_step} s")]
    NoiseGrid { dt: f64, noise_step: f64 },
    #[error("u_max = {0} clips the forces: the loop is then not linear, and no prediction of it is exact")]
    Clipped(f64),
    #[error("weights: {0} values for {1} actuators")]
    Weights(usize, usize),
    #[error("weights: R_{index} = {value} is not in [1e-9, {MAX_R:e}] (the range of R)")]
    Weight { index: usize, value: f64 },
}

impl PredictionError {
    /// Whether the weights asked for are at fault (not the design).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Self::Weights(..) | Self::Weight { .. })
    }
}

/// The prediction of a run of `steps` steps of `h` in which every actuator is on with the force
/// weights `weights` (R = diag(weights)): the design's estimator and tracker, the plant's true
/// noise (`plant`, none when its noise is off) and thermal constants.
pub fn full_actuation(
    lti: &Lti,
    reference: &Reference,
    design: &Design,
    plant: &Params,
    h: f64,
    steps: usize,
    weights: &[f64],
) -> Result<Prediction, PredictionError> {
    let n = lti.inputs();
    if weights.len() != n {
        return Err(PredictionError::Weights(weights.len(), n));
    }
    if let Some((i, &value)) =
        (weights.iter().enumerate()).find(|(_, r)| !(1e-9..=MAX_R).contains(*r))
    {
        return Err(PredictionError::Weight {
            index: i + 1,
            value,
        });
    }
    if let Some(limit) = plant.u_max {
        return Err(PredictionError::Clipped(limit));
    }
    let all: Vec<usize> = (0..n).collect();
    let tracker = TrackingProblem::new(lti, reference, design).solve_weighted(&all, weights)?;
    let disc = discretize(lti, design.v, h);
    let output = lti.states() / 2 - 1;
    let kalman =
        kalman_gains(&disc, output, design.w, design.p0, steps.max(1), None).expect("no deadline");
    let (v, w) = if plant.noise {
        (plant.v, plant.w)
    } else {
        (0.0, 0.0)
    };
    let fine = discretize(lti, 0.0, plant.noise_step);
    let process = process_noise(&fine, v, h).ok_or(PredictionError::NoiseGrid {
        dt: h,
        noise_step: plant.noise_step,
    })?;
    let fd = (reference.f() * h).exp();
    Ok(predict(&Loop {
        disc: &disc,
        output,
        kalman: &kalman,
        gain: &tracker.gain,
        fd: &fd,
        r0: &reference.r0(),
        process: &process,
        measurement: w,
        thermal: Thermal::of(plant),
        steps,
    }))
}

/// The loop a prediction is of.
pub struct Loop<'a> {
    /// The controller's model, sampled at the run's step.
    pub disc: &'a Discrete,
    /// Index of the measured output in the state.
    pub output: usize,
    pub kalman: &'a KalmanGains,
    /// `u = -gain [ẑ; r]` (n x (states + reference)).
    pub gain: &'a DMatrix<f64>,
    /// The reference generator over one step, and its start; `y_ref = r[0]`.
    pub fd: &'a DMatrix<f64>,
    pub r0: &'a DVector<f64>,
    /// The plant's process noise accumulated over one step, and its measurement-noise variance.
    pub process: &'a DMatrix<f64>,
    pub measurement: f64,
    pub thermal: Thermal,
    /// Steps of the run (its trace's rows).
    pub steps: usize,
}

/// The expected outcome of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// The largest expected temperature of each actuator over the run's rows.
    pub peak: Vec<f64>,
    /// The expected mean squared tracking error of the true output over the rows, cm².
    pub mse: f64,
    /// The step from which the covariance was held (the run's length if never).
    pub stationary_from: usize,
}

/// Relative change of the covariance below which it is taken as stationary.
const STATIONARY: f64 = 1e-14;

/// The process noise the plant puts on one step of `h`: on each of its `h / noise_step`
/// intervals a constant force of covariance V / noise_step on every state (`fine` is the model
/// sampled at the noise step). `None` when h is not a whole number of noise intervals.
pub fn process_noise(fine: &Discrete, v: f64, h: f64) -> Option<DMatrix<f64>> {
    let pieces = h / fine.h;
    let m = pieces.round();
    if !(m >= 1.0 && (pieces - m).abs() <= 1e-9 * m) {
        return None;
    }
    let one = &fine.gamma * fine.gamma.transpose() * (v / fine.h);
    let mut q = one.clone();
    for _ in 1..m as usize {
        q = &fine.ad * q * fine.ad.transpose() + &one;
    }
    Some(q)
}

/// The prediction of `l`'s run.
pub fn predict(l: &Loop<'_>) -> Prediction {
    let (ns, n) = (l.disc.ad.nrows(), l.gain.nrows());
    let kz = l.gain.columns(0, ns).into_owned();
    let kr = l.gain.columns(ns, l.gain.ncols() - ns).into_owned();
    let (ad, bd) = (&l.disc.ad, &l.disc.bd);
    let closed = ad - bd * &kz;
    let o = l.output;
    let w = l.measurement;
    // Covariances: of e, between e and d, of d.
    let mut see = DMatrix::<f64>::zeros(ns, ns);
    let mut sed = DMatrix::<f64>::zeros(ns, ns);
    let mut sdd = DMatrix::<f64>::zeros(ns, ns);
    let (mut var_u, mut var_y) = (DVector::<f64>::zeros(n), 0.0);
    let mut held = false;
    let mut stationary_from = l.steps;
    let mut zbar = DVector::<f64>::zeros(ns);
    let mut r = l.r0.clone();
    let mut temps = vec![l.thermal.t_amb; n];
    let mut peak = temps.clone();
    let decay = l.thermal.decay(l.disc.h);
    let mut se = 0.0;
    for k in 0..l.steps {
        if !held {
            let lk = l.kalman.at(k);
            // M = Var(d + L (C e + v)): with a = Σ_e· C' (column o) the cross terms are rank one.
            let see_c = see.column(o).into_owned();
            let sde_c = sed.row(o).transpose();
            let mut m = sdd.clone();
            m += lk * sde_c.transpose() + &sde_c * lk.transpose();
            m += lk * lk.transpose() * (see[(o, o)] + w);
            let km = mul(view(&kz), view(&m));
            for i in 0..n {
                var_u[i] = km.row(i).dot(&kz.row(i));
            }
            var_y = sdd[(o, o)] + 2.0 * sed[(o, o)] + see[(o, o)];
            // Cov(e, m) = Σed + Σee C' L' ; then the step.
            let cov_em = &sed + &see_c * lk.transpose();
            // G = Ad (I - L C): C picks the output, so only Ad's column o changes.
            let ad_l = ad * lk;
            let mut g = ad.clone();
            g.column_mut(o).axpy(-1.0, &ad_l, 1.0);
            // The n³ products by faer's kernels (a 30 s run at n = 25: 20 s against nalgebra's 35).
            let mut next_ee = l.process + &ad_l * ad_l.transpose() * w;
            mul_to(
                &mut next_ee,
                view(&mul(view(&g), view(&see))),
                view(&g).transpose(),
                true,
            );
            let mut inner = &ad_l * lk.transpose() * (-w);
            mul_to(&mut inner, view(&g), view(&cov_em), true);
            let next_ed = mul(view(&inner), view(&closed).transpose());
            let next_dd = mul(
                view(&mul(view(&closed), view(&m))),
                view(&closed).transpose(),
            );
            let change =
                (&next_ee - &see).amax() + (&next_ed - &sed).amax() + (&next_dd - &sdd).amax();
            let size = next_ee.amax() + next_ed.amax() + next_dd.amax();
            // The gains settled: converged, or changing by less than the tolerance.
            let next_l = l.kalman.at(k + 1);
            let settled = (k + 1 >= l.kalman.gains.len() && l.kalman.converged)
                || (next_l - lk).amax() <= STATIONARY * lk.amax();
            see = next_ee;
            sed = next_ed;
            sdd = next_dd;
            if settled && change <= STATIONARY * size {
                held = true;
                stationary_from = k + 1;
            }
        }
        // The row of step k: its error and temperatures, then the step.
        let err = zbar[o] - r[0];
        se += err * err + var_y;
        for (p, t) in peak.iter_mut().zip(&temps) {
            *p = p.max(*t);
        }
        let ubar = -(&kz * &zbar) - &kr * &r;
        for i in 0..n {
            let u_rms = (ubar[i] * ubar[i] + var_u[i]).sqrt();
            temps[i] = l.thermal.step(temps[i], u_rms, l.disc.h, decay);
        }
        zbar = ad * &zbar + bd * &ubar;
        r = l.fd * &r;
    }
    Prediction {
        peak,
        mse: se / l.steps.max(1) as f64,
        stationary_from,
    }
}
