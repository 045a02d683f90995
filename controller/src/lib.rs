//! The ESAA controller: a Kalman filter, a discounted LQG tracker on the state augmented with a
//! reference generator, and the paper's two-phase actuator selection.
//!
//! Sign convention: u = -K Z, Z = [z; r] the augmented (estimated) state.

pub mod solvers;
