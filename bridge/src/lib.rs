//! The ESAA bridge: scenarios, the lockstep closed loop over plant and controller traits, traces,
//! metrics, plots, and the `esaa` command line.

pub mod closed_loop;
pub mod cosim;
pub mod experiment;
pub mod fmi;
pub mod inproc;
pub mod package;
pub mod peer;
pub mod plot;
pub mod protocol;
pub mod remote;
pub mod replay;
pub mod scenario;
pub mod trace;
pub mod transport;

pub use scenario::{Scenario, ScenarioError};
