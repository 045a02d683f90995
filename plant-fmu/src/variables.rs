//! The plant's variable table: the one source of truth for its names, value references,
//! causality, variability, initial, start values, units and descriptions. modelDescription.xml,
//! the GUID and every get/set check of the FMI layer are derived from it.

pub use esaa_fmi_export::variables::*;

/// The largest array: the model's (the value-reference layout below would allow 999).
pub const MAX_ACTUATORS: usize = esaa_model::MAX_ACTUATORS;
const _: () = assert!(
    MAX_ACTUATORS <= 999,
    "value references of arrays are base + 1..=999"
);

const _: () = assert!(
    esaa_model::REALS.len() < (vr::SEED - vr::REALS) as usize,
    "the real parameters' value references run into the seed's"
);

/// Value references: scalars below 100, arrays in blocks of 1000 (index i at base + i).
pub mod vr {
    /// The real parameters of `esaa_model::REALS`, in its order: the first at 1.
    pub const REALS: u32 = 1;
    pub const SEED: u32 = 20;
    pub const ACTUATORS: u32 = 21;
    pub const SATURATIONS: u32 = 22;
    pub const NOISE: u32 = 30;
    pub const Y: u32 = 40;
    pub const Y_TRUE: u32 = 41;
    pub const U: u32 = 1000;
    pub const T: u32 = 2000;
    pub const X: u32 = 3000;
    pub const VEL: u32 = 5000;
}

/// The arrays of FMI 3.0: T and u of n elements, x and v of n rows of 2 (the two masses of
/// each actuator, as the table numbers them).
pub const ARRAYS: &[Array] = &[
    Array {
        name: "T",
        description: "Temperatures of the actuators",
        columns: 1,
    },
    Array {
        name: "u",
        description: "Forces of the actuators; > 0 contracts one",
        columns: 1,
    },
    Array {
        name: "x",
        description: "Displacements of the masses towards the wall, two a row: an actuator's",
        columns: 2,
    },
    Array {
        name: "v",
        description: "Velocities of the masses, two a row: an actuator's",
        columns: 2,
    },
];

/// FMI 3.0's structural parameter: `actuators`, the row count of every array.
pub const STRUCTURAL: Structural = Structural {
    vr: vr::ACTUATORS,
    min: 1,
    max: MAX_ACTUATORS as u64,
    description:
        "Number of actuators n: the arrays' size, which a master may set in configuration mode",
};

/// The ESAA plant's variables for `n` actuators (1 <= n <= MAX_ACTUATORS), in the order of
/// modelDescription.xml. Start values are esaa-model's defaults.
pub fn esaa_variables(n: usize) -> Vec<Variable> {
    let mut v = parameters(n);
    signals(n, &mut v);
    v
}

/// The parameters: the model's real ones in its table's order, then the seed, the noise
/// switch and the (constant) array size.
fn parameters(n: usize) -> Vec<Variable> {
    use Causality::*;
    let d = esaa_model::Params::default();
    let mut v: Vec<Variable> = esaa_model::REALS
        .iter()
        .enumerate()
        .map(|(i, p)| Variable {
            name: p.key.into(),
            vr: vr::REALS + i as u32,
            causality: Parameter,
            variability: Variability::Fixed,
            initial: Initial::Exact,
            value: Value::Real(Some((p.default)())),
            unit: (!p.unit.is_empty()).then_some(p.unit),
            description: p.description.into(),
        })
        .collect();
    let mut push = |var: Variable| v.push(var);
    push(Variable {
        name: "seed".into(),
        vr: vr::SEED,
        causality: Parameter,
        variability: Variability::Fixed,
        initial: Initial::Exact,
        value: Value::Integer(Some(d.seed as i32)),
        unit: None,
        description: "Seed of the noise generator (>= 0): same seed, same noise".into(),
    });
    push(Variable {
        name: "noise".into(),
        vr: vr::NOISE,
        causality: Parameter,
        variability: Variability::Fixed,
        initial: Initial::Exact,
        value: Value::Boolean(Some(d.noise)),
        unit: None,
        description: "Process and measurement noise on (false gives a deterministic plant)".into(),
    });
    push(Variable {
        name: "actuators".into(),
        vr: vr::ACTUATORS,
        causality: Local,
        variability: Variability::Constant,
        initial: Initial::Exact,
        value: Value::Integer(Some(n as i32)),
        unit: None,
        description: "Number of actuators n, fixed when the FMU is generated".into(),
    });
    v
}

/// Outputs, inputs and the locals that show the state, appended to `v`.
fn signals(n: usize, v: &mut Vec<Variable>) {
    use Causality::*;
    let mut push = |var: Variable| v.push(var);
    let output =
        |name: String, vr: u32, unit: Option<&'static str>, description: String| Variable {
            name,
            vr,
            causality: Output,
            variability: Variability::Continuous,
            initial: Initial::Calculated,
            value: Value::Real(None),
            unit,
            description,
        };
    push(output(
        "y".into(),
        vr::Y,
        Some("cm"),
        "Measured end displacement (contraction), with measurement noise".into(),
    ));
    push(output(
        "y_true".into(),
        vr::Y_TRUE,
        Some("cm"),
        "True end displacement x[2n]".into(),
    ));
    for i in 1..=n {
        push(output(
            format!("T[{i}]"),
            vr::T + i as u32,
            None,
            format!("Temperature of actuator {i}"),
        ));
    }
    for i in 1..=n {
        push(Variable {
            name: format!("u[{i}]"),
            vr: vr::U + i as u32,
            causality: Input,
            variability: Variability::Continuous,
            initial: Initial::Exact,
            value: Value::Real(Some(0.0)),
            unit: Some("cN"),
            description: format!("Force of actuator {i}; > 0 contracts it"),
        });
    }
    let local = |name: String, vr: u32, unit: &'static str, description: String| Variable {
        name,
        vr,
        causality: Local,
        variability: Variability::Continuous,
        initial: Initial::Calculated,
        value: Value::Real(None),
        unit: Some(unit),
        description,
    };
    for j in 1..=2 * n {
        push(local(
            format!("x[{j}]"),
            vr::X + j as u32,
            "cm",
            format!("Displacement of mass {j} towards the wall"),
        ));
    }
    for j in 1..=2 * n {
        push(local(
            format!("v[{j}]"),
            vr::VEL + j as u32,
            "cm/s",
            format!("Velocity of mass {j}"),
        ));
    }
    push(Variable {
        name: "saturations".into(),
        vr: vr::SATURATIONS,
        causality: Local,
        variability: Variability::Discrete,
        initial: Initial::Calculated,
        value: Value::Integer(None),
        unit: None,
        description: "Force samples clipped by u_max since the start".into(),
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn names_and_value_references_are_unique_and_units_declared() {
        for n in [1, 10, MAX_ACTUATORS] {
            let vars = esaa_variables(n);
            assert_eq!(vars.len(), 19 + 6 * n);
            let names: HashSet<_> = vars.iter().map(|v| v.name.as_str()).collect();
            let vrs: HashSet<_> = vars.iter().map(|v| v.vr).collect();
            assert_eq!(names.len(), vars.len());
            assert_eq!(vrs.len(), vars.len());
            for v in &vars {
                if let Some(u) = v.unit {
                    assert!(UNITS.iter().any(|(name, ..)| *name == u), "{u}");
                }
            }
        }
    }
}
