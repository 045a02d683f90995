//! ESAA over Zenoh: sessions configured from plain settings (endpoints, TLS, user/password),
//! the master's link to a controller service ([`remote::RemoteController`], claimed through a
//! [`remote::Hub`]), a controller's identity for its runs' hellos ([`identity`]) and lanes, which
//! carry many runs' steps in one message. It speaks `esaa-wire`; it knows no FMI and no command
//! line.

pub mod identity;
pub mod lane;
pub mod remote;
pub mod transport;

/// Why a session, a declaration or a publication failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LinkError {
    /// A setting of the user's (a file, an id, a zenoh config value) that cannot be used.
    #[error("{what}: {reason}")]
    Setting { what: String, reason: String },
    /// Zenoh refused at run time: opening the session, declaring, publishing.
    #[error("{what}: {reason}")]
    Zenoh { what: String, reason: String },
}

impl LinkError {
    pub(crate) fn setting(what: impl std::fmt::Display, reason: impl std::fmt::Display) -> Self {
        Self::Setting {
            what: what.to_string(),
            reason: reason.to_string(),
        }
    }

    pub(crate) fn zenoh(what: impl std::fmt::Display, reason: impl std::fmt::Display) -> Self {
        Self::Zenoh {
            what: what.to_string(),
            reason: reason.to_string(),
        }
    }
}

impl From<LinkError> for esaa_cosim::contract::Failure {
    fn from(e: LinkError) -> Self {
        match e {
            LinkError::Setting { .. } => Self::BadInput(e.to_string()),
            LinkError::Zenoh { .. } => Self::Failed(e.to_string()),
        }
    }
}
