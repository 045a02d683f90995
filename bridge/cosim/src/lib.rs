//! ESAA co-simulation, the loop both ends share: scenarios, the loop contract and the lockstep
//! loop, traces and metrics, the plan summary and the plan-and-report builder. It knows no FMI
//! and no transport: the master adapts an FMU to [`contract::PlantLink`], `esaa-link` a
//! controller service to [`contract::ControllerLink`].

pub mod closed_loop;
pub mod contract;
pub mod inproc;
pub mod run;
pub mod scenario;
#[allow(unsafe_code)]
pub mod sched;
pub mod summary;
pub mod trace;
pub mod watch;

pub use scenario::{Scenario, ScenarioError};
