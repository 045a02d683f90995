//! What a caller embedding the loop sees of it and says to it, process-wide as a signal is: the
//! steps done by every run of this process, and a request that every run stop. A command-line
//! process ends on Ctrl-C instead; a notebook's kernel must live on, so its Ctrl-C asks the
//! runs to stop, which then end as failed runs with the trace so far (`Interrupted`).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

static STEPS: AtomicU64 = AtomicU64::new(0);
static STOP: AtomicBool = AtomicBool::new(false);

/// The message of a run ended by [`stop`].
pub const INTERRUPTED: &str = "interrupted";

/// Steps completed by every run of this process so far.
pub fn steps() -> u64 {
    STEPS.load(Ordering::Relaxed)
}

pub(crate) fn stepped() {
    STEPS.fetch_add(1, Ordering::Relaxed);
}

/// Asks every run under way to end before its next step.
pub fn stop() {
    STOP.store(true, Ordering::SeqCst);
}

/// Lets runs go on again (before the next work, once the stopped ones have ended).
pub fn resume() {
    STOP.store(false, Ordering::SeqCst);
}

/// Whether [`stop`] was asked and not yet undone by [`resume`].
pub fn stopped() -> bool {
    STOP.load(Ordering::Relaxed)
}
