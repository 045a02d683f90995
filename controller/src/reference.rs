//! Reference generators y_d = H r, r' = F r.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The trajectory the end of the array tracks, in cm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Reference {
    /// y_d = amplitude: F = 0, p = 1.
    Step {
        #[serde(default = "default_amplitude")]
        amplitude: f64,
    },
    /// y_d = amplitude sin(2 pi frequency t): a harmonic oscillator, p = 2.
    Sinusoid {
        #[serde(default = "default_amplitude")]
        amplitude: f64,
        /// Hz.
        #[serde(default = "default_frequency")]
        frequency: f64,
    },
}

fn default_amplitude() -> f64 {
    1.0
}

fn default_frequency() -> f64 {
    0.2
}

impl Default for Reference {
    fn default() -> Self {
        Reference::Step {
            amplitude: default_amplitude(),
        }
    }
}

/// Largest reference amplitude, cm: far beyond any soft actuator's stroke, far below where the
/// cost J and the gains lose their precision.
pub const MAX_AMPLITUDE: f64 = 1e3;
/// Highest reference frequency, Hz (a scenario's dt must also sample it: see esaa-cosim).
pub const MAX_FREQUENCY: f64 = 1e3;

impl Reference {
    /// Dimension p of the generator state r.
    pub fn dim(&self) -> usize {
        match self {
            Reference::Step { .. } => 1,
            Reference::Sinusoid { .. } => 2,
        }
    }

    /// F: r' = F r. For the sinusoid r = [A sin wt, A cos wt], so F = [[0, w], [-w, 0]].
    pub fn f(&self) -> DMatrix<f64> {
        match self {
            Reference::Step { .. } => DMatrix::zeros(1, 1),
            Reference::Sinusoid { frequency, .. } => {
                let w = 2.0 * PI * frequency;
                DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0])
            }
        }
    }

    /// H: y_d = H r.
    pub fn h(&self) -> DMatrix<f64> {
        let mut h = DMatrix::zeros(1, self.dim());
        h[(0, 0)] = 1.0;
        h
    }

    /// r(0).
    pub fn r0(&self) -> DVector<f64> {
        match *self {
            Reference::Step { amplitude } => DVector::from_element(1, amplitude),
            Reference::Sinusoid { amplitude, .. } => DVector::from_vec(vec![0.0, amplitude]),
        }
    }

    /// y_d(t) in closed form.
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            Reference::Step { amplitude } => amplitude,
            Reference::Sinusoid {
                amplitude,
                frequency,
            } => amplitude * (2.0 * PI * frequency * t).sin(),
        }
    }

    /// Checks the numbers; the error names the field.
    /// Checks amplitude and frequency against `MAX_AMPLITUDE` and `MAX_FREQUENCY`.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let (amplitude, frequency) = match *self {
            Reference::Step { amplitude } => (amplitude, 0.0),
            Reference::Sinusoid {
                amplitude,
                frequency,
            } => (amplitude, frequency),
        };
        if !(amplitude.is_finite() && amplitude.abs() <= MAX_AMPLITUDE) {
            return Err((
                "amplitude",
                format!("must be finite and within +-{MAX_AMPLITUDE:e} cm, got {amplitude:?}"),
            ));
        }
        if !(frequency.is_finite() && (0.0..=MAX_FREQUENCY).contains(&frequency)) {
            return Err((
                "frequency",
                format!("must be finite and in [0, {MAX_FREQUENCY:e}] Hz, got {frequency:?}"),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generator_reproduces_the_closed_form() {
        let r = Reference::Sinusoid {
            amplitude: 1.5,
            frequency: 0.2,
        };
        let t = 1.3;
        let rt = (r.f() * t).exp() * r.r0();
        assert!(((r.h() * rt)[0] - r.value(t)).abs() < 1e-12);
    }

    #[test]
    fn parses_with_defaults_and_rejects_unknown_keys() {
        let r: Reference = toml::from_str("kind = \"sinusoid\"").unwrap();
        assert_eq!(
            r,
            Reference::Sinusoid {
                amplitude: 1.0,
                frequency: 0.2
            }
        );
        assert!(toml::from_str::<Reference>("kind = \"step\"\nperiod = 1").is_err());
        assert!(toml::from_str::<Reference>("kind = \"ramp\"").is_err());
    }
}
