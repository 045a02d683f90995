//! The process and the OS: how this process's threads share the CPUs (how many they may use,
//! policies set on the calling thread and inherited by the threads it starts afterwards), its
//! CPU clock, and children that die with it. The one module of the co-simulation crates that
//! calls the OS directly, so the one with `unsafe` (each block says why it is sound).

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
/// preempted mid-publish and switched back to (a pinned step is faster, docs/benchmarks-log.md).
/// Not where the process may use more CPUs: there the woken thread gets an idle one either way
/// (measured no faster), and on a busy machine it would wait out other programs' time slices.
pub fn take_turns() {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: sets the calling thread's own policy from a valid parameter; any user may
        // move from SCHED_OTHER to SCHED_BATCH. Refused, the process keeps its policy.
        unsafe { libc::sched_setscheduler(0, libc::SCHED_BATCH, &param) };
    }
}

/// CPU time this process has used so far, s (0 where the clock is missing).
pub fn process_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid pointer given.
    if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } != 0 {
        return 0.0;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Starts `command`, its child killed with this process however this process ends (Linux; a
/// plain spawn elsewhere). The fork happens on one thread that lives as long as the process:
/// PR_SET_PDEATHSIG fires when the forking *thread* ends, and callers' threads (a Python call's,
/// a Dask task's, a sweep's workers) come and go while their children must live on.
#[cfg(target_os = "linux")]
pub fn spawn_dying_with_parent(
    mut command: std::process::Command,
) -> std::io::Result<std::process::Child> {
    use std::os::unix::process::CommandExt;
    use std::sync::{mpsc, OnceLock};
    type Job = (
        std::process::Command,
        mpsc::Sender<std::io::Result<std::process::Child>>,
    );
    static SPAWNER: OnceLock<Option<mpsc::Sender<Job>>> = OnceLock::new();
    // SAFETY: the closure runs in the child between fork and exec and only calls prctl,
    // which is async-signal-safe and touches no memory of the parent.
    unsafe {
        command.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            Ok(())
        });
    }
    let spawner = SPAWNER.get_or_init(|| {
        let (jobs, queue) = mpsc::channel::<Job>();
        std::thread::Builder::new()
            .name("esaa-spawner".into())
            .spawn(move || {
                for (mut command, reply) in queue {
                    let _ = reply.send(command.spawn());
                }
            })
            .ok()
            .map(|_| jobs)
    });
    let gone = || std::io::Error::other("the thread that starts children is gone");
    match spawner {
        Some(jobs) => {
            let (reply, answer) = mpsc::channel();
            jobs.send((command, reply)).map_err(|_| gone())?;
            answer.recv().map_err(|_| gone())?
        }
        // No thread to be had: started here, it dies with this thread instead.
        None => command.spawn(),
    }
}

/// Starts `command` (elsewhere than Linux, nothing ties the child to this process).
#[cfg(not(target_os = "linux"))]
pub fn spawn_dying_with_parent(
    mut command: std::process::Command,
) -> std::io::Result<std::process::Child> {
    command.spawn()
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use std::io::{BufRead, BufReader, Write};
    use std::process::{Command, Stdio};

    /// A child started on a thread that then ends (a Python call's, a worker's) must live on:
    /// PR_SET_PDEATHSIG fires when the forking thread ends, not the process.
    #[test]
    fn a_child_outlives_the_thread_that_started_it() {
        let (child, tid) = std::thread::spawn(|| {
            let mut command = Command::new("cat");
            command.stdin(Stdio::piped()).stdout(Stdio::piped());
            // SAFETY: gettid has no preconditions.
            (super::spawn_dying_with_parent(command), unsafe {
                libc::gettid()
            })
        })
        .join()
        .expect("the thread ran");
        let mut child = child.expect("cat starts");
        // Gone for the kernel too (its exit, and so the parent-death signal, is done): a
        // condition of the kernel's, not a clock.
        while std::path::Path::new(&format!("/proc/self/task/{tid}")).exists() {
            std::thread::yield_now();
        }
        let mut stdin = child.stdin.take().expect("piped");
        let said = stdin.write_all(b"alive\n").and_then(|()| stdin.flush());
        let mut line = String::new();
        let heard = said.and_then(|()| {
            BufReader::new(child.stdout.take().expect("piped")).read_line(&mut line)
        });
        drop(stdin);
        let _ = child.kill();
        let _ = child.wait();
        assert!(
            heard.is_ok() && line == "alive\n",
            "the child died with its thread: {heard:?}"
        );
    }
}
