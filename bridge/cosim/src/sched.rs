//! How this process's threads share the CPUs: how many they may use, and policies set on the
//! calling thread, inherited by the threads it starts afterwards.

/// The CPUs this thread may run on (its affinity): what a spinning wait competes for, and
/// whether the process must take turns on one.
pub fn cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs this thread at the lowest CPU priority (nice 19): work beside the lockstep loops, such
/// as planning a run or loading a run's FMU, then yields the cores to the threads that step.
pub fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority on this thread's own id (Linux keeps a nice value per thread).
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, 19);
    }
}

/// SCHED_BATCH for this thread and those it starts later: no wakeup preemption. On one CPU a
/// thread that wakes another (a publish waking zenoh's I/O thread, an answer waking the run's
/// thread) then finishes its turn and blocks before the woken one runs, instead of being
/// preempted mid-publish and switched back to: pinned, a step went from 37 to 27 us
/// (docs/benchmarks.md). Not where the process may use more CPUs: there the woken thread gets
/// an idle one either way (spread, medians of 5: 43.3 us without, 43.1 with), and on a busy
/// machine it would wait out other programs' time slices.
pub fn take_turns() {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: sets the calling thread's own policy from a valid parameter; any user may
        // move from SCHED_OTHER to SCHED_BATCH. Refused, the process keeps its policy.
        unsafe { libc::sched_setscheduler(0, libc::SCHED_BATCH, &param) };
    }
}
