//! The plant stepper: advances (state, temperatures) by h with the input held constant.
//!
//! Noise lives on a fixed time grid of `noise_step` intervals, not on the caller's steps: on
//! interval j the process noise is a constant force w_j ~ N(0, V / noise_step) on every state
//! (band-limited white noise of intensity V), and y carries one measurement sample v_j ~ N(0, W).
//! The draws for interval j are made in order when time enters it, so a run stepped at 1 ms, at
//! 0.5 ms or at irregular steps sees the same noise path, and an FMU master cannot change the
//! physics by its choice of communication steps.

use crate::action::{Action, Sparse};
use crate::{discretize, Discrete, InvalidParam, Lti, Params, Thermal};
use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Why a step or a restore was refused; the plant is left unchanged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("step size must be finite and > 0, got {0}")]
    BadStep(f64),
    #[error("expected {expected} inputs, got {got}")]
    InputLength { expected: usize, got: usize },
    #[error("input u[{index}] is not finite ({value})")]
    NonFiniteInput { index: usize, value: f64 },
    #[error("snapshot does not fit this plant: {0}")]
    Snapshot(String),
    #[error("a step of {h} s spans {intervals:.3e} noise intervals of {noise_step} s; at most {limit:.3e} per step for this plant's {states} states (take shorter steps or a longer noise_step)")]
    TooLong {
        h: f64,
        noise_step: f64,
        intervals: f64,
        limit: f64,
        states: usize,
    },
    #[error(
        "the step from t = {at} s made {what} non-finite ({value}); the plant is left as it was before the step"
    )]
    NonFinite { what: String, value: f64, at: f64 },
}

/// The most noise intervals one step may span (each draws its noise samples).
pub const MAX_INTERVALS_PER_STEP: f64 = 1e6;
/// The most multiply-adds the pieces of one step may take: with process noise each noise
/// interval is one exact piece, a product with the ns x (2 ns + n) discretisation, so the number
/// of intervals a step may span falls with the state size (5.6e5 at n = 10, 1 400 at n = 200),
/// bounding a call's time alike at every n.
pub const MAX_STEP_WORK: f64 = 2e9;

/// How many step lengths keep their dense discretisation cached.
const CACHE: usize = 6;
/// A length within this relative distance of a cached one takes the cached discretisation and
/// an exact correction over the difference (the ulps by which a master's h varies).
const NEAR: f64 = 1e-6;
/// Multiply-adds of a new dense discretisation, per cubed size of its matrix exponential
/// (Pade 13 with scaling and squaring: ~6 products plus the squarings).
const EXPM_WORK: f64 = 30.0;
/// A discretisation this cheap (small arrays: n <= 15) is worth computing for any new length
/// while the cache has room: its product per piece then beats the action's ~10 sparse ones.
const CHEAP_EXPM: f64 = 1e8;
/// How many lengths a plant with cheap discretisations keeps: the dozen h a master's ulps give,
/// or the pieces a step that is no divisor of the noise interval cuts.
const CHEAP_CACHE: usize = 16;
/// A step ending within this fraction of a noise interval of its end is taken to end on it, so
/// that rounding in a master's t(k+1) - t(k) cannot shift the noise grid.
const SNAP: f64 = 1e-9;

/// Everything that evolves in a plant, for saving and restoring it (FMU state, replays).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub z: Vec<f64>,
    pub temperatures: Vec<f64>,
    pub applied: Vec<f64>,
    pub saturations: u64,
    /// Index of the current noise interval and the time already spent in it, s.
    pub interval: u64,
    pub offset: f64,
    /// Position of the noise generator in its stream (the seed comes from the parameters).
    pub rng_word_pos: u128,
    pub process_noise: Vec<f64>,
    pub measurement_noise: f64,
    /// The step lengths with a dense discretisation, oldest first: which route a piece takes
    /// depends on them (`Plant::advance`), so a restored plant continues bit for bit.
    #[serde(default)]
    pub lengths: Vec<f64>,
}

/// The simulated array: true state z, temperatures, seeded noise, measured output.
#[derive(Clone, Debug)]
pub struct Plant {
    params: Params,
    lti: Lti,
    thermal: Thermal,
    cache: Vec<Dense>,
    /// The exact step for lengths with no discretisation cached (see [`Plant::advance`]).
    action: Action,
    b: Sparse,
    /// The force on every state over the current piece, B u + w (scratch).
    force: DVector<f64>,
    now: Evolving,
    /// The state before the step in progress, to go back to when it turns non-finite.
    before: Evolving,
    // Scratch, so that a step allocates nothing once its h is cached.
    next: DVector<f64>,
}

