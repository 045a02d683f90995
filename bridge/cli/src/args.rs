//! The command-line options both binaries share, as clap structs that fill in the libraries'
//! plain settings (`esaa_link::transport::Network`, `esaa_service::ServiceOptions`).

use esaa_link::transport::{Network, Security, DEFAULT_NAMESPACE};
use esaa_service::{
    ServiceOptions, CAPACITY, IDLE_TIMEOUT_S, PLAN_BUDGET_S, PLAN_MEMORY_MIB, SPIN_US,
};
use std::path::PathBuf;
use std::time::Duration;

/// Exit code for input the user must fix (a scenario, a setting, a file).
pub const BAD_INPUT: u8 = 2;
/// Exit code for a run (or service) that started and failed.
pub const RUN_FAILED: u8 = 1;

/// An error the command line ends with: the one mapping from error kinds to exit codes.
pub trait Exit: std::fmt::Display {
    /// Whether the user must change the input (rather than retry).
    fn bad_input(&self) -> bool;

    fn code(&self) -> u8 {
        if self.bad_input() {
            BAD_INPUT
        } else {
            RUN_FAILED
        }
    }
}

impl Exit for esaa_cosim::contract::Failure {
    fn bad_input(&self) -> bool {
        self.is_bad_input()
    }
}

impl Exit for esaa_experiment::sweep::SweepError {
    fn bad_input(&self) -> bool {
        self.is_bad_input()
    }
}

impl Exit for esaa_link::LinkError {
    fn bad_input(&self) -> bool {
        matches!(self, esaa_link::LinkError::Setting { .. })
    }
}

impl Exit for esaa_service::ServiceError {
    fn bad_input(&self) -> bool {
        match self {
            esaa_service::ServiceError::BadInput(_) => true,
            esaa_service::ServiceError::Link(e) => e.bad_input(),
        }
    }
}

/// A duration option that is not a number of seconds in (0, 1e9]; shown as given.
#[derive(Debug, thiserror::Error)]
#[error("{0:?}: seconds, a number > 0")]
pub struct NotSeconds(String);

/// A duration option in seconds: finite, > 0 and at most 1e9.
pub fn seconds(text: &str) -> Result<f64, NotSeconds> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e9 => Ok(v),
        _ => Err(NotSeconds(text.into())),
    }
}

/// Where and how to reach the other side.
#[derive(Clone, Debug, clap::Args)]
pub struct NetworkArgs {
    /// Key prefix esaa/NAMESPACE/ of this deployment.
    #[arg(long, default_value = DEFAULT_NAMESPACE)]
    pub namespace: String,
    /// A zenoh JSON5 config file (routers, timeouts, ...); the options below override it.
    #[arg(long = "zenoh-config")]
    pub config: Option<PathBuf>,
    /// Endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable).
    #[arg(long)]
    pub listen: Vec<String>,
    /// Endpoint of a peer or router to connect to, e.g. tcp/192.168.1.5:7447 (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
    /// Turn on UDP multicast scouting (off by default, so runs stay on their explicit endpoints).
    #[arg(long)]
    pub multicast: bool,
    #[command(flatten)]
    pub security: SecurityArgs,
}

/// Mutual TLS and user/password authentication (docs/protocol.md, "Securing a deployment").
#[derive(Clone, Debug, Default, clap::Args)]
pub struct SecurityArgs {
    /// The CA certificate (PEM) that signs every peer's certificate; with --tls-cert, tls/
    /// endpoints use mutual TLS.
    #[arg(long, requires_all = ["tls_cert", "tls_key"])]
    pub tls_ca: Option<PathBuf>,
    /// This peer's certificate (PEM), signed by --tls-ca; its common name is its identity for
    /// access control.
    #[arg(long, requires = "tls_ca")]
    pub tls_cert: Option<PathBuf>,
    /// The private key (PEM) of --tls-cert.
    #[arg(long, requires = "tls_ca")]
    pub tls_key: Option<PathBuf>,
    /// User name to authenticate with (zenoh usrpwd; with --password-file).
    #[arg(long, requires = "password_file")]
    pub user: Option<String>,
    /// A file holding the password of --user (its first line).
    #[arg(long, requires = "user")]
    pub password_file: Option<PathBuf>,
    /// On a listening side: the file of accepted `user:password` lines.
    #[arg(long)]
    pub users: Option<PathBuf>,
}

