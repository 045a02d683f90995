//! The contract of the lockstep loop: what it reads from the plant, what the controller answers,
//! and the two traits both ends implement. The loop and the trace import it; it imports nothing.

/// Why a run failed or could not start, whichever side failed: the one taxonomy the master,
/// the sweep and the command line (its exit codes) read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Failure {
    /// The run cannot be made as given (a scenario, a setting, an FMU): the user must fix it.
    #[error("{0}")]
    BadInput(String),
    /// The controller refused the run; `code` is its protocol error code (docs/protocol.md).
    #[error("{message}")]
    Refused { code: String, message: String },
    /// No controller answered, or it went away mid-run.
    #[error("{0}")]
    ControllerGone(String),
    /// A wait ran out: for a controller, its plan, a command.
    #[error("{0}")]
    Timeout(String),
    /// A message no honest controller sends (two commands for one step, a command off the
    /// plan): someone else is on the network.
    #[error("{0}")]
    Injection(String),
    /// The plant (the FMU, or the model in process) failed a call.
    #[error("{0}")]
    Plant(String),
    /// Anything else: the transport, the host, planning in process.
    #[error("{0}")]
    Failed(String),
}

impl Failure {
    /// The same failure, its message prefixed with where it happened.
    pub fn at(self, place: impl std::fmt::Display) -> Self {
        let p = |m: String| format!("{place}: {m}");
        match self {
            Failure::BadInput(m) => Failure::BadInput(p(m)),
            Failure::Refused { code, message } => Failure::Refused {
                code,
                message: p(message),
            },
            Failure::ControllerGone(m) => Failure::ControllerGone(p(m)),
            Failure::Timeout(m) => Failure::Timeout(p(m)),
            Failure::Injection(m) => Failure::Injection(p(m)),
            Failure::Plant(m) => Failure::Plant(p(m)),
            Failure::Failed(m) => Failure::Failed(p(m)),
        }
    }

    /// Whether the user must change the input (exit code 2) rather than retry (1).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Failure::BadInput(_))
    }
}

/// Outputs of the plant at the current communication point.
#[derive(Clone, Debug, Default)]
pub struct Sample {
    /// Measured end displacement (noisy), cm.
    pub y: f64,
    /// True end displacement, cm.
    pub y_true: f64,
    pub temperatures: Vec<f64>,
}

/// The loop's way to the plant: an FMU, or the model in process.
pub trait PlantLink {
    fn actuators(&self) -> usize;
    /// Writes the outputs at the current time into `out`.
    fn sample(&mut self, out: &mut Sample) -> Result<(), Failure>;
    /// Advances from t to t + h with forces `u` held.
    fn step(&mut self, t: f64, h: f64, u: &[f64]) -> Result<(), Failure>;
}

/// The controller's answer to one measurement.
#[derive(Clone, Debug, Default)]
pub struct Reply {
    pub u: Vec<f64>,
    pub active: Vec<bool>,
    pub y_hat: f64,
    pub y_ref: f64,
}

/// The way to the controller: in process, or over a transport. Asking and answering are two
/// calls so that one thread can ask for many runs before it waits for any (a lane).
pub trait ControllerLink {
    /// Sends measurement `y` of step `k` (time t).
    fn ask(&mut self, k: u64, t: f64, y: f64) -> Result<(), Failure>;
    /// Writes the command answering the measurement asked last into `reply`.
    fn answer(&mut self, reply: &mut Reply) -> Result<(), Failure>;
    /// The run is over (finished or failed): lets go of what it shares with other runs (its
    /// place on a lane, whose rounds would otherwise wait for it) before its outcome is kept.
    fn end(&mut self) {}
}
