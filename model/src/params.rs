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

/// A real parameter as every consumer sees it: the scenario key (also the FMU variable's name),
/// its range and unit, what it is, its default and its place in [`Params`]. [`REALS`] lists
/// them in one order, the FMU's.
pub struct Real {
    pub key: &'static str,
    /// Allowed range, inclusive.
    pub lo: f64,
    pub hi: f64,
    /// A unit of the FMU's unit table, or "".
    pub unit: &'static str,
    /// One line for the FMU's modelDescription.
    pub description: &'static str,
    /// The default as a number (an unset option as 0).
    pub default: fn() -> f64,
    pub get: fn(&Params) -> f64,
    pub set: fn(&mut Params, f64),
    /// Whether the field holds a value to check (an unset option holds none).
    pub is_set: fn(&Params) -> bool,
}

/// A field that is a real parameter: a number, or an option whose 0 means unset.
pub trait AsReal {
    fn to_real(&self) -> f64;
    fn from_real(v: f64) -> Self;
    fn is_set(&self) -> bool;
}

impl AsReal for f64 {
    fn to_real(&self) -> f64 {
        *self
    }
    fn from_real(v: f64) -> Self {
        v
    }
    fn is_set(&self) -> bool {
        true
    }
}

impl AsReal for Option<f64> {
    fn to_real(&self) -> f64 {
        self.unwrap_or(0.0)
    }
    fn from_real(v: f64) -> Self {
        (v != 0.0).then_some(v)
    }
    fn is_set(&self) -> bool {
        self.is_some()
    }
}

/// The parameter table: each field of [`Params`] once, with its default and, for a real
/// parameter, its key, range, unit and description. The struct, its `Default`, [`REALS`] (and
/// through it the validation and the FMU's variables and setters) all come from here: adding
/// a parameter is one entry.
macro_rules! params {
    ($(
        $(#[doc = $doc:literal])*
        $field:ident : $ty:ty = $default:expr
        $(, real($key:literal, [$lo:expr, $hi:expr], $unit:literal, $desc:literal))?;
    )*) => {
        /// Physical, noise and thermal parameters of the array. Field names are the scenario
        /// keys and the FMU variable names. Every field has the paper's value as its default.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct Params {
            $(
                $(#[doc = $doc])*
                $(#[serde(rename = $key)])?
                pub $field: $ty,
            )*
        }

        impl Default for Params {
            fn default() -> Self {
                Self { $($field: $default,)* }
            }
        }

        /// The real parameters, in the FMU's order (its value references 1, 2, ...).
        pub const REALS: &[Real] = &[$($(
            Real {
                key: $key,
                lo: $lo,
                hi: $hi,
                unit: $unit,
                description: $desc,
                default: || AsReal::to_real(&$default),
                get: |p: &Params| AsReal::to_real(&p.$field),
                set: |p: &mut Params, v: f64| p.$field = AsReal::from_real(v),
                is_set: |p: &Params| AsReal::is_set(&p.$field),
            },
        )?)*];
    };
}

// Ranges: wide enough for any soft-actuator array, narrow enough that the chain's matrices, a
// step and the heating b u^2 stay finite, and that no parameter makes a step's work unbounded
// (noise_step).
params! {
    /// Number of actuators in series, n >= 1 (2n masses, 4n states).
    actuators: usize = 10;
    /// External link stiffness (between actuators, and actuator 1 to the wall), N/m = cN/cm.
    k1: f64 = 4.0, real("k1", [1e-6, 1e6], "N/m",
        "External link stiffness (between actuators, and actuator 1 to the wall)");
    /// Internal link stiffness (the two masses of one actuator), N/m.
    k2: f64 = 0.343, real("k2", [1e-6, 1e6], "N/m",
        "Internal link stiffness (the two masses of one actuator)");
    /// External link damping, N s/m.
    c1: f64 = 0.318, real("c1", [0.0, 1e6], "N.s/m", "External link damping");
    /// Internal link damping, N s/m.
    c2: f64 = 0.053, real("c2", [0.0, 1e6], "N.s/m", "Internal link damping");
    /// Mass of one coil, kg.
    m: f64 = 2.94e-3, real("m", [1e-9, 1e3], "kg", "Mass of one coil");
    /// Parallel strands, rigidly linked: m~ = alpha m, k~ = alpha k, c~ = alpha c.
    alpha: f64 = 1.0, real("alpha", [1e-3, 1e3], "",
        "Parallel strands, rigidly linked (scales m, k and c)");
    /// Master switch for process and measurement noise; `false` gives a deterministic run.
    noise: bool = true;
    /// Continuous process-noise intensity on every one of the 4n states (V = zeta² V I).
    v: f64 = 0.002, real("V", [0.0, 1e6], "",
        "Continuous process-noise intensity on every state");
    /// Measurement-noise variance of each sample of y, cm².
    w: f64 = 0.01, real("W", [0.0, 1e6], "cm2",
        "Measurement-noise variance of each sample of y");
    /// Sample time of the noise, s: process noise is band-limited white noise of intensity V
    /// held for each interval of this length, and each interval has one measurement-noise
    /// sample. The noise is thus a function of time alone, the same whatever steps the plant is
    /// advanced by.
    noise_step: f64 = 1e-3, real("noise_step", [1e-6, 1e3], "s",
        "Sample time of the band-limited process noise and of the measurement noise");
    /// Seed of the noise generator (ChaCha8): same seed, same noise sequence.
    seed: u64 = 1;
    /// Thermal decay rate a of dT/dt = -a (T - T_amb) + b u², 1/s.
    a: f64 = 0.1, real("a", [0.0, 1e6], "1/s",
        "Thermal decay rate of dT/dt = -a (T - T_amb) + b u^2");
    /// Heating gain b per cN² of force.
    b: f64 = 1.0, real("b", [0.0, 1e6], "", "Heating gain per cN^2 of force");
    /// Ambient temperature (temperatures are rises above it unless calibrated).
    t_amb: f64 = 0.0, real("T_amb", [-1e6, 1e6], "",
        "Ambient temperature (temperatures are rises above it unless calibrated)");
    /// Optional force limit |u_i| <= u_max, cN; forces beyond it are saturated and counted.
    u_max: Option<f64> = None, real("u_max", [1e-9, 1e9], "cN",
        "Force limit |u_i| <= u_max; 0 means no limit");
}

impl Params {
    /// Checks every field against its range in [`REALS`]; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidParam> {
        if !(1..=MAX_ACTUATORS).contains(&self.actuators) {
            return Err(InvalidParam::new(
                "actuators",
                format!("must be 1..={MAX_ACTUATORS}, got {}", self.actuators),
            ));
        }
        for r in REALS.iter().filter(|r| (r.is_set)(self)) {
            within(r.key, (r.get)(self), r.lo, r.hi, r.unit)?;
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
    // `{value:?}`: the shortest text that reads back as the value (5e-324, not 390 digits).
    Some(format!("must be in [{lo:e}, {hi:e}]{unit}, got {value:?}"))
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
