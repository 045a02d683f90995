//! What keeps the service awake and quiet: a core kept warm after each answer, and the
//! messages it ignores, counted and logged at most once a second.

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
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

/// Per-run log lines shown a second at most: an outsider's accepted starts each wrote their own
/// (73 MB an hour at 110 starts a second). Beyond, they are counted and summed up in one line.
pub(crate) const RUN_LINES_PER_S: u32 = 20;

struct RunLines {
    since: Option<Instant>,
    shown: u32,
    held: u64,
}

static RUN_LINES: Mutex<RunLines> = Mutex::new(RunLines {
    since: None,
    shown: 0,
    held: 0,
});

/// Logs a run's `line` at `level` within [`RUN_LINES_PER_S`].
pub(crate) fn run_line(level: log::Level, line: impl FnOnce() -> String) {
    if !log::log_enabled!(level) {
        return;
    }
    let mut lines = RUN_LINES.lock().unwrap_or_else(|p| p.into_inner());
    lines.roll();
    if lines.shown < RUN_LINES_PER_S {
        lines.shown += 1;
        drop(lines);
        log::log!(level, "{}", line());
    } else {
        lines.held += 1;
    }
}

/// Says how many run lines were held back, once their second is over.
pub(crate) fn flush_run_lines() {
    RUN_LINES.lock().unwrap_or_else(|p| p.into_inner()).roll();
}

impl RunLines {
    fn roll(&mut self) {
        if self
            .since
            .is_some_and(|t| t.elapsed() < Duration::from_secs(1))
        {
            return;
        }
        if self.held > 0 {
            log::warn!(
                "{} run log lines not shown in the last second (at most {RUN_LINES_PER_S} a second)",
                self.held
            );
        }
        self.since = Some(Instant::now());
        self.shown = 0;
        self.held = 0;
    }
}
