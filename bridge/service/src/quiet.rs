//! What keeps the service awake and quiet: a core kept warm after each answer, and the
//! messages it ignores, counted and logged at most once a second.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Keeps a core busy (yielding, never blocking anyone) for `window` after each answer: a
/// sleeping core takes longer to wake on a small machine than the round trip, and
/// the next measurement arrives within the window. Parked outside runs; costs up to a core.
pub(crate) struct Warm {
    pub(crate) window: Duration,
    pub(crate) origin: Instant,
    /// Nanoseconds since `origin` of the latest answer.
    pub(crate) last: std::sync::atomic::AtomicU64,
    pub(crate) parked: std::sync::atomic::AtomicBool,
    pub(crate) spinner: std::sync::OnceLock<std::thread::Thread>,
}

impl Warm {
    pub(crate) fn start(window: Duration) -> Arc<Self> {
        let warm = Arc::new(Self {
            window,
            origin: Instant::now(),
            last: 0.into(),
            parked: true.into(),
            spinner: std::sync::OnceLock::new(),
        });
        if !window.is_zero() {
            let w = Arc::downgrade(&warm);
            let handle = std::thread::spawn(move || {
                while let Some(warm) = w.upgrade() {
                    let now = warm.origin.elapsed().as_nanos() as u64;
                    let since = now.saturating_sub(warm.last.load(Ordering::Relaxed));
                    if since < warm.window.as_nanos() as u64 {
                        std::thread::yield_now();
                    } else {
                        warm.parked.store(true, Ordering::Release);
                        drop(warm);
                        std::thread::park_timeout(Duration::from_secs(1));
                    }
                }
            });
            let _ = warm.spinner.set(handle.thread().clone());
        }
        warm
    }

    /// An answer went out: keep warm for the window (nothing to do without one).
    pub(crate) fn touch(&self) {
        if self.window.is_zero() {
            return;
        }
        self.last
            .store(self.origin.elapsed().as_nanos() as u64, Ordering::Relaxed);
        if self.parked.swap(false, Ordering::AcqRel) {
            if let Some(t) = self.spinner.get() {
                t.unpark();
            }
        }
    }
}

/// Counts what was ignored and says so at most once a second, in bounded form.
pub(crate) struct Ignored {
    pub(crate) count: u64,
    pub(crate) latest: String,
    pub(crate) logged: Option<Instant>,
}

impl Ignored {
    pub(crate) fn new() -> Self {
        Self {
            count: 0,
            latest: String::new(),
            logged: None,
        }
    }

    pub(crate) fn note(&mut self, why: impl FnOnce() -> String) {
        self.count += 1;
        if self
            .logged
            .is_none_or(|t| t.elapsed() >= Duration::from_secs(1))
        {
            self.latest = why();
            log::warn!(
                "ignored {} message(s) so far; latest: {}",
                self.count,
                self.latest
            );
            self.logged = Some(Instant::now());
        }
    }
}
