//! Plant parameters with the paper's values as defaults.

use serde::{Deserialize, Serialize};

/// A parameter that failed validation: which one and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct InvalidParam {
    pub field: &'static str,
    pub reason: String,
}

impl InvalidParam {
    pub fn new(field: &'static str, reason: impl Into<String>) -> Self {
        Self {
            field,
            reason: reason.into(),
        }
    }
}

/// Physical, noise and thermal parameters of the array. Field names are the scenario keys (and,
/// later, the FMU variable names). Every field has the paper's value as its default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Number of actuators in series, n >= 1 (2n masses, 4n states).
    pub actuators: usize,
    /// Parallel strands, rigidly linked: m~ = alpha m, k~ = alpha k, c~ = alpha c.
    pub alpha: f64,
    /// External link stiffness (between actuators, and actuator 1 to the wall), N/m = cN/cm.
    pub k1: f64,
    /// Internal link stiffness (the two masses of one actuator), N/m.
    pub k2: f64,
    /// External link damping, N s/m.
    pub c1: f64,
    /// Internal link damping, N s/m.
    pub c2: f64,
    /// Mass of one coil, kg.
    pub m: f64,
    /// Master switch for process and measurement noise; `false` gives a deterministic run.
    pub noise: bool,
    /// Continuous process-noise intensity on every one of the 4n states (V = zeta² V I).
    #[serde(rename = "V")]
    pub v: f64,
    /// Measurement-noise variance of each sample of y, cm².
    #[serde(rename = "W")]
    pub w: f64,
    /// Sample time of the noise, s: process noise is band-limited white noise of intensity V held
    /// for each interval of this length, and each interval has one measurement-noise sample. The
    /// noise is thus a function of time alone, the same whatever steps the plant is advanced by.
    pub noise_step: f64,
    /// Seed of the noise generator (ChaCha8): same seed, same noise sequence.
    pub seed: u64,
    /// Thermal decay rate a of dT/dt = -a (T - T_amb) + b u², 1/s.
    pub a: f64,
    /// Heating gain b per cN² of force.
    pub b: f64,
    /// Ambient temperature (temperatures are rises above it unless calibrated).
    #[serde(rename = "T_amb")]
    pub t_amb: f64,
    /// Optional force limit |u_i| <= u_max, cN; forces beyond it are saturated and counted.
    pub u_max: Option<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            actuators: 10,
            alpha: 1.0,
            k1: 4.0,
            k2: 0.343,
            c1: 0.318,
            c2: 0.053,
            m: 2.94e-3,
            noise: true,
            v: 0.002,
            w: 0.01,
            noise_step: 1e-3,
            seed: 1,
            a: 0.1,
            b: 1.0,
            t_amb: 0.0,
            u_max: None,
        }
    }
}

impl Params {
    /// Checks every field against [`RANGES`]; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidParam> {
        if !(1..=MAX_ACTUATORS).contains(&self.actuators) {
            return Err(InvalidParam::new(
                "actuators",
                format!("must be 1..={MAX_ACTUATORS}, got {}", self.actuators),
            ));
        }
        for &(field, lo, hi, unit) in RANGES {
            let value = match field {
                "alpha" => self.alpha,
                "k1" => self.k1,
                "k2" => self.k2,
                "c1" => self.c1,
                "c2" => self.c2,
                "m" => self.m,
                "V" => self.v,
                "W" => self.w,
                "noise_step" => self.noise_step,
                "a" => self.a,
                "b" => self.b,
                "T_amb" => self.t_amb,
                "u_max" => match self.u_max {
                    Some(u) => u,
                    None => continue,
                },
                _ => unreachable!("RANGES names only fields of Params"),
            };
            within(field, value, lo, hi, unit)?;
        }
        Ok(())
    }

    /// Number of states, 4n: 2n positions then 2n velocities.
    pub fn states(&self) -> usize {
        4 * self.actuators
    }

    /// Whether the plant draws any noise at all.
    pub fn noisy(&self) -> bool {
        self.noise && (self.v > 0.0 || self.w > 0.0)
    }
}

/// The largest array: its model has 4n = 800 states, its discretisation a 1800 x 1800 matrix
/// exponential (26 MB), so no valid array can exhaust memory or overflow a size.
pub const MAX_ACTUATORS: usize = 200;

/// Allowed range (inclusive) and unit of every numeric parameter: wide enough for any
/// soft-actuator array, narrow enough that the chain's matrices, a step and the heating b u²
/// stay finite, and that no parameter makes a step's work unbounded (noise_step).
pub const RANGES: &[(&str, f64, f64, &str)] = &[
    ("alpha", 1e-3, 1e3, ""),
    ("k1", 1e-6, 1e6, "N/m"),
    ("k2", 1e-6, 1e6, "N/m"),
    ("c1", 0.0, 1e6, "N s/m"),
    ("c2", 0.0, 1e6, "N s/m"),
    ("m", 1e-9, 1e3, "kg"),
    ("V", 0.0, 1e6, ""),
    ("W", 0.0, 1e6, "cm2"),
    ("noise_step", 1e-6, 1e3, "s"),
    ("a", 0.0, 1e6, "1/s"),
    ("b", 0.0, 1e6, ""),
    ("T_amb", -1e6, 1e6, ""),
    ("u_max", 1e-9, 1e9, "cN"),
];

fn within(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), InvalidParam> {
    out_of_range(value, lo, hi, unit).map_or(Ok(()), |reason| Err(InvalidParam::new(field, reason)))
}

/// Why `value` is not a finite number in [lo, hi] (`unit` named), or `None` when it is: the one
/// wording of a range check, for the plant's parameters and the controller's settings.
pub fn out_of_range(value: f64, lo: f64, hi: f64, unit: &str) -> Option<String> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        return None;
    }
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    Some(format!("must be in [{lo:e}, {hi:e}]{unit}, got {value}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let p = Params::default();
        assert_eq!(
            (p.actuators, p.k1, p.k2, p.c1, p.c2),
            (10, 4.0, 0.343, 0.318, 0.053)
        );
        assert_eq!(p.m, 2.94e-3);
        p.validate().unwrap();
    }

    #[test]
    fn bad_values_name_the_field() {
        type Break = fn(&mut Params);
        let cases: [(Break, &str); 11] = [
            (|p| p.actuators = 0, "actuators"),
            (|p| p.actuators = 1 << 32, "actuators"),
            (|p| p.m = -1.0, "m"),
            (|p| p.k2 = f64::NAN, "k2"),
            (|p| p.c1 = -0.1, "c1"),
            (|p| p.w = f64::INFINITY, "W"),
            (|p| p.u_max = Some(0.0), "u_max"),
            (|p| p.k1 = 1e300, "k1"),
            (|p| p.m = 1e-300, "m"),
            (|p| p.noise_step = 5e-324, "noise_step"),
            (|p| p.b = 1e300, "b"),
        ];
        for (break_it, field) in cases {
            let mut p = Params::default();
            break_it(&mut p);
            assert_eq!(p.validate().unwrap_err().field, field);
        }
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let err = toml::from_str::<Params>("k3 = 1.0").unwrap_err();
        assert!(err.to_string().contains("k3"), "{err}");
    }
}
