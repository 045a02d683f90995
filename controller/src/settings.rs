//! Controller settings with the paper's values as defaults.

use serde::{Deserialize, Serialize};

/// A setting that failed validation: which one and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct InvalidSetting {
    pub field: &'static str,
    pub reason: String,
}

/// The largest weight R on a force: beyond it the Riccati equations are badly scaled.
pub const MAX_R: f64 = 1e9;

/// The most the thermal mode multiplies a weight by: past it the force is all but off, and
/// the Riccati equations stay well scaled.
pub const MAX_WEIGHT: f64 = 1e6;

/// Longest active or rest time, s.
pub const MAX_SELECTION_TIME: f64 = 1e5;

fn within(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), InvalidSetting> {
    esaa_model::out_of_range(value, lo, hi, unit)
        .map_or(Ok(()), |reason| Err(InvalidSetting { field, reason }))
}

fn check(field: &'static str, value: f64, ok: bool, what: &str) -> Result<(), InvalidSetting> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(InvalidSetting {
            field,
            reason: format!("must be finite and {what}, got {value:?}"),
        })
    }
}

/// Weights and noise model of the LQG design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Design {
    /// Discount rate gamma of J = 1/2 int e^{-gamma t} (e'Qe + u'Ru) dt, 1/s.
    pub gamma: f64,
    /// Weight Q on the tracking error e = C z - y_d (the paper's "Q = 60 I").
    #[serde(rename = "Q")]
    pub q: f64,
    /// Weight R on each force: R = r I.
    #[serde(rename = "R")]
    pub r: f64,
    /// Initial estimate covariance P(0) = p0 I.
    #[serde(rename = "P0")]
    pub p0: f64,
    /// Process-noise intensity assumed by the estimator.
    #[serde(rename = "V")]
    pub v: f64,
    /// Measurement-noise variance per sample assumed by the estimator, cm².
    #[serde(rename = "W")]
    pub w: f64,
}

impl Default for Design {
    fn default() -> Self {
        Self {
            gamma: 0.5,
            q: 60.0,
            r: 0.01,
            p0: 0.01,
            v: 0.002,
            w: 0.01,
        }
    }
}

impl Design {
    /// Every weight within a range that keeps the Riccati equations well scaled.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        within("gamma", self.gamma, 1e-6, 1e3, "1/s")?;
        // Q = 0 prices no tracking error: the tracker then has nothing to minimise but effort,
        // and the Riccati solve of the discounted problem has no verified solution.
        within("Q", self.q, 1e-9, 1e9, "")?;
        within("R", self.r, 1e-9, MAX_R, "")?;
        within("P0", self.p0, 0.0, 1e6, "")?;
        within("V", self.v, 0.0, 1e6, "")?;
        within(
            "W",
            self.w,
            1e-12,
            1e6,
            "cm2 (> 0: the estimator divides by it)",
        )?;
        Ok(())
    }
}

/// Which actuators drive the array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// All actuators all the time (the paper's case 3).
    Full,
    /// Phase 2 switching between sets of K* actuators.
    Switching,
    /// All actuators, each force weighted by its predicted temperature: R_i = R (1 + ΔT^_i /
    /// theta)^p, the gains re-solved every `reweight_period` (docs/thermal.md).
    Thermal,
}

/// The two-phase selection: Phase 1 picks K*, Phase 2 switches between sets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Selection {
    pub mode: Mode,
    /// Price beta of one active actuator in J(G) = J*(G) + beta Tr(G).
    pub beta: f64,
    /// T: how long a set stays on, s.
    pub active_time: f64,
    /// T~: the least rest before an actuator may be chosen again, s.
    pub rest_time: f64,
    /// Whether consecutive sets overlap (soft switching).
    pub overlap: bool,
    /// T^, s; defaults to (T - T~) / 2. Must not exceed min(T, T~).
    pub overlap_time: Option<f64>,
    /// Pins K*: Phase 1 is then reported, not used.
    pub kstar: Option<usize>,
    /// Thermal mode: theta, the temperature rise (above T_amb) that multiplies a force's
    /// weight by 2^p.
    pub temperature_scale: f64,
    /// Thermal mode: the exponent p of the weight law.
    pub weight_exponent: f64,
    /// Thermal mode: how often the weights and gains follow the predicted temperatures, s.
    pub reweight_period: f64,
}

