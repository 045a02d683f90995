//! The ESAA controller: a Kalman filter, a discounted LQG tracker on the state augmented with a
//! reference generator, and the paper's two-phase actuator selection.
//!
//! Sign convention: u = -K Z, Z = [z; r] the augmented (estimated) state. Actuators are 0-based
//! in code and 1-based in everything a user reads.

mod crew;
pub mod estimator;
mod plan;
pub mod prediction;
mod reference;
mod runtime;
pub mod selection;
mod settings;
pub mod solvers;
mod tracker;

pub use plan::{plan, plan_phase1, plan_within, Budget, Plan, PlanError, Segment};
pub use reference::Reference;
pub use runtime::{Actuation, Controller, RestoreError, TickError, TickState};
pub use settings::{Design, InvalidSetting, Mode, Selection, MAX_R, MAX_WEIGHT};
pub use tracker::{Tracker, TrackingProblem};