impl NetworkArgs {
    pub fn settings(&self) -> Network {
        let s = &self.security;
        Network {
            namespace: self.namespace.clone(),
            config: self.config.clone(),
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            multicast: self.multicast,
            security: Security {
                tls_ca: s.tls_ca.clone(),
                tls_cert: s.tls_cert.clone(),
                tls_key: s.tls_key.clone(),
                user: s.user.clone(),
                password_file: s.password_file.clone(),
                users: s.users.clone(),
            },
            listen_nowhere: false,
        }
    }
}

/// `esaa controller` / `esaa-controller`: the service's command line.
#[derive(Clone, Debug, clap::Args)]
pub struct ControllerArgs {
    #[command(flatten)]
    pub network: NetworkArgs,
    /// This controller's id in its keys [default: its zenoh id]; masters may ask for it by name.
    #[arg(long)]
    pub name: Option<String>,
    /// Runs planned or served at once; a start beyond gets a "busy" answer.
    #[arg(long, default_value_t = CAPACITY)]
    pub capacity: usize,
    /// Seconds one run's planning may take before it is cancelled.
    #[arg(long, default_value_t = PLAN_BUDGET_S, value_parser = seconds)]
    pub plan_budget: f64,
    /// MiB one run's plan may keep of solved trackers (beyond, they are solved again when
    /// needed), and of Kalman gains (gains that have not converged by then are refused).
    #[arg(long, value_name = "MIB", default_value_t = PLAN_MEMORY_MIB,
          value_parser = clap::value_parser!(u64).range(1..=1 << 20))]
    pub plan_memory: u64,
    /// MiB all runs together may hold (plans' grants, served runs' gains); a start that does
    /// not fit is answered `busy`. Default: half of this machine's memory.
    #[arg(long, value_name = "MIB", default_value_t = esaa_service::default_memory_mib(),
          value_parser = clap::value_parser!(u64).range(1..=1 << 30))]
    pub memory: u64,
    /// Serve this many runs, then exit (default: serve forever).
    #[arg(long)]
    pub runs: Option<u64>,
    /// Abandon a run after this many seconds without a message from its master.
    #[arg(long, default_value_t = IDLE_TIMEOUT_S, value_parser = seconds)]
    pub idle_timeout: f64,
    /// Log only errors.
    #[arg(long)]
    pub quiet: bool,
    /// Microseconds to keep a core awake (yielding) after each answer, so that the next
    /// measurement finds it awake; 0: never. Costs up to one core while runs are served.
    #[arg(long = "spin-us", default_value_t = SPIN_US,
          value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub spin_us: u32,
    /// Started by a master for its own runs (`esaa run`, `sweep`, `paper` do): reached only
    /// through the master's session it connects to, so it listens nowhere.
    #[arg(long, requires = "connect", conflicts_with = "listen")]
    pub child: bool,
}

impl ControllerArgs {
    /// The service's log on stderr, each line `esaa-controller: ...`: runs starting and ending
    /// (info), refusals and failures (warn), only the latter with --quiet; RUST_LOG overrides.
    pub fn init_log(&self) {
        use std::io::Write;
        let quiet = format!("warn,{}=info", esaa_service::LISTENING);
        let level = if self.quiet { quiet.as_str() } else { "info" };
        env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(level))
            .format(|buf, record| writeln!(buf, "esaa-controller: {}", record.args()))
            .init();
    }

    /// Prepares the process ([`esaa_service::prepare_process`]) and serves until done.
    pub fn serve(&self) -> Result<(), esaa_service::ServiceError> {
        esaa_service::prepare_process(self.capacity, self.child);
        let network = Network {
            listen_nowhere: self.child,
            ..self.network.settings()
        };
        esaa_service::serve(
            &network,
            &ServiceOptions {
                name: self.name.clone(),
                capacity: self.capacity,
                plan_budget: Duration::from_secs_f64(self.plan_budget),
                // At most 2^40 bytes: within usize on the 64-bit targets esaa builds for.
                plan_memory: usize::try_from(self.plan_memory << 20).unwrap_or(usize::MAX),
                memory: usize::try_from(self.memory << 20).unwrap_or(usize::MAX),
                idle_timeout: Duration::from_secs_f64(self.idle_timeout),
                runs: self.runs,
                spin: Duration::from_micros(self.spin_us.into()),
            },
        )
    }
}