impl Default for Selection {
    fn default() -> Self {
        Self {
            mode: Mode::Switching,
            beta: 0.015,
            active_time: 7.5,
            rest_time: 2.5,
            overlap: true,
            overlap_time: None,
            kstar: None,
            temperature_scale: 0.1,
            weight_exponent: 2.0,
            reweight_period: 0.1,
        }
    }
}

impl Selection {
    pub fn validate(&self, actuators: usize) -> Result<(), InvalidSetting> {
        within("beta", self.beta, 0.0, 1e6, "")?;
        check(
            "active_time",
            self.active_time,
            self.active_time > 0.0 && self.active_time <= MAX_SELECTION_TIME,
            &format!("> 0 and <= {MAX_SELECTION_TIME:e} s"),
        )?;
        check(
            "rest_time",
            self.rest_time,
            (0.0..=self.active_time).contains(&self.rest_time),
            "between 0 and active_time (T~ <= T)",
        )?;
        // T^, given or (T - T~)/2, sets the switching period Delta = T - T^ in either mode.
        let t_hat = self
            .overlap_time
            .unwrap_or((self.active_time - self.rest_time) / 2.0);
        let most = self.active_time.min(self.rest_time);
        check(
            "overlap_time",
            t_hat,
            (0.0..=most).contains(&t_hat),
            &format!("(T^, given or (T - T~)/2) between 0 and min(T, T~) = {most} s"),
        )?;
        within("temperature_scale", self.temperature_scale, 1e-9, 1e9, "")?;
        within("weight_exponent", self.weight_exponent, 0.0, 8.0, "")?;
        within(
            "reweight_period",
            self.reweight_period,
            1e-6,
            MAX_SELECTION_TIME,
            "s",
        )?;
        if let Some(k) = self.kstar {
            if k == 0 || k > actuators {
                return Err(InvalidSetting {
                    field: "kstar",
                    reason: format!("must be between 1 and the {actuators} actuators, got {k}"),
                });
            }
        }
        Ok(())
    }

    /// The thermal mode's weight on a force whose actuator is `rise` above ambient:
    /// R (1 + max(rise, 0) / theta)^p, capped at [`MAX_WEIGHT`] times R and at [`MAX_R`]
    /// (unless R itself is larger).
    pub fn thermal_weight(&self, r: f64, rise: f64) -> f64 {
        let factor = (1.0 + rise.max(0.0) / self.temperature_scale).powf(self.weight_exponent);
        (r * factor.min(MAX_WEIGHT)).min(MAX_R.max(r))
    }

    /// The thermal mode's period in steps of `h`: `reweight_period` rounded, at least one.
    pub fn reweight_steps(&self, h: f64) -> u64 {
        ((self.reweight_period / h).round() as u64).max(1)
    }

    /// The longest, s, a controller of this selection stepped every `h` may hold a command
    /// beyond its own work: in the thermal mode the last step of a period waits up to one
    /// period of real time for its re-solve when the loop runs ahead of real time
    /// (docs/thermal.md). A master adds it to its command timeout.
    pub fn hold(&self, h: f64) -> f64 {
        if self.mode == Mode::Thermal {
            self.reweight_steps(h) as f64 * h
        } else {
            0.0
        }
    }

    /// T^: the overlap of consecutive sets (0 without overlap).
    pub fn overlap_duration(&self) -> f64 {
        if self.overlap {
            self.overlap_time
                .unwrap_or((self.active_time - self.rest_time) / 2.0)
        } else {
            0.0
        }
    }

    /// Delta: the time between switches, T - T^ with T^ = (T - T~)/2 unless given.
    pub fn switch_period(&self) -> f64 {
        let nominal = self
            .overlap_time
            .unwrap_or((self.active_time - self.rest_time) / 2.0);
        self.active_time - nominal
    }

    /// How long each set stays on: T with overlap, Delta without.
    pub fn on_time(&self) -> f64 {
        if self.overlap {
            self.active_time
        } else {
            self.switch_period()
        }
    }
}