/// Everything a step changes.
#[derive(Clone, Debug)]
struct Evolving {
    z: DVector<f64>,
    temps: DVector<f64>,
    applied: DVector<f64>,
    rng: ChaCha8Rng,
    interval: u64,
    offset: f64,
    /// w_j of the current interval (zero when process noise is off).
    process_noise: DVector<f64>,
    /// v_j of the current interval, so y is stable between reads.
    meas_noise: f64,
    saturations: u64,
}

impl Evolving {
    /// `self = other` without allocating (the sizes are the plant's).
    fn copy_from(&mut self, other: &Evolving) {
        self.z.copy_from(&other.z);
        self.temps.copy_from(&other.temps);
        self.applied.copy_from(&other.applied);
        self.rng.clone_from(&other.rng);
        self.interval = other.interval;
        self.offset = other.offset;
        self.process_noise.copy_from(&other.process_noise);
        self.meas_noise = other.meas_noise;
        self.saturations = other.saturations;
    }
}

impl Plant {
    pub fn new(params: Params) -> Result<Self, InvalidParam> {
        params.validate()?;
        let lti = Lti::new(&params);
        let (ns, n) = (lti.states(), params.actuators);
        let thermal = Thermal::of(&params);
        let (action, b) = (Action::new(&lti.a), Sparse::from_dense(&lti.b));
        let now = Evolving {
            z: DVector::zeros(ns),
            temps: DVector::zeros(n),
            applied: DVector::zeros(n),
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            interval: 0,
            offset: 0.0,
            process_noise: DVector::zeros(ns),
            meas_noise: 0.0,
            saturations: 0,
        };
        let mut plant = Self {
            params,
            lti,
            thermal,
            cache: Vec::with_capacity(CACHE),
            action,
            b,
            force: DVector::zeros(ns),
            before: now.clone(),
            now,
            next: DVector::zeros(ns),
        };
        plant.reset();
        Ok(plant)
    }

    /// Back to rest: z = 0, T = T_amb, time 0, the noise generator re-seeded.
    pub fn reset(&mut self) {
        self.now.z.fill(0.0);
        self.now.temps.fill(self.params.t_amb);
        self.now.applied.fill(0.0);
        self.now.saturations = 0;
        self.now.rng = ChaCha8Rng::seed_from_u64(self.params.seed);
        self.now.interval = 0;
        self.now.offset = 0.0;
        self.draw_interval_noise();
    }

