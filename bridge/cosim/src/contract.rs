//! The contract of the lockstep loop: what it reads from the plant, what the controller answers,
//! and the two traits both ends implement. The loop and the trace import it; it imports nothing.

/// Boxed error of either side, carrying its own message.
pub type Error = Box<dyn std::error::Error + Send + Sync>;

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
    fn sample(&mut self, out: &mut Sample) -> Result<(), Error>;
    /// Advances from t to t + h with forces `u` held.
    fn step(&mut self, t: f64, h: f64, u: &[f64]) -> Result<(), Error>;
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
    fn ask(&mut self, k: u64, t: f64, y: f64) -> Result<(), Error>;
    /// Writes the command answering the measurement asked last into `reply`.
    fn answer(&mut self, reply: &mut Reply) -> Result<(), Error>;
    /// The run is over (finished or failed): lets go of what it shares with other runs (its
    /// place on a lane, whose rounds would otherwise wait for it) before its outcome is kept.
    fn end(&mut self) {}
}
