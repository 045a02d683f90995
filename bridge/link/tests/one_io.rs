//! A library's copy of zenoh takes one I/O thread without the process's environment
//! (vendor/zenoh-runtime/PATCH.md): a test binary of its own, so that no other test has started
//! zenoh's runtimes first.
use esaa_link::transport::{self, Network};

/// The names of this process's threads.
fn threads() -> Vec<String> {
    std::fs::read_dir("/proc/self/task")
        .unwrap()
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("comm")).ok())
        .map(|c| c.trim().to_owned())
        .collect()
}

/// The names of this process's threads once zenoh's have named themselves. A new thread
/// carries its parent's name until it runs and names itself, which on a loaded machine can
/// be after `open` returns: wait (bounded) until a tx thread is there and no other thread
/// still wears this one's name.
fn named_threads() -> Vec<String> {
    let me = std::fs::read_to_string("/proc/thread-self/comm").unwrap();
    let me = me.trim();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        let names = threads();
        let settled = names.iter().any(|n| n.starts_with("tx-"))
            && names.iter().filter(|n| *n == me).count() == 1;
        if settled || std::time::Instant::now() > deadline {
            return names;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}

#[test]
fn a_library_puts_its_zenoh_io_on_one_thread_without_the_environment() {
    if std::env::var_os("ZENOH_RUNTIME").is_some() {
        // The user's own parameters win, and this test has nothing to show.
        assert!(!transport::one_io_thread_in_library());
        return;
    }
    assert!(transport::one_io_thread_in_library());
    assert!(transport::one_io_thread_in_library(), "asked again");
    let net = Network {
        listen_nowhere: true,
        ..Network::default()
    };
    let session = transport::open(&net).unwrap();
    let names = named_threads();
    // Every runtime handed over to tx: zenoh's rx, net, acc and app pools never start.
    assert!(names.iter().any(|n| n.starts_with("tx-")), "{names:?}");
    for pool in ["rx-", "net-", "acc-", "app-"] {
        assert!(
            !names.iter().any(|n| n.starts_with(pool)),
            "{pool}: {names:?}"
        );
    }
    assert!(
        std::env::var_os("ZENOH_RUNTIME").is_none(),
        "the environment was set"
    );
    drop(session);
}
