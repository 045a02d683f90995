//! The controller FMU's variable table: the one source of truth for its names, value
//! references, causality, variability, start values, units and descriptions.

use esaa_cosim::scenario::limits::MAX_PATH;
pub use esaa_fmi_export::variables::*;
use esaa_link::remote::Timeouts;

/// The largest array (the scenario's bound).
pub const MAX_ACTUATORS: usize = esaa_model::MAX_ACTUATORS;

const _: () = assert!(
    STRINGS.len() < (vr::REALS - vr::STRINGS) as usize
        && REALS.len() <= (vr::SPIN_US - vr::REALS) as usize,
    "the parameters' value references run into the next block's"
);

/// Value references: scalars below 100, arrays in blocks of 1000 (index i at base + i).
pub mod vr {
    /// The String parameters, in [`super::STRINGS`]' order: the first at 1.
    pub const STRINGS: u32 = 1;
    /// The Real parameters, in [`super::REALS`]' order.
    pub const REALS: u32 = 20;
    pub const SPIN_US: u32 = 30;
    pub const ACTUATORS: u32 = 31;
    pub const Y: u32 = 40;
    pub const Y_REF: u32 = 41;
    pub const Y_HAT: u32 = 42;
    pub const ACTIVE: u32 = 43;
    pub const KSTAR: u32 = 44;
    pub const OK: u32 = 45;
    pub const U: u32 = 1000;
    pub const G: u32 = 2000;
}

/// A String parameter: name, start value, description.
pub struct Text {
    pub name: &'static str,
    pub start: &'static str,
    pub description: &'static str,
}

/// The String parameters. Files named relatively are looked for in the FMU's resources folder,
/// then in the working directory.
pub const STRINGS: [Text; 10] = [
    Text {
        name: "scenario",
        start: crate::model::SCENARIO_FILE,
        description: "The scenario: a TOML file (its [plant] is the model the controller is designed on), or the TOML text itself",
    },
    Text {
        name: "endpoint",
        start: "",
        description: "Empty: the controller runs inside the FMU. Else the zenoh endpoints (comma-separated, e.g. tls/host:7447) where a controller service is reached",
    },
    Text {
        name: "namespace",
        start: esaa_link::transport::DEFAULT_NAMESPACE,
        description: "Key prefix esaa/NAMESPACE/ of the deployment (remote mode)",
    },
    Text {
        name: "controller",
        start: "",
        description: "The id of the controller to run on (remote mode); empty: the first free one",
    },
    Text {
        name: "zenoh_config",
        start: "",
        description: "A zenoh JSON5 config file (remote mode; the other parameters override it)",
    },
    Text {
        name: "tls_ca",
        start: "",
        description: "The deployment's CA certificate (PEM): TLS links, and only controllers holding a certificate it signed serve the run",
    },
    Text {
        name: "tls_cert",
        start: "",
        description: "This master's certificate (PEM) for mutual TLS",
    },
    Text {
        name: "tls_key",
        start: "",
        description: "The private key (PEM) of tls_cert",
    },
    Text {
        name: "user",
        start: "",
        description: "User name for zenoh's user/password authentication (with password_file)",
    },
    Text {
        name: "password_file",
        start: "",
        description: "A file holding the password of user (its first line)",
    },
];

/// A Real parameter: name, start value, description (all seconds).
pub struct Number {
    pub name: &'static str,
    pub start: f64,
    pub description: &'static str,
}

/// The remote mode's timeouts (the defaults are the master's, [`Timeouts::DEFAULT`]).
pub const REALS: [Number; 4] = [
    Number {
        name: "controller_timeout",
        start: Timeouts::DEFAULT.controller,
        description: "Seconds to wait for a controller service to appear (remote mode)",
    },
    Number {
        name: "answer_timeout",
        start: Timeouts::DEFAULT.answer,
        description: "Seconds to wait for a controller's first answer to the start before passing it over (remote mode)",
    },
    Number {
        name: "plan_timeout",
        start: Timeouts::DEFAULT.plan,
        description: "Seconds to wait for the plan, in initialisation mode (remote mode)",
    },
    Number {
        name: "command_timeout",
        start: Timeouts::DEFAULT.command,
        description: "Seconds a doStep waits for its command before it fails with fmi2Error (remote mode)",
    },
];

