//! The esaa binary under test, with the shared kit (esaa-testkit). Each test crate uses a part.
#![allow(dead_code, unused_imports)]

pub use esaa_testkit::{poll, port, root, wait_for, Logged, Reap, PATIENCE};
use std::process::{Command, Output};

pub mod cosim;

/// The esaa binary under test, its log as the command sets it (the tests read where it
/// listens from it), whatever RUST_LOG the test's environment has.
pub fn esaa() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_esaa"));
    c.env_remove("RUST_LOG");
    c
}

/// `esaa controller` listening on a loopback port the system picks, with `extra` arguments:
/// the running controller and its endpoint, read back from its log.
pub fn controller(extra: &[&str]) -> (Logged, String) {
    let c = Logged::spawn(
        esaa()
            .args(["controller", "--listen", "tcp/127.0.0.1:0"])
            .args(extra)
            // zenoh's threads as the command chooses them, whatever the test's environment.
            .env_remove("ZENOH_RUNTIME"),
    );
    let endpoint = c.endpoint("tcp");
    (c, endpoint)
}

/// A command's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// (finished before, ran now) from the sweep's closing line.
pub fn counts(o: &Output) -> (usize, usize) {
    let e = stderr(o);
    let line = e
        .lines()
        .find(|l| l.starts_with("sweep: "))
        .unwrap_or_else(|| panic!("no closing line: {e}"));
    let number = |after: &str| -> usize {
        let head = &line[..line.find(after).unwrap_or_else(|| panic!("{line}"))];
        head.rsplit(' ').nth(1).unwrap().parse().unwrap()
    };
    (number("finished before"), number("ran now"))
}
