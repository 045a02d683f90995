//! ESAA over Zenoh: sessions configured from plain settings (endpoints, TLS, user/password),
//! the master's link to a controller service ([`remote::RemoteController`], claimed through a
//! [`remote::Hub`]) and lanes, which carry many runs' steps in one message. It speaks
//! `esaa-wire`; it knows no FMI and no command line.

pub mod lane;
pub mod remote;
pub mod transport;