/// The controller FMU's variables for `n` actuators, in the order of modelDescription.xml;
/// `starts` gives String parameters other start values than the table's (checked by
/// [`check_starts`]).
pub fn controller_variables(
    n: usize,
    starts: &std::collections::BTreeMap<String, String>,
) -> Vec<Variable> {
    use Causality::*;
    let mut v = Vec::new();
    for (i, p) in STRINGS.iter().enumerate() {
        let start = starts.get(p.name).map_or(p.start, String::as_str);
        v.push(Variable {
            name: p.name.into(),
            vr: vr::STRINGS + i as u32,
            causality: Parameter,
            variability: Variability::Fixed,
            initial: Initial::Exact,
            value: Value::String(Some(start.into())),
            unit: None,
            description: p.description.into(),
        });
    }
    for (i, p) in REALS.iter().enumerate() {
        v.push(Variable {
            name: p.name.into(),
            vr: vr::REALS + i as u32,
            causality: Parameter,
            variability: Variability::Fixed,
            initial: Initial::Exact,
            value: Value::Real(Some(p.start)),
            unit: Some("s"),
            description: p.description.into(),
        });
    }
    v.push(Variable {
        name: "spin_us".into(),
        vr: vr::SPIN_US,
        causality: Parameter,
        variability: Variability::Fixed,
        initial: Initial::Exact,
        value: Value::Integer(Some(Timeouts::DEFAULT.spin_us as i32)),
        unit: None,
        description: "Microseconds a doStep busy-waits for its command before sleeping (remote mode; 0: sleep at once)".into(),
    });
    v.push(Variable {
        name: "actuators".into(),
        vr: vr::ACTUATORS,
        causality: Local,
        variability: Variability::Constant,
        initial: Initial::Exact,
        value: Value::Integer(Some(n as i32)),
        unit: None,
        description: "Number of actuators n, fixed when the FMU is packaged".into(),
    });
    v.push(Variable {
        name: "y".into(),
        vr: vr::Y,
        causality: Input,
        variability: Variability::Continuous,
        initial: Initial::Exact,
        value: Value::Real(Some(0.0)),
        unit: Some("cm"),
        description: "The measured output (the plant's y) at the start of the step".into(),
    });
    let real = |name: &str, vr: u32, unit, description: String| Variable {
        name: name.into(),
        vr,
        causality: Output,
        variability: Variability::Continuous,
        initial: Initial::Calculated,
        value: Value::Real(None),
        unit,
        description,
    };
    // Flags and counts are Reals too (0/1, whole numbers): every master reads and plots a Real,
    // and cofmpy reads every output as one.
    let discrete = |name: String, vr: u32, description: String| Variable {
        name,
        vr,
        causality: Output,
        variability: Variability::Discrete,
        initial: Initial::Calculated,
        value: Value::Real(None),
        unit: None,
        description,
    };
    for i in 1..=n {
        v.push(real(
            &format!("u[{i}]"),
            vr::U + i as u32,
            Some("cN"),
            format!("Force of actuator {i}: the command answering the y of the last doStep (docs/controller-fmu.md, timing)"),
        ));
    }
    for i in 1..=n {
        v.push(discrete(
            format!("g[{i}]"),
            vr::G + i as u32,
            format!("1 when actuator {i} is in the active set of the last command, else 0"),
        ));
    }
    v.push(real(
        "y_ref",
        vr::Y_REF,
        Some("cm"),
        "The reference y_d at the last measurement's time".into(),
    ));
    v.push(real(
        "y_hat",
        vr::Y_HAT,
        Some("cm"),
        "The estimated output after the last measurement".into(),
    ));
    v.push(discrete(
        "active".into(),
        vr::ACTIVE,
        "Size of the active set of the last command".into(),
    ));
    v.push(discrete(
        "kstar".into(),
        vr::KSTAR,
        "K*, the size of the switched sets (0 before initialisation)".into(),
    ));
    v.push(discrete(
        "ok".into(),
        vr::OK,
        "1 while the controller commands the actuators: initialised and every step answered; 0 before, and after a failed initialisation or step (a master that ignores an FMU's error status, as ECOS's init() does, can assert on it)".into(),
    ));
    v
}

/// The arrays of FMI 3.0 (each of n elements of the table).
pub const ARRAYS: &[Array] = &[
    Array {
        name: "u",
        description: "Forces of the actuators: the command answering the y of the last doStep (docs/controller-fmu.md, timing)",
        columns: 1,
    },
    Array {
        name: "g",
        description: "1 for each actuator in the active set of the last command, else 0",
        columns: 1,
    },
];

/// Start values a packager may give String parameters: any but `scenario` (the packaged file),
/// each at most `MAX_PATH` bytes.
pub fn check_starts(starts: &std::collections::BTreeMap<String, String>) -> Result<(), BadStart> {
    for (name, value) in starts {
        if name == "scenario" || !STRINGS.iter().any(|p| p.name == name) {
            return Err(BadStart::Name(name.clone()));
        }
        if value.len() > MAX_PATH || value.contains(['\n', '\0']) {
            return Err(BadStart::Value(name.clone()));
        }
    }
    Ok(())
}

/// A start value [`check_starts`] refuses.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BadStart {
    #[error("{0}: not a String parameter a package may set (these are: {names})", names = settable().join(", "))]
    Name(String),
    #[error("{0}: at most {MAX_PATH} bytes on one line")]
    Value(String),
}

/// The String parameters a package may give start values.
fn settable() -> Vec<&'static str> {
    (STRINGS.iter().map(|p| p.name))
        .filter(|n| *n != "scenario")
        .collect()
}