    /// Advances by `h` with `u` (cN) held constant. Forces beyond `u_max` are saturated. A step
    /// that is refused or whose state turns non-finite leaves the plant unchanged.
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
        let delta = self.params.noise_step;
        let intervals = (self.now.offset + h) / delta;
        let limit = self.max_intervals();
        if intervals > limit {
            return Err(StepError::TooLong {
                h,
                noise_step: delta,
                intervals,
                limit,
                states: self.lti.states(),
            });
        }
        self.before.copy_from(&self.now);
        for (dst, &src) in self.now.applied.iter_mut().zip(u) {
            *dst = match self.params.u_max {
                Some(lim) if src.abs() >= lim => {
                    self.now.saturations += 1;
                    src.clamp(-lim, lim)
                }
                _ => src,
            };
        }
        if self.process_noise_on() {
            self.step_in_intervals(h);
        } else {
            self.step_in_one_piece(h);
        }
        self.check_finite()
    }

    /// With process noise: one exact piece per noise interval (the force w_j changes there).
    fn step_in_intervals(&mut self, h: f64) {
        let delta = self.params.noise_step;
        let mut remaining = h;
        while remaining > 0.0 {
            let room = delta - self.now.offset;
            let crosses = remaining >= room - SNAP * delta;
            let tau = if crosses { room } else { remaining };
            self.advance(tau);
            remaining -= tau;
            if remaining < SNAP * delta {
                remaining = 0.0;
            }
            if crosses {
                self.now.interval += 1;
                self.now.offset = 0.0;
                self.draw_interval_noise();
            } else {
                self.now.offset += tau;
            }
        }
    }

    /// Without process noise the forces are constant over the whole step: one exact piece. The
    /// noise grid still advances (with the measurement samples of the intervals crossed, drawn
    /// in order), so the noise path stays a function of time alone.
    fn step_in_one_piece(&mut self, h: f64) {
        let delta = self.params.noise_step;
        self.advance(h);
        let end = self.now.offset + h;
        // Whole intervals crossed, with an end within SNAP of a boundary taken to lie on it.
        let crossed = ((end / delta) + SNAP).floor();
        // Checked in `step`: crossed <= MAX_INTERVALS_PER_STEP + 1.
        let whole = crossed as u64;
        self.now.offset = (end - crossed * delta).max(0.0);
        if self.now.offset < SNAP * delta || self.now.offset >= delta {
            self.now.offset = 0.0;
        }
        for _ in 0..whole {
            self.now.interval += 1;
            self.draw_interval_noise();
        }
    }

    /// After a step: every state, temperature and the output finite, or back to before it.
    fn check_finite(&mut self) -> Result<(), StepError> {
        let n = self.params.actuators;
        let bad = (self.now.z.iter().enumerate())
            .find(|(_, v)| !v.is_finite())
            .map(|(j, &v)| {
                let name = if j < 2 * n {
                    format!("x[{}]", j + 1)
                } else {
                    format!("v[{}]", j + 1 - 2 * n)
                };
                (name, v)
            })
            .or_else(|| {
                (self.now.temps.iter().enumerate())
                    .find(|(_, v)| !v.is_finite())
                    .map(|(i, &v)| (format!("T[{}]", i + 1), v))
            })
            .or_else(|| (!self.y().is_finite()).then(|| ("y".to_string(), self.y())));
        let Some((what, value)) = bad else {
            return Ok(());
        };
        self.now.copy_from(&self.before);
        Err(StepError::NonFinite {
            what,
            value,
            at: self.time(),
        })
    }

    /// The noise intervals one step may span: [`MAX_INTERVALS_PER_STEP`], and with process
    /// noise (one piece an interval) [`MAX_STEP_WORK`] over a piece's work.
    fn max_intervals(&self) -> f64 {
        if !self.process_noise_on() {
            return MAX_INTERVALS_PER_STEP;
        }
        let (ns, n) = (self.lti.states() as f64, self.params.actuators as f64);
        (MAX_STEP_WORK / (ns * (2.0 * ns + n))).min(MAX_INTERVALS_PER_STEP)
    }

    /// z <- e^{A tau} z + Gamma(tau) (B u + w_j) and the thermal update, over tau within one
    /// noise interval. Three routes to the same exact step:
    /// - a length with a dense discretisation cached: z <- Ad z + Bd u + Gamma w (a constant h
    ///   gives today's numbers bit for bit);
    /// - within [`NEAR`] of a cached length h0: that step, then the action over tau - h0;
    /// - any other length: the action of the exponential on z (`action.rs`), a few sparse
    ///   products, unless it is the plant's first length or the noise interval itself (which
    ///   then get a dense discretisation, computed once), or so stiff that a discretisation is
    ///   cheaper than the action, or the array is so small that a discretisation is cheap and
    ///   the cache has room.
    ///
    /// So no sequence of lengths costs more than a few products per piece, and a new dense
    /// discretisation (a matrix exponential of size 2 ns + n: seconds at n = 200) is computed
    /// for at most the first length and the noise interval.
    fn advance(&mut self, tau: f64) {
        let decay = match self.route(tau) {
            Route::Dense(disc, decay) => {
                self.dense(&disc);
                decay
            }
            Route::Near(disc) => {
                self.dense(&disc);
                self.correct(tau - disc.h);
                self.thermal.decay(tau)
            }
            Route::Action => {
                self.correct(tau);
                self.thermal.decay(tau)
            }
        };
        for (t, &ui) in self.now.temps.iter_mut().zip(self.now.applied.iter()) {
            *t = self.thermal.step(*t, ui, tau, decay);
        }
    }

    /// z <- Ad z + Bd u + Gamma w with a dense discretisation.
    fn dense(&mut self, disc: &Discrete) {
        self.next.gemv(1.0, &disc.ad, &self.now.z, 0.0);
        self.next.gemv(1.0, &disc.bd, &self.now.applied, 1.0);
        if self.process_noise_on() {
            self.next
                .gemv(1.0, &disc.gamma, &self.now.process_noise, 1.0);
        }
        std::mem::swap(&mut self.now.z, &mut self.next);
    }

    /// z <- e^{A tau} z + Gamma(tau) (B u + w), by the action.
    fn correct(&mut self, tau: f64) {
        let applied = &self.now.applied;
        self.b.gemv(&mut self.force, 1.0, applied);
        if self.process_noise_on() {
            self.force += &self.now.process_noise;
        }
        self.action.apply(&mut self.now.z, &self.force, tau);
    }

    fn process_noise_on(&self) -> bool {
        self.params.noise && self.params.v > 0.0
    }

    /// The draws of a new interval, always in the same order: v_j, then w_j.
    fn draw_interval_noise(&mut self) {
        self.now.meas_noise = if self.params.noise && self.params.w > 0.0 {
            let xi: f64 = StandardNormal.sample(&mut self.now.rng);
            self.params.w.sqrt() * xi
        } else {
            0.0
        };
        if self.process_noise_on() {
            let scale = (self.params.v / self.params.noise_step).sqrt();
            for x in self.now.process_noise.iter_mut() {
                let xi: f64 = StandardNormal.sample(&mut self.now.rng);
                *x = scale * xi;
            }
        }
    }

    /// How many dense lengths this plant keeps.
    fn capacity(&self) -> usize {
        let size = (2 * self.lti.states() + self.lti.inputs()) as f64;
        if EXPM_WORK * size.powi(3) <= CHEAP_EXPM {
            CHEAP_CACHE
        } else {
            CACHE
        }
    }

    /// How to take a piece of length `h` (see [`Plant::advance`]).
    fn route(&mut self, h: f64) -> Route {
        let lti = &self.lti;
        if let Some(e) = self.cache.iter_mut().find(|e| e.h == h) {
            return Route::Dense(e.get(lti), e.decay);
        }
        if let Some(e) = (self.cache.iter_mut()).find(|e| (e.h - h).abs() <= NEAR * e.h) {
            return Route::Near(e.get(lti));
        }
        let expm = EXPM_WORK * ((2 * self.lti.states() + self.lti.inputs()) as f64).powi(3);
        let must =
            self.cache.is_empty() || h == self.params.noise_step || self.action.cost(h) > expm;
        let cheap = expm <= CHEAP_EXPM && self.cache.len() < CHEAP_CACHE;
        if !(must || cheap) {
            return Route::Action;
        }
        if self.cache.len() >= CACHE.max(self.capacity()) {
            self.cache.remove(0);
        }
        let mut e = Dense::new(h, &self.thermal);
        let d = e.get(&self.lti);
        let decay = e.decay;
        self.cache.push(e);
        Route::Dense(d, decay)
    }
}

