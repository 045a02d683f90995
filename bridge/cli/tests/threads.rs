//! How the controller and the master's children use the machine: zenoh's I/O on one thread
//! where it pays, taking turns on one CPU, children that listen nowhere.
// The tests pin processes through the OS; each unsafe block says why it is sound.
#![allow(unsafe_code)]

mod common;
use common::cosim::*;

#[cfg(target_os = "linux")]
#[test]
fn a_controller_of_capacity_one_does_all_its_zenoh_io_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 2, 0.05, false);
    for capacity in ["1", "2"] {
        let peer = Peer::start(&["--capacity", capacity]);
        let out = dir.path().join(format!("out{capacity}"));
        let o = master(&file, &peer.endpoint, &out, &[])
            .wait_with_output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        // After a whole run: every runtime it needed has started its threads. Handed over,
        // they are all tx's (its worker, and a blocking thread for zenoh's waits).
        let threads = zenoh_threads(peer.id());
        if capacity == "1" {
            assert!(
                !threads.is_empty() && threads.iter().all(|t| t.starts_with("tx-")),
                "capacity 1: {threads:?}"
            );
        } else {
            assert!(
                threads.iter().any(|t| t.starts_with("rx-")) && threads.contains(&"tx-0".into()),
                "capacity 2 keeps zenoh's pools: {threads:?}"
            );
        }
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_controller_of_capacity_one_pinned_to_one_cpu_takes_turns_on_it() {
    // The first CPU this test may use (a machine's cpuset need not hold CPU 0).
    // SAFETY: sched_getaffinity fills the zeroed set it is given.
    let cpu = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set);
        (0..libc::CPU_SETSIZE as usize)
            .find(|&c| libc::CPU_ISSET(c, &set))
            .unwrap()
    };
    let pin = move |c: &mut Command| {
        use std::os::unix::process::CommandExt;
        // SAFETY: sched_setaffinity on the child itself, between fork and exec.
        unsafe {
            c.pre_exec(move || {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpu, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
                Ok(())
            });
        }
    };
    let pinned = Peer::start_with(&["--capacity", "1"], pin);
    let spread = Peer::start_with(&["--capacity", "1"], |_| {});
    let pooled = Peer::start_with(&["--capacity", "2"], pin);
    for p in [&pinned, &spread, &pooled] {
        p.wait_for("waiting for runs");
    }
    let id = |p: &Peer| p.id();
    assert_eq!(policy(id(&pinned)), libc::SCHED_BATCH);
    if std::thread::available_parallelism().unwrap().get() > 1 {
        assert_eq!(policy(id(&spread)), libc::SCHED_OTHER);
    }
    assert_eq!(policy(id(&pooled)), libc::SCHED_OTHER);
}

#[cfg(target_os = "linux")]
#[test]
fn the_controller_child_of_a_run_listens_nowhere() {
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 4, 30.0, false);
    let master = Reap(
        esaa()
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(dir.path().join("out"))
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let mut child = None;
    wait_for("the controller child's connection", PATIENCE, || {
        child = children(master.0.id()).into_iter().find(|&c| connected(c));
        child.is_some()
    });
    // It listened before it connected, had it been going to (zenoh opens listeners first).
    let listening = listening(child.unwrap());
    assert!(listening.is_empty(), "{listening:?}");
}

#[cfg(target_os = "linux")]
#[test]
fn a_sweeps_controller_children_listen_nowhere_and_up_to_8_runs_do_their_zenoh_io_on_one_thread() {
    // 4 in flight: one group of 4 on the first of two children.
    let (threads, listeners) = sweep_children(4, 1.0, &["--in-flight", "4"]);
    assert!(listeners.is_empty(), "{listeners:?}");
    assert!(!threads.is_empty(), "no zenoh thread seen");
    assert!(threads.iter().all(|t| t.starts_with("tx-")), "{threads:?}");
    // 16 in flight on one child: 16 runs, zenoh's pools.
    let (threads, listeners) =
        sweep_children(16, 0.5, &["--in-flight", "16", "--controllers", "1"]);
    assert!(listeners.is_empty(), "{listeners:?}");
    assert!(threads.iter().any(|t| t.starts_with("rx-")), "{threads:?}");
}
