//! Where starts come in: triaged on zenoh's thread before anything is decoded, so that a flood
//! of starts can neither grow the controller nor hold an honest master's start behind it.

use crate::quiet::Ignored;
use esaa_link::transport::Event;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

/// Bytes of starts waiting to be read, at most: 64 starts of the largest size. What does not
/// fit is dropped, counted; the master offers again.
pub(crate) const QUEUED_BYTES: usize = 64 * esaa_wire::MAX_MESSAGE;
/// One `busy` per run id per this long: shorter than the 200 ms after which a master offers
/// again (with a fresh key, the same id), so an honest master hears every `busy`, and a flood
/// from T tokens costs at most T / 0.15 answers a second.
pub(crate) const BUSY_REPEAT: Duration = Duration::from_millis(150);

/// Events counted by the second: this second's count and the last whole second's.
pub(crate) struct PerSecond {
    since: Instant,
    now: u32,
    last: u32,
}

impl PerSecond {
    pub(crate) fn new() -> Self {
        Self {
            since: Instant::now(),
            now: 0,
            last: 0,
        }
    }

    /// Counts one event; returns this second's count with it.
    pub(crate) fn count(&mut self) -> u32 {
        self.roll();
        self.now = self.now.saturating_add(1);
        self.now
    }

    /// The count of the last whole second (or of this one, if higher).
    pub(crate) fn recent(&mut self) -> u32 {
        self.roll();
        self.last.max(self.now)
    }

    fn roll(&mut self) {
        let elapsed = self.since.elapsed();
        if elapsed >= Duration::from_secs(1) {
            self.last = if elapsed < Duration::from_secs(2) {
                self.now
            } else {
                0
            };
            self.now = 0;
            self.since = Instant::now();
        }
    }
}

/// The start key's intake, shared by its subscriber (which admits or drops) and the main loop
/// (which reads what was admitted and says whether it is full).
pub(crate) struct Intake {
    /// Every place is taken: a run id told `busy` within [`BUSY_REPEAT`] is dropped unread.
    pub(crate) full: AtomicBool,
    /// Bytes admitted and not yet read by the main loop.
    queued: AtomicUsize,
    /// When each run id last heard `busy`.
    busy_runs: Mutex<HashMap<String, Instant>>,
    /// Starts turned away for want of a place (answered `busy` or dropped), by the second.
    turned_away: Mutex<PerSecond>,
    ignored: Arc<Mutex<Ignored>>,
}

impl Intake {
    pub(crate) fn new(ignored: Arc<Mutex<Ignored>>) -> Arc<Self> {
        Arc::new(Self {
            full: false.into(),
            queued: 0.into(),
            busy_runs: Mutex::default(),
            turned_away: Mutex::new(PerSecond::new()),
            ignored,
        })
    }

    /// On zenoh's thread: `bytes` go to the main loop unless the controller is full and their
    /// run id heard `busy` lately (read from the start's head alone), or the queue is full.
    pub(crate) fn admit(&self, bytes: &[u8], tx: &mpsc::Sender<Event>) {
        if self.full.load(Ordering::Relaxed) {
            if let Some(run) = esaa_wire::start_run(bytes) {
                if self.told_busy(&run) {
                    self.turn_away();
                    return;
                }
            }
        }
        let queued = self.queued.fetch_add(bytes.len(), Ordering::AcqRel) + bytes.len();
        if queued > QUEUED_BYTES {
            self.queued.fetch_sub(bytes.len(), Ordering::AcqRel);
            let n = bytes.len();
            self.note(|| format!("a start of {n} bytes dropped: {QUEUED_BYTES} bytes wait"));
            return;
        }
        if tx.send(Event::Message(bytes.to_vec())).is_err() {
            self.read(bytes.len());
        }
    }

    /// The main loop has read a start of `len` bytes.
    pub(crate) fn read(&self, len: usize) {
        self.queued.fetch_sub(len, Ordering::AcqRel);
    }

    /// Whether `run` heard `busy` within [`BUSY_REPEAT`].
    pub(crate) fn told_busy(&self, run: &str) -> bool {
        let runs = self.busy_runs.lock().unwrap_or_else(|p| p.into_inner());
        runs.get(run).is_some_and(|t| t.elapsed() < BUSY_REPEAT)
    }

    /// `run` is told `busy` now. Bounded: beyond `most` ids, those told long enough ago go.
    pub(crate) fn telling_busy(&self, run: &str, most: usize) {
        let mut runs = self.busy_runs.lock().unwrap_or_else(|p| p.into_inner());
        if runs.len() >= most {
            runs.retain(|_, t| t.elapsed() < BUSY_REPEAT);
        }
        if runs.len() < most {
            runs.insert(run.to_owned(), Instant::now());
        }
    }

    /// A start turned away for want of a place.
    pub(crate) fn turn_away(&self) {
        self.turned_away
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .count();
    }

    /// Starts turned away in the last second.
    pub(crate) fn turned_away(&self) -> u32 {
        self.turned_away
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .recent()
    }

    fn note(&self, why: impl FnOnce() -> String) {
        self.ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(why);
    }
}
