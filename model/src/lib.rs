//! The ESAA plant of Zolfaghari et al. (Electronics 2025): `n` electromagnetic soft actuators in
//! series, each two masses joined by a soft internal link, adjacent actuators and the wall joined by
//! stiffer external links.
//!
//! Units are cm, cN and s throughout. They give exactly the same matrices as (m, N) because every
//! coefficient (N/m, N s/m) is a force per length ratio, so the paper's noise variances and its MSE
//! in cm² apply literally. Pure numerics: nothing here knows of FMI, Zenoh or files.

// c1 = 0.318 N s/m is the paper's measured damping, not an approximation of 1/pi.
#![allow(clippy::approx_constant)]

mod action;
mod discretize;
mod matrices;
mod params;
mod plant;
mod thermal;

pub use discretize::{discretize, Discrete};
pub use matrices::{chain_matrix, incidence, Lti};
pub use params::{out_of_range, AsReal, InvalidParam, Params, Real, MAX_ACTUATORS, REALS};
pub use plant::{Plant, Snapshot, StepError};
pub use thermal::Thermal;