/// A length with a dense discretisation, computed when a step first needs it: a restored
/// plant knows its lengths (they decide the routes) before it has paid for their matrices, so
/// a restore costs no matrix exponential, hostile state or not.
#[derive(Clone, Debug)]
struct Dense {
    h: f64,
    /// The thermal decay e^{-a h}.
    decay: f64,
    disc: Option<Arc<Discrete>>,
}

impl Dense {
    fn new(h: f64, thermal: &Thermal) -> Self {
        Dense {
            h,
            decay: thermal.decay(h),
            disc: None,
        }
    }

    fn get(&mut self, lti: &Lti) -> Arc<Discrete> {
        let h = self.h;
        (self
            .disc
            .get_or_insert_with(|| Arc::new(discretize(lti, 0.0, h))))
        .clone()
    }
}

/// How a piece is stepped.
enum Route {
    Dense(Arc<Discrete>, f64),
    Near(Arc<Discrete>),
    Action,
}

impl Plant {
    /// Everything needed to continue exactly from here later.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            z: self.now.z.as_slice().to_vec(),
            temperatures: self.now.temps.as_slice().to_vec(),
            applied: self.now.applied.as_slice().to_vec(),
            saturations: self.now.saturations,
            interval: self.now.interval,
            offset: self.now.offset,
            rng_word_pos: self.now.rng.get_word_pos(),
            process_noise: self.now.process_noise.as_slice().to_vec(),
            measurement_noise: self.now.meas_noise,
            lengths: self.cache.iter().map(|e| e.h).collect(),
        }
    }

    /// Continues from a snapshot of a plant with the same parameters; checks the sizes and
    /// that every number is finite, and changes nothing when it refuses.
    pub fn restore(&mut self, s: &Snapshot) -> Result<(), StepError> {
        let (ns, n) = (self.lti.states(), self.params.actuators);
        for (what, len, expected) in [
            ("z", s.z.len(), ns),
            ("temperatures", s.temperatures.len(), n),
            ("applied", s.applied.len(), n),
            ("process_noise", s.process_noise.len(), ns),
        ] {
            if len != expected {
                return Err(StepError::Snapshot(format!(
                    "{what} has {len} values, this plant needs {expected}"
                )));
            }
        }
        let values = s.z.iter().chain(&s.temperatures).chain(&s.applied);
        let values = values
            .chain(&s.process_noise)
            .chain([&s.offset, &s.measurement_noise]);
        if values.into_iter().any(|v| !v.is_finite()) {
            return Err(StepError::Snapshot("a value is not finite".into()));
        }
        if !(0.0..self.params.noise_step).contains(&s.offset) {
            return Err(StepError::Snapshot(format!(
                "offset {} lies outside the noise interval",
                s.offset
            )));
        }
        // Each length costs a discretisation to restore: as many as the cache holds, each one
        // a piece length a step could take (at most a whole step of the most intervals).
        let longest = MAX_INTERVALS_PER_STEP * self.params.noise_step;
        if s.lengths.len() > self.capacity()
            || s.lengths.iter().any(|&h| !(h > 0.0 && h <= longest))
        {
            return Err(StepError::Snapshot(format!(
                "lengths: at most {}, each in (0, {longest}] s",
                self.capacity()
            )));
        }
        let mine: Vec<f64> = self.cache.iter().map(|e| e.h).collect();
        if mine != s.lengths {
            self.cache = (s.lengths.iter())
                .map(|&h| Dense::new(h, &self.thermal))
                .collect();
        }
        self.now.z.copy_from_slice(&s.z);
        self.now.temps.copy_from_slice(&s.temperatures);
        self.now.applied.copy_from_slice(&s.applied);
        self.now.saturations = s.saturations;
        self.now.interval = s.interval;
        self.now.offset = s.offset;
        self.now.rng = ChaCha8Rng::seed_from_u64(self.params.seed);
        self.now.rng.set_word_pos(s.rng_word_pos);
        self.now.process_noise.copy_from_slice(&s.process_noise);
        self.now.meas_noise = s.measurement_noise;
        Ok(())
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    pub fn lti(&self) -> &Lti {
        &self.lti
    }

    /// Time since the last reset, s: whole noise intervals plus the offset into the current one
    /// (no drift from summing steps).
    pub fn time(&self) -> f64 {
        self.now.interval as f64 * self.params.noise_step + self.now.offset
    }

    /// Measured end displacement y = x_2n + v_j, cm.
    pub fn y(&self) -> f64 {
        self.y_true() + self.now.meas_noise
    }

    /// True end displacement x_2n, cm.
    pub fn y_true(&self) -> f64 {
        self.now.z[2 * self.params.actuators - 1]
    }

    /// Full state [x_1..x_2n, v_1..v_2n] (cm, cm/s).
    pub fn state(&self) -> &DVector<f64> {
        &self.now.z
    }

    /// Mass positions x_1..x_2n, cm.
    pub fn positions(&self) -> &[f64] {
        &self.now.z.as_slice()[..2 * self.params.actuators]
    }

    /// Mass velocities v_1..v_2n, cm/s.
    pub fn velocities(&self) -> &[f64] {
        &self.now.z.as_slice()[2 * self.params.actuators..]
    }

    /// Actuator temperatures T_1..T_n.
    pub fn temperatures(&self) -> &[f64] {
        self.now.temps.as_slice()
    }

    /// Forces applied during the last step, after saturation.
    pub fn applied(&self) -> &[f64] {
        self.now.applied.as_slice()
    }

    /// How many force samples the `u_max` limit has held (clipped, or arrived at it already
    /// limited by the controller) since the last reset.
    pub fn saturations(&self) -> u64 {
        self.now.saturations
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
    fn a_step_that_turns_non_finite_is_refused_and_changes_nothing() {
        let mut p = Plant::new(quiet(3)).unwrap();
        p.step(&[0.1, 0.2, 0.3], 1e-3).unwrap();
        let before = p.snapshot();
        let err = p.step(&[1e308, 0.0, 0.0], 1e-3).unwrap_err();
        assert!(matches!(err, StepError::NonFinite { .. }), "{err}");
        assert!(err.to_string().contains("T[1]"), "{err}");
        assert!(err.to_string().contains("from t = 0.001 s"), "{err}");
        assert_eq!(p.snapshot(), before);
        p.step(&[0.1, 0.2, 0.3], 1e-3).unwrap();
    }

    #[test]
    fn a_step_over_too_many_noise_intervals_is_refused_at_once() {
        for params in [Params::default(), quiet(10)] {
            let mut p = Plant::new(params).unwrap();
            let before = p.snapshot();
            let err = p.step(&[0.0; 10], 1e308).unwrap_err();
            assert!(matches!(err, StepError::TooLong { .. }), "{err}");
            assert_eq!(p.snapshot(), before);
        }
    }

    #[test]
    fn without_process_noise_a_long_step_is_one_exact_piece() {
        // 500 s in one step, 5e5 noise intervals: the static contraction, and the grid moved on.
        let mut long = Plant::new(quiet(2)).unwrap();
        let mut short = Plant::new(quiet(2)).unwrap();
        long.step(&[0.3, 0.3], 500.0).unwrap();
        for _ in 0..500 {
            short.step(&[0.3, 0.3], 1.0).unwrap();
        }
        assert!((long.time() - 500.0).abs() < 1e-9, "{}", long.time());
        for (a, b) in long.state().iter().zip(short.state().iter()) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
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
        // A force the controller has already limited arrives at the limit: the limit held it,
        // and it counts (esaa's controller clamps its commands, and its runs reported 0).
        p.step(&[0.5, -0.5], 1e-3).unwrap();
        assert_eq!(p.saturations(), 3);
    }

    #[test]
    fn the_noise_path_does_not_depend_on_the_steps() {
        // 10 ms in one step, at 1 ms, at 0.5 ms and at irregular steps that straddle the noise
        // grid: the same state, output and temperatures at the end.
        let params = Params {
            actuators: 2,
            ..Params::default()
        };
        let end = |steps: &[f64]| {
            let mut p = Plant::new(params.clone()).unwrap();
            for &h in steps {
                p.step(&[0.2, -0.1], h).unwrap();
            }
            (
                p.time(),
                p.y(),
                p.y_true(),
                p.state().clone(),
                p.temperatures()[0],
            )
        };
        let fixed = end(&[1e-3; 10]);
        assert!((fixed.1 - fixed.2).abs() > 1e-6, "measurement noise is on");
        let irregular = [
            3e-4, 7e-4, 2.5e-4, 2.5e-4, 5e-4, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 3e-3,
        ];
        for steps in [vec![5e-4; 20], irregular.to_vec(), vec![1e-2]] {
            let other = end(&steps);
            assert!((other.0 - 1e-2).abs() < 1e-15, "time {}", other.0);
            assert!(
                (fixed.1 - other.1).abs() < 1e-12,
                "y {} vs {}",
                fixed.1,
                other.1
            );
            assert!((&fixed.3 - &other.3).amax() < 1e-12);
            assert!((fixed.4 - other.4).abs() < 1e-12);
        }
    }

    #[test]
    fn snapshot_and_restore_continue_bit_identically() {
        let params = Params {
            actuators: 3,
            ..Params::default()
        };
        let mut a = Plant::new(params.clone()).unwrap();
        for _ in 0..7 {
            a.step(&[0.1, 0.2, 0.3], 7e-4).unwrap();
        }
        let snap = a.snapshot();
        let run = |p: &mut Plant| {
            (0..50)
                .map(|_| {
                    p.step(&[0.3, 0.0, -0.2], 1e-3).unwrap();
                    p.y()
                })
                .collect::<Vec<_>>()
        };
        let first = run(&mut a);
        let mut b = Plant::new(params).unwrap();
        b.restore(&snap).unwrap();
        assert_eq!(run(&mut b), first);
        let mut bad = snap.clone();
        bad.z.pop();
        assert!(matches!(b.restore(&bad), Err(StepError::Snapshot(_))));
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

#[cfg(test)]
mod routes {
    use super::*;

    /// (seconds per step over `steps` after the first) for steps of lengths `h(k)`.
    fn run(params: &Params, steps: usize, h: impl Fn(usize) -> f64) -> (Plant, DVector<f64>) {
        let mut p = Plant::new(params.clone()).unwrap();
        let u: Vec<f64> = (0..params.actuators).map(|i| 0.1 * i as f64).collect();
        for k in 0..steps {
            p.step(&u, h(k)).unwrap();
        }
        let z = p.state().clone();
        (p, z)
    }

    #[test]
    fn steps_that_differ_by_ulps_or_straddle_the_noise_grid_compute_no_new_discretisation() {
        // n = 20: past the sizes whose discretisations are cheap enough to keep for any length.
        for (n, most) in [(20, 2), (3, CHEAP_CACHE)] {
            for noise in [false, true] {
                let params = Params {
                    actuators: n,
                    noise,
                    ..Params::default()
                };
                // A master's h = t(k+1) - t(k): a dozen values one ulp apart.
                let t = |k: usize| k as f64 * 1e-3;
                let (p, jittered) = run(&params, 2000, |k| t(k + 1) - t(k));
                assert!(p.cache.len() <= 2, "{} discretisations", p.cache.len());
                let (_, constant) = run(&params, 2000, |_| 1e-3);
                let err = (&jittered - &constant).amax() / constant.amax();
                assert!(err < 1e-10, "noise {noise}: {err}");
                // 0.7 ms against a 1 ms noise grid: a new piece length nearly every step.
                let (p, _) = run(&params, 2000, |_| 7e-4);
                assert!(p.cache.len() <= most, "{} discretisations", p.cache.len());
            }
        }
    }

    #[test]
    fn a_constant_step_takes_the_cached_discretisation_bit_for_bit() {
        let params = Params {
            actuators: 3,
            ..Params::default()
        };
        let (_, z) = run(&params, 100, |_| 1e-3);
        // The same steps by the dense route alone, as before there were other routes.
        let lti = Lti::new(&params);
        let d = discretize(&lti, 0.0, 1e-3);
        let mut p = Plant::new(params.clone()).unwrap();
        let u: Vec<f64> = (0..3).map(|i| 0.1 * i as f64).collect();
        for _ in 0..100 {
            p.before.copy_from(&p.now);
            p.now.applied.copy_from_slice(&u);
            p.dense(&d);
            p.now.interval += 1;
            p.draw_interval_noise();
        }
        assert_eq!(p.state(), &z);
    }

    #[test]
    fn the_work_of_one_step_is_bounded_at_every_size() {
        for n in [1, 10, 200] {
            let mut p = Plant::new(Params {
                actuators: n,
                ..Params::default()
            })
            .unwrap();
            let limit = p.max_intervals();
            let ns = (4 * n) as f64;
            assert!(limit * ns * (2.0 * ns + n as f64) <= MAX_STEP_WORK * 1.0001);
            let err = p.step(&vec![0.0; n], (limit + 2.0) * 1e-3).unwrap_err();
            assert!(matches!(err, StepError::TooLong { .. }), "{err}");
        }
    }
}

#[cfg(test)]
mod restore {
    use super::*;

    #[test]
    fn a_restore_computes_no_discretisation_until_a_step_needs_one() {
        let params = Params {
            actuators: 3,
            noise: false,
            ..Params::default()
        };
        let mut a = Plant::new(params.clone()).unwrap();
        for h in [1e-3, 7e-4, 0.5] {
            a.step(&[0.1, 0.2, 0.3], h).unwrap();
        }
        let snap = a.snapshot();
        assert_eq!(snap.lengths, [1e-3, 7e-4, 0.5]);
        let mut b = Plant::new(params).unwrap();
        b.restore(&snap).unwrap();
        assert!(b.cache.iter().all(|e| e.disc.is_none()));
        a.step(&[0.3, 0.0, 0.1], 7e-4).unwrap();
        b.step(&[0.3, 0.0, 0.1], 7e-4).unwrap();
        assert_eq!(a.state(), b.state());
        assert_eq!(b.cache.iter().filter(|e| e.disc.is_some()).count(), 1);
        // Lengths no step could make are refused.
        let mut bad = snap.clone();
        bad.lengths = vec![1e300];
        assert!(matches!(b.restore(&bad), Err(StepError::Snapshot(_))));
    }
}
