//! The paper's two-phase actuator selection (Algorithm 1).
//!
//! Both phases take the performance cost J*(G) as a closure over an actuator set (0-based,
//! ascending), so they can be checked against brute force on any cost, and so that one memo of
//! solved trackers serves Phase 1, Phase 2 and the gains. Their `_search` forms take each greedy
//! addition's choice instead ([`BestAddition`]), which the plan makes without costing every
//! candidate.

mod phase1;
mod phase2;

pub use phase1::{
    costing_each, kmax, phase1, phase1_batched, phase1_restart, phase1_search, BestAddition,
    Phase1, Phase1Step, Price,
};
pub(crate) use phase1::{lowest, merged, offer, with};
pub use phase2::{phase2, phase2_search, Schedule, SelectionError, Window};
