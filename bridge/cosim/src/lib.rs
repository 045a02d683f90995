//! ESAA co-simulation, the part both ends share: scenarios, the loop contract and the lockstep
//! loop, traces and metrics, the plan-and-report builder, the wire protocol, the Zenoh
//! transport and the master's link to a controller peer. It knows no FMI: the master adapts an
//! FMU to [`contract::PlantLink`], the peer serves [`protocol`] messages.

pub mod closed_loop;
pub mod contract;
pub mod inproc;
pub mod lane;
pub mod protocol;
pub mod remote;
pub mod run;
pub mod scenario;
pub mod sched;
pub mod trace;
pub mod transport;

pub use scenario::{Scenario, ScenarioError};
