//! Controller settings with the paper's values as defaults.

use serde::{Deserialize, Serialize};

/// A setting that failed validation: which one and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct InvalidSetting {
    pub field: &'static str,
    pub reason: String,
}

fn check(field: &'static str, value: f64, ok: bool, what: &str) -> Result<(), InvalidSetting> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(InvalidSetting {
            field,
            reason: format!("must be finite and {what}, got {value}"),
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
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        check("gamma", self.gamma, self.gamma > 0.0, "> 0")?;
        check("Q", self.q, self.q >= 0.0, ">= 0")?;
        check("R", self.r, self.r > 0.0, "> 0")?;
        check("P0", self.p0, self.p0 >= 0.0, ">= 0")?;
        check("V", self.v, self.v >= 0.0, ">= 0")?;
        check(
            "W",
            self.w,
            self.w > 0.0,
            "> 0 (the estimator divides by it)",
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
        }
    }
}

impl Selection {
    pub fn validate(&self, actuators: usize) -> Result<(), InvalidSetting> {
        check("beta", self.beta, self.beta >= 0.0, ">= 0")?;
        check(
            "active_time",
            self.active_time,
            self.active_time > 0.0,
            "> 0",
        )?;
        check(
            "rest_time",
            self.rest_time,
            (0.0..=self.active_time).contains(&self.rest_time),
            "between 0 and active_time (T~ <= T)",
        )?;
        if let Some(t) = self.overlap_time {
            check("overlap_time", t, t >= 0.0, ">= 0")?;
        }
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
