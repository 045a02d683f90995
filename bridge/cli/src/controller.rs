//! `esaa-controller`: the LQG controller with actuator selection as a Zenoh service (the same
//! as `esaa controller`).
mod args;

use args::{ControllerArgs, Exit};
use clap::Parser;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "esaa-controller",
    version,
    about = "The ESAA controller as a Zenoh peer: waits for runs, plans them, answers every measurement with a command"
)]
struct Cli {
    #[command(flatten)]
    args: ControllerArgs,
}

fn main() -> ExitCode {
    let args = Cli::parse().args;
    args.init_log();
    match args.serve() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("esaa-controller: error: {e}");
            ExitCode::from(e.code())
        }
    }
}
