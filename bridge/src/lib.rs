//! The ESAA bridge: scenarios, the lockstep closed loop over plant and controller traits, traces,
//! metrics, plots, and the `esaa` command line.

pub mod closed_loop;
pub mod experiment;
pub mod inproc;
pub mod package;
pub mod plot;
pub mod replay;
pub mod scenario;
pub mod trace;

pub use scenario::{Scenario, ScenarioError};
