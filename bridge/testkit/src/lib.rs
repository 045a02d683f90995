//! What esaa's integration tests share (a dev-dependency only): child processes reaped on drop
//! and their logs, waits with deadlines instead of fixed sleeps, endpoints read back from a
//! listener on port 0, forged protocol messages.

use std::io::BufRead;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The repository root (scenarios, docs/secure, tests).
pub fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The longest any wait for another process lasts before the test fails.
pub const PATIENCE: Duration = Duration::from_secs(60);

/// Polls `f` until it gives a value; panics naming `what` (and what `f` last saw, through the
/// message) after `timeout`. The one wait for what another process makes happen (a log line, a
/// file, a listener, an exit): never a fixed sleep.
pub fn poll<T>(
    what: impl std::fmt::Display,
    timeout: Duration,
    mut f: impl FnMut() -> Option<T>,
) -> T {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Polls `ok` until it holds; panics naming `what` after `timeout`.
pub fn wait_for(what: &str, timeout: Duration, mut ok: impl FnMut() -> bool) {
    poll(what, timeout, || ok().then_some(()))
}

/// A child process killed and reaped when dropped.
pub struct Reap(pub Child);

impl Reap {
    pub fn spawn(command: &mut Command) -> Self {
        Self(command.spawn().expect("the child starts"))
    }
}

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A child process whose stderr is collected as it comes, killed and reaped when dropped.
pub struct Logged {
    child: Option<Child>,
    log: Arc<Mutex<String>>,
    reader: Option<JoinHandle<()>>,
}

impl Logged {
    pub fn spawn(command: &mut Command) -> Self {
        let mut child = command
            .stderr(Stdio::piped())
            .spawn()
            .expect("the child starts");
        let log = Arc::new(Mutex::new(String::new()));
        let (stderr, sink) = (child.stderr.take().expect("piped"), log.clone());
        let reader = std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                sink.lock().unwrap().push_str(&(line + "\n"));
            }
        });
        Self {
            child: Some(child),
            log,
            reader: Some(reader),
        }
    }

    pub fn id(&self) -> u32 {
        self.child.as_ref().expect("running").id()
    }

    pub fn child(&mut self) -> &mut Child {
        self.child.as_mut().expect("running")
    }

    /// What the child logged so far.
    pub fn so_far(&self) -> String {
        self.log.lock().unwrap().clone()
    }

    /// Waits until the child has logged `text`.
    pub fn wait_for(&self, text: &str) {
        let what = Shown(|| format!("the child to log {text:?}: {}", self.so_far()));
        poll(what, PATIENCE, || {
            self.so_far().contains(text).then_some(())
        })
    }

    /// The endpoint of `kind` (`tcp`, `tls`) the child logged as `listening on ...`: how a
    /// listener on port 0 is reached.
    pub fn endpoint(&self, kind: &str) -> String {
        let prefix = format!("{kind}/");
        let found = |log: &str| {
            log.lines()
                .filter_map(|l| l.split_once("listening on ").map(|(_, e)| e))
                .flat_map(str::split_whitespace)
                .find(|e| e.starts_with(&prefix))
                .map(str::to_string)
        };
        let what = Shown(|| format!("the child to say where it listens: {}", self.so_far()));
        poll(what, PATIENCE, || found(&self.so_far()))
    }

    pub fn kill(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
        }
    }

    /// Stops the child and returns all it logged: its stderr read to the end.
    pub fn log(mut self) -> String {
        self.kill();
        let _ = self.child.take().expect("running").wait();
        if let Some(reader) = self.reader.take() {
            reader.join().unwrap();
        }
        self.so_far()
    }
}

impl Drop for Logged {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// A message made only when shown (a log read at the moment a wait fails).
struct Shown<F: Fn() -> String>(F);

impl<F: Fn() -> String> std::fmt::Display for Shown<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&(self.0)())
    }
}

/// The port of an endpoint such as `tcp/127.0.0.1:40123`.
pub fn port(endpoint: &str) -> u16 {
    endpoint
        .rsplit(':')
        .next()
        .and_then(|p| p.parse().ok())
        .unwrap_or_else(|| panic!("no port in {endpoint:?}"))
}
