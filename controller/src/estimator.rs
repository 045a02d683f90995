//! The state estimator: the sampled-data form of the paper's Kalman-Bucy filter.
//!
//! The plant is sampled every h with y[k] = C z[k] + w[k], Var w = W, and driven by a held force,
//! so the exact discrete-time Kalman filter on (Ad, Bd, Qd) of the ZOH discretisation is the
//! Kalman-Bucy filter for that measurement (intensity W h) with no integration error. Unlike an
//! explicit integration of the Riccati ODE it is stable for any step and any stiffness.
//!
//! The covariance recursion does not depend on the data, so the gains L[k] are computed once,
//! before the run, until they converge; the control tick then only reads them.

use esaa_model::Discrete;
use nalgebra::{DMatrix, DVector};

/// Gains L[0], L[1], ... of the measurement update z+ = z- + L[k] (y[k] - C z-); past the last
/// one the filter is in steady state and the last gain holds.
#[derive(Clone, Debug)]
pub struct KalmanGains {
    pub gains: Vec<DVector<f64>>,
    /// Whether the recursion converged (otherwise it stopped at the step cap).
    pub converged: bool,
}

/// Relative change of L at which the recursion counts as converged.
const CONVERGED: f64 = 1e-12;

/// Runs the Riccati recursion from P(0) = p0 I for a scalar measurement of state `output`
/// (C = e_output'), measurement variance `w`, for at most `max_steps` steps.
pub fn kalman_gains(
    disc: &Discrete,
    output: usize,
    w: f64,
    p0: f64,
    max_steps: usize,
) -> KalmanGains {
    let ns = disc.ad.nrows();
    let mut p = DMatrix::identity(ns, ns) * p0;
    let mut gains: Vec<DVector<f64>> = Vec::new();
    let mut converged = false;
    for _ in 0..max_steps.max(1) {
        // Update: S = C P C' + W, L = P C' / S, P = (I - L C) P.
        let pc = p.column(output).into_owned();
        let s = pc[output] + w;
        let l = &pc / s;
        p -= &l * pc.transpose();
        // Predict: P = Ad P Ad' + Qd.
        p = &disc.ad * &p * disc.ad.transpose() + &disc.qd;
        p = (&p + p.transpose()) * 0.5;
        let done = gains
            .last()
            .is_some_and(|prev| (&l - prev).amax() <= CONVERGED * l.amax().max(f64::MIN_POSITIVE));
        gains.push(l);
        if done {
            converged = true;
            break;
        }
    }
    KalmanGains { gains, converged }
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
        let kg = kalman_gains(&disc, out, params.w, 0.01, 100_000);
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
