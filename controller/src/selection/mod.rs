//! The paper's two-phase actuator selection (Algorithm 1).
//!
//! Both phases take the performance cost J*(G) as a closure over an actuator set (0-based,
//! ascending), so they can be checked against brute force on any cost, and so that one memo of
//! solved trackers serves Phase 1, Phase 2 and the gains.

mod phase1;
mod phase2;

pub use phase1::{kmax, phase1, phase1_batched, phase1_restart, Phase1, Phase1Step};
pub use phase2::{phase2, Schedule, SelectionError, Window};
