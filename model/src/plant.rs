//! The plant stepper: advances (state, temperatures) by h with the input held constant.

use crate::{discretize, Discrete, InvalidParam, Lti, Params, Thermal};
use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::sync::Arc;

/// Why a step was refused; the plant is left unchanged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("step size must be finite and > 0, got {0}")]
    BadStep(f64),
    #[error("expected {expected} inputs, got {got}")]
    InputLength { expected: usize, got: usize },
    #[error("input u[{index}] is not finite ({value})")]
    NonFiniteInput { index: usize, value: f64 },
}

/// How many step sizes keep their discretisation cached (fixed-step masters use one; variable
/// ones shorten steps now and then).
const CACHE: usize = 4;

/// The simulated array: true state z, temperatures, seeded noise, measured output.
#[derive(Clone, Debug)]
pub struct Plant {
    params: Params,
    lti: Lti,
    thermal: Thermal,
    cache: Vec<(Arc<Discrete>, f64)>, // (discretisation, thermal decay e^{-a h})
    z: DVector<f64>,
    temps: DVector<f64>,
    applied: DVector<f64>,
    rng: ChaCha8Rng,
    /// Measurement noise of the current sample, drawn once per step so y is stable between reads.
    meas_noise: f64,
    saturations: u64,
    // Scratch, so that a step allocates nothing once its h is cached.
    next: DVector<f64>,
    xi: DVector<f64>,
}

impl Plant {
    pub fn new(params: Params) -> Result<Self, InvalidParam> {
        params.validate()?;
        let lti = Lti::new(&params);
        let (ns, n) = (lti.states(), params.actuators);
        let thermal = Thermal {
            a: params.a,
            b: params.b,
            t_amb: params.t_amb,
        };
        let mut plant = Self {
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            params,
            lti,
            thermal,
            cache: Vec::with_capacity(CACHE),
            z: DVector::zeros(ns),
            temps: DVector::zeros(n),
            applied: DVector::zeros(n),
            meas_noise: 0.0,
            saturations: 0,
            next: DVector::zeros(ns),
            xi: DVector::zeros(ns),
        };
        plant.reset();
        Ok(plant)
    }

    /// Back to rest: z = 0, T = T_amb, the noise generator re-seeded.
    pub fn reset(&mut self) {
        self.z.fill(0.0);
        self.temps.fill(self.params.t_amb);
        self.applied.fill(0.0);
        self.saturations = 0;
        self.rng = ChaCha8Rng::seed_from_u64(self.params.seed);
        self.meas_noise = self.draw_measurement_noise();
    }

