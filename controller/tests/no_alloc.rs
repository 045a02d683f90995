//! The control tick allocates nothing: counted with a global allocator over many ticks,
//! across switching boundaries.
// A global allocator is unsafe to implement; each unsafe block says why it is sound.
#![allow(unsafe_code)]
use esaa_controller::{plan, Controller, Design, Reference, Selection};
use esaa_model::{Lti, Params};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call goes to the system allocator unchanged; only a counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: forwards to the system allocator with the layout given.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwards to the system allocator with the layout given.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn tick_does_not_allocate() {
    let lti = Lti::new(&Params::default());
    let reference = Reference::Sinusoid {
        amplitude: 1.0,
        frequency: 0.2,
    };
    let (design, selection) = (Design::default(), Selection::default());
    let p = plan(&lti, &reference, &design, &selection, 12.0).unwrap();
    let steps = 12_000;
    let mut ctl = Controller::new(
        &p,
        &lti,
        &reference,
        &design,
        1e-3,
        steps,
        &Params::default(),
    )
    .unwrap();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut sum = 0.0;
    for k in 0..steps {
        let c = ctl.tick(k, 0.01 * (k as f64 * 1e-3).sin()).unwrap();
        sum += c.u[9];
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(sum.is_finite());
    assert_eq!(
        after - before,
        0,
        "{} allocations in {steps} ticks",
        after - before
    );
}
