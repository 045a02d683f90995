//! How `esaa`'s commands couple plant and controller: the options that say so, and what a
//! command that runs its scenarios one at a time holds open for them.

use crate::args::{seconds, NetworkArgs};
use esaa_cosim::contract::Failure;
use esaa_link::remote::Timeouts;
use esaa_master::{Children, Coupling};

/// How long the master waits (the defaults are [`Timeouts::DEFAULT`]'s). The ids are explicit:
/// a field named like another option (`--controller`) would share its id, and clap would hand
/// one's value to the other's parser.
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct TimeoutsArgs {
    /// Seconds to wait for a controller peer to appear.
    #[arg(id = "controller_timeout", long = "controller-timeout", value_name = "S", default_value_t = Timeouts::DEFAULT.controller, value_parser = seconds)]
    pub controller: f64,
    /// Seconds without a command after which the controller counts as dead.
    #[arg(id = "command_timeout", long = "command-timeout", value_name = "S", default_value_t = Timeouts::DEFAULT.command, value_parser = seconds)]
    pub command: f64,
    /// Seconds to wait for a controller's first answer to a start (it answers at once, before
    /// planning); a controller silent that long is passed over for the next.
    #[arg(id = "answer_timeout", long = "answer-timeout", value_name = "S", default_value_t = Timeouts::DEFAULT.answer, value_parser = seconds)]
    pub answer: f64,
    /// Seconds to wait for a controller's plan once it has accepted the run.
    #[arg(id = "plan_timeout", long = "plan-timeout", value_name = "S", default_value_t = Timeouts::DEFAULT.plan, value_parser = seconds)]
    pub plan: f64,
    /// Microseconds to busy-wait for each command before sleeping (0: sleep at once). A
    /// sleeping thread takes longer to wake on a small machine than the round trip;
    /// the spin costs up to that much CPU per step. Off when this process may use one CPU
    /// only (taskset): the spin would then hold the core the controller needs.
    #[arg(long = "spin-us", default_value_t = Timeouts::DEFAULT.spin_us,
          value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub spin_us: u32,
}

impl TimeoutsArgs {
    pub fn settings(&self) -> Timeouts {
        Timeouts {
            controller: self.controller,
            command: self.command,
            answer: self.answer,
            plan: self.plan,
            spin_us: self.spin_us,
        }
    }
}

/// How plant and controller are coupled.
#[derive(Clone, Debug, clap::Args)]
pub struct LinkArgs {
    /// Plant and controller in this process (no FMU, no Zenoh).
    #[arg(long)]
    pub in_process: bool,

    /// Without --connect, --listen or --zenoh-config, a controller peer is started as a child
    /// process on loopback; with them, the master waits for one to appear there.
    #[command(flatten)]
    pub network: NetworkArgs,
    #[command(flatten)]
    pub timeouts: TimeoutsArgs,
    /// Run on the controller with this id (its --name) instead of the first free one.
    #[arg(long)]
    pub controller: Option<String>,
}

impl LinkArgs {
    pub fn coupling(&self) -> Coupling {
        if self.in_process {
            return Coupling::InProcess { input_delay: 0 };
        }
        Coupling::Cosim {
            network: Box::new(self.network.settings()),
            timeouts: self.timeouts.settings(),
            controller: self.controller.clone(),
        }
    }
}

/// The controllers a master starts for itself: this binary's `controller` subcommand.
pub fn children(count: usize, capacity: usize) -> Result<Children, Failure> {
    let program = std::env::current_exe()
        .map_err(|e| Failure::Failed(format!("cannot locate the esaa binary: {e}")))?;
    Ok(Children {
        program,
        args: vec!["controller".into()],
        count,
        capacity,
    })
}
