//! A crew of threads that stays awake between the batches of one search.
//!
//! Phase 1 solves its candidates a greedy step at a time: a batch, then a little serial work
//! (pick the best, maybe a floor), then the next batch. Handed to rayon, each batch finds the
//! other workers asleep, and on a small VM waking one (a halted vCPU) costs hundreds of
//! microseconds, as long as a small batch itself (docs/benchmarks-log.md, Phase 1 at n = 10).
//! The crew's helpers spin, yielding, for [`SPIN`] after
//! each batch before they wait, so the next batch finds them awake.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard};
use std::thread;
use std::time::{Duration, Instant};

/// How long an idle thread of the crew spins before it waits: longer than the serial work
/// between two batches at small n, short beside the batches of large n.
const SPIN: Duration = Duration::from_millis(2);

/// What one item's work gave: its result, or the panic it raised (re-raised by the driver).
type Outcome<R> = thread::Result<R>;

/// The work `work` applied to batches of items by the calling thread (the driver, in
/// [`Crew::map`]) and by helpers on the other threads of rayon's pool.
pub(crate) struct Crew<'f, T, R> {
    work: &'f (dyn Fn(T) -> R + Sync),
    state: Mutex<State<T, R>>,
    changed: Condvar,
    /// Items of the current batch not yet taken, read without the lock while spinning.
    open: AtomicUsize,
    /// Items of the current batch whose outcome is not back yet.
    pending: AtomicUsize,
    finished: AtomicBool,
}

struct State<T, R> {
    items: Vec<Option<T>>,
    next: usize,
    outcomes: Vec<Option<Outcome<R>>>,
}

/// Runs `driver` with a crew applying `work`, one helper on every other thread of the current
/// rayon pool; the helpers end with `driver`. On a pool of one thread the driver works alone.
pub(crate) fn with_crew<T: Send, R: Send, O: Send>(
    work: &(dyn Fn(T) -> R + Sync),
    driver: impl FnOnce(&Crew<'_, T, R>) -> O + Send,
) -> O {
    let crew = Crew {
        work,
        state: Mutex::new(State {
            items: Vec::new(),
            next: 0,
            outcomes: Vec::new(),
        }),
        changed: Condvar::new(),
        open: AtomicUsize::new(0),
        pending: AtomicUsize::new(0),
        finished: AtomicBool::new(false),
    };
    rayon::scope(|scope| {
        for _ in 1..rayon::current_num_threads() {
            scope.spawn(|_| crew.help());
        }
        // Ends the helpers however the driver leaves, a panic included.
        struct Finish<'c, 'f, T, R>(&'c Crew<'f, T, R>);
        impl<T, R> Drop for Finish<'_, '_, T, R> {
            fn drop(&mut self) {
                let _state = self.0.lock();
                self.0.finished.store(true, Ordering::Release);
                self.0.changed.notify_all();
            }
        }
        let _finish = Finish(&crew);
        driver(&crew)
    })
}

impl<T, R> Crew<'_, T, R> {
    /// `work` applied to every item, in order, the crew helping.
    pub(crate) fn map(&self, items: Vec<T>) -> Vec<R> {
        let count = items.len();
        {
            let mut state = self.lock();
            state.items = items.into_iter().map(Some).collect();
            state.next = 0;
            state.outcomes = (0..count).map(|_| None).collect();
            self.pending.store(count, Ordering::Release);
            self.open.store(count, Ordering::Release);
        }
        self.changed.notify_all();
        while self.work_one() {}
        self.idle(|| self.pending.load(Ordering::Acquire) == 0);
        let outcomes = std::mem::take(&mut self.lock().outcomes);
        outcomes
            .into_iter()
            .map(|o| match o.expect("every item of the batch is done") {
                Ok(r) => r,
                Err(panic) => resume_unwind(panic),
            })
            .collect()
    }

    /// A helper: items while there are any, spinning then waiting in between, until finished.
    fn help(&self) {
        loop {
            while self.work_one() {}
            self.idle(|| {
                self.open.load(Ordering::Acquire) > 0 || self.finished.load(Ordering::Acquire)
            });
            if self.finished.load(Ordering::Acquire) {
                return;
            }
        }
    }

    /// Takes one item of the current batch and does it; `false` when none is left, or the
    /// driver has gone (a batch it abandoned is not finished for nobody).
    fn work_one(&self) -> bool {
        if self.open.load(Ordering::Acquire) == 0 || self.finished.load(Ordering::Acquire) {
            return false;
        }
        let (index, item) = {
            let mut state = self.lock();
            let index = state.next;
            let Some(item) = state.items.get_mut(index).and_then(Option::take) else {
                return false;
            };
            state.next += 1;
            self.open.fetch_sub(1, Ordering::AcqRel);
            (index, item)
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| (self.work)(item)));
        let mut state = self.lock();
        state.outcomes[index] = Some(outcome);
        if self.pending.fetch_sub(1, Ordering::AcqRel) == 1 {
            self.changed.notify_all();
        }
        true
    }

    /// Returns once `ready()`: spinning (yielding) for up to [`SPIN`], then waiting to be told.
    /// Every change that can make `ready()` true is made under the lock and notified.
    fn idle(&self, ready: impl Fn() -> bool) {
        let start = Instant::now();
        while start.elapsed() < SPIN {
            if ready() {
                return;
            }
            thread::yield_now();
        }
        let state = self.lock();
        let _state = self
            .changed
            .wait_while(state, |_| !ready())
            .unwrap_or_else(|e| e.into_inner());
    }

    /// The state, whatever a panicking holder left: every write to it is a whole assignment.
    fn lock(&self) -> MutexGuard<'_, State<T, R>> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_every_batch_in_order_on_any_pool() {
        for threads in [1, 2, 4] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let square = |x: u64| x * x;
            let out = pool.install(|| {
                with_crew(&square, |crew| {
                    (0..50u64)
                        .map(|b| crew.map((0..b).collect()).iter().sum::<u64>())
                        .collect::<Vec<_>>()
                })
            });
            let expected: Vec<u64> = (0..50u64).map(|b| (0..b).map(|x| x * x).sum()).collect();
            assert_eq!(out, expected, "{threads} threads");
        }
    }

    #[test]
    fn a_panicking_item_reaches_the_driver_and_ends_the_crew() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let work = |x: u32| {
            assert!(x != 7, "item seven");
            x
        };
        let caught = pool.install(|| {
            catch_unwind(AssertUnwindSafe(|| {
                with_crew(&work, |crew| crew.map((0..20).collect()))
            }))
        });
        let panic = caught.expect_err("the panic reaches the driver");
        assert_eq!(panic.downcast_ref::<&str>(), Some(&"item seven"));
        // The pool is whole again: its helper ended.
        assert_eq!(
            pool.install(|| with_crew(&work, |crew| crew.map(vec![1, 2]))),
            [1, 2]
        );
    }
}