    /// Advances by `h` with `u` (cN) held constant. Forces beyond `u_max` are saturated.
    pub fn step(&mut self, u: &[f64], h: f64) -> Result<(), StepError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::BadStep(h));
        }
        let n = self.params.actuators;
        if u.len() != n {
            return Err(StepError::InputLength {
                expected: n,
                got: u.len(),
            });
        }
        if let Some((index, &value)) = u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StepError::NonFiniteInput { index, value });
        }
        for (dst, &src) in self.applied.iter_mut().zip(u) {
            *dst = match self.params.u_max {
                Some(lim) if src.abs() > lim => {
                    self.saturations += 1;
                    src.clamp(-lim, lim)
                }
                _ => src,
            };
        }
        let (disc, decay) = self.discrete(h);
        self.next.gemv(1.0, &disc.ad, &self.z, 0.0);
        self.next.gemv(1.0, &disc.bd, &self.applied, 1.0);
        if self.params.noise && self.params.v > 0.0 {
            for x in self.xi.iter_mut() {
                *x = StandardNormal.sample(&mut self.rng);
            }
            self.next.gemv(1.0, &disc.qd_factor, &self.xi, 1.0);
        }
        std::mem::swap(&mut self.z, &mut self.next);
        for (t, &ui) in self.temps.iter_mut().zip(self.applied.iter()) {
            *t = self.thermal.step(*t, ui, h, decay);
        }
        self.meas_noise = self.draw_measurement_noise();
        Ok(())
    }

    fn draw_measurement_noise(&mut self) -> f64 {
        if self.params.noise && self.params.w > 0.0 {
            let xi: f64 = StandardNormal.sample(&mut self.rng);
            self.params.w.sqrt() * xi
        } else {
            0.0
        }
    }

    /// The discretisation for `h`, computed once per distinct step size.
    fn discrete(&mut self, h: f64) -> (Arc<Discrete>, f64) {
        if let Some((d, decay)) = self.cache.iter().find(|(d, _)| d.h == h) {
            return (d.clone(), *decay);
        }
        let d = Arc::new(discretize(&self.lti, self.params.v, h));
        if self.cache.len() == CACHE {
            self.cache.remove(0);
        }
        let decay = self.thermal.decay(h);
        self.cache.push((d.clone(), decay));
        (d, decay)
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    pub fn lti(&self) -> &Lti {
        &self.lti
    }

    /// Measured end displacement y = x_2n + w, cm.
    pub fn y(&self) -> f64 {
        self.y_true() + self.meas_noise
    }

    /// True end displacement x_2n, cm.
    pub fn y_true(&self) -> f64 {
        self.z[2 * self.params.actuators - 1]
    }

    /// Full state [x_1..x_2n, v_1..v_2n] (cm, cm/s).
    pub fn state(&self) -> &DVector<f64> {
        &self.z
    }

    /// Mass positions x_1..x_2n, cm.
    pub fn positions(&self) -> &[f64] {
        &self.z.as_slice()[..2 * self.params.actuators]
    }

    /// Mass velocities v_1..v_2n, cm/s.
    pub fn velocities(&self) -> &[f64] {
        &self.z.as_slice()[2 * self.params.actuators..]
    }

    /// Actuator temperatures T_1..T_n.
    pub fn temperatures(&self) -> &[f64] {
        self.temps.as_slice()
    }

    /// Forces applied during the last step, after saturation.
    pub fn applied(&self) -> &[f64] {
        self.applied.as_slice()
    }

    /// How many force samples the `u_max` limit has clipped since the last reset.
    pub fn saturations(&self) -> u64 {
        self.saturations
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet(n: usize) -> Params {
        Params {
            actuators: n,
            noise: false,
            ..Params::default()
        }
    }

    #[test]
    fn constant_force_settles_at_the_static_contraction() {
        let mut p = Plant::new(quiet(3)).unwrap();
        for _ in 0..20_000 {
            p.step(&[0.343, 0.0, 0.0], 1e-3).unwrap();
        }
        assert!((p.y_true() - 1.0).abs() < 1e-6, "y = {}", p.y_true());
        assert_eq!(p.y(), p.y_true());
        // T = (b u² / a)(1 - e^{-a t}) for the driven actuator, the others stay at ambient.
        let t = p.temperatures();
        let expected = 0.343f64.powi(2) / 0.1 * (1.0 - (-0.1f64 * 20.0).exp());
        assert!((t[0] - expected).abs() < 1e-9 * expected);
        assert_eq!(&t[1..], &[0.0, 0.0]);
    }

    #[test]
    fn same_seed_same_noise_and_reset_restarts_it() {
        let run = |p: &mut Plant| {
            (0..100)
                .map(|_| {
                    p.step(&[0.1, 0.2], 1e-3).unwrap();
                    p.y()
                })
                .collect::<Vec<_>>()
        };
        let params = Params {
            actuators: 2,
            ..Params::default()
        };
        let mut a = Plant::new(params.clone()).unwrap();
        let mut b = Plant::new(params.clone()).unwrap();
        let first = run(&mut a);
        assert_eq!(first, run(&mut b));
        a.reset();
        assert_eq!(first, run(&mut a));
        let mut c = Plant::new(Params { seed: 2, ..params }).unwrap();
        assert_ne!(first, run(&mut c));
    }

    #[test]
    fn bad_steps_are_refused_and_change_nothing() {
        let mut p = Plant::new(quiet(2)).unwrap();
        p.step(&[0.1, 0.1], 1e-3).unwrap();
        let before = p.state().clone();
        assert_eq!(p.step(&[0.1, 0.1], 0.0), Err(StepError::BadStep(0.0)));
        assert!(matches!(
            p.step(&[0.1], 1e-3),
            Err(StepError::InputLength { .. })
        ));
        assert!(matches!(
            p.step(&[0.1, f64::NAN], 1e-3),
            Err(StepError::NonFiniteInput { index: 1, .. })
        ));
        assert_eq!(p.state(), &before);
    }

    #[test]
    fn u_max_saturates_and_counts() {
        let mut p = Plant::new(Params {
            u_max: Some(0.5),
            ..quiet(2)
        })
        .unwrap();
        p.step(&[2.0, -0.1], 1e-3).unwrap();
        assert_eq!(p.applied(), &[0.5, -0.1]);
        assert_eq!(p.saturations(), 1);
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        let err = Plant::new(Params {
            actuators: 0,
            ..Params::default()
        })
        .unwrap_err();
        assert_eq!(err.field, "actuators");
    }
}
