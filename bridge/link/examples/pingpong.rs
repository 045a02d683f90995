//! Raw Zenoh round trips with the payload sizes of the lockstep protocol (a measurement out, a
//! command back), on the same session settings as esaa's master and controller: the baseline
//! the co-simulation's per-step cost is compared with (docs/benchmarks.md).
//! `cargo run --release -p esaa-link --example pingpong -- [STEPS] [CERTS]` starts the pong side
//! as a child process and prints the round-trip median and percentiles in microseconds; with
//! CERTS (a folder made by docs/secure/make-certs.sh) both sides use mutual TLS; with
//! ONE_IO_THREAD=1 in the environment both sides do their zenoh I/O on one thread, as `esaa run`
//! and a controller of capacity 1 do ([`transport::one_io_thread`]).
use esaa_link::transport::{self, Network, Security};
use esaa_wire::{Message, VERSION};
use std::path::Path;
use std::time::{Duration, Instant};
use zenoh::Wait;

fn command() -> Vec<u8> {
    Message::Command {
        v: VERSION,
        run: "bench-run-0123456789".into(),
        step: 12345,
        u: vec![0.123456789012345; 10],
        active: vec![true; 10],
        y_hat: 0.123456789012345,
        y_ref: 0.987654321098765,
    }
    .encode()
}

/// Mutual TLS as `role` with the certificates in `certs`, or none.
fn security(certs: Option<&String>, role: &str) -> Security {
    match certs {
        Some(dir) => {
            let f = |name: String| Some(Path::new(dir).join(name));
            Security {
                tls_ca: f("ca.pem".into()),
                tls_cert: f(format!("{role}.pem")),
                tls_key: f(format!("{role}.key")),
                ..Security::default()
            }
        }
        None => Security::default(),
    }
}

fn main() {
    let one_io = std::env::var_os("ONE_IO_THREAD").is_some();
    if one_io {
        transport::one_io_thread();
    }
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("pong") {
        let net = Network {
            connect: vec![args[2].clone()],
            security: security(args.get(3), "controller"),
            ..Network::default()
        };
        let session = transport::open(&net).unwrap();
        let publisher = session
            .declare_publisher("esaa/bench/pong")
            .express(true)
            .wait()
            .unwrap();
        let reply = command();
        let _sub = session
            .declare_subscriber("esaa/bench/ping")
            .callback(move |_| publisher.put(reply.clone()).wait().unwrap())
            .wait()
            .unwrap();
        // Serves until the ping side kills it.
        loop {
            std::thread::park();
        }
    }
    let steps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let certs = args.get(2);
    // The ping side listens on a port the system picks; the pong side connects to it (by the
    // name in the certificates with TLS).
    let net = Network {
        listen: vec![match certs {
            Some(_) => "tls/localhost:0".into(),
            None => "tcp/127.0.0.1:0".into(),
        }],
        security: security(certs, "master"),
        ..Network::default()
    };
    let session = transport::open(&net).unwrap();
    let listening = transport::listening(&session);
    let port = listening
        .iter()
        .find_map(|l| l.rsplit(':').next()?.parse::<u16>().ok())
        .expect("a listener");
    let endpoint = match certs {
        Some(_) => format!("tls/localhost:{port}"),
        None => format!("tcp/127.0.0.1:{port}"),
    };
    let mut pong = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["pong", &endpoint])
        .args(certs)
        .spawn()
        .unwrap();
    let subscriber = session
        .declare_subscriber("esaa/bench/pong")
        .wait()
        .unwrap();
    let publisher = session
        .declare_publisher("esaa/bench/ping")
        .express(true)
        .wait()
        .unwrap();
    let ping = Message::Measurement {
        v: VERSION,
        run: "bench-run-0123456789".into(),
        step: 12345,
        t: 12.345,
        y: 0.123456789012345,
    }
    .encode();
    // Warm up until the pong side answers.
    loop {
        publisher.put(ping.clone()).wait().unwrap();
        if subscriber
            .recv_timeout(Duration::from_millis(200))
            .unwrap()
            .is_some()
        {
            break;
        }
    }
    let mut rtt = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = Instant::now();
        publisher.put(ping.clone()).wait().unwrap();
        subscriber
            .recv_timeout(Duration::from_secs(5))
            .unwrap()
            .expect("pong");
        rtt.push(t.elapsed().as_secs_f64() * 1e6);
    }
    pong.kill().unwrap();
    pong.wait().unwrap();
    let mean = rtt.iter().sum::<f64>() / rtt.len() as f64;
    rtt.sort_by(f64::total_cmp);
    let q = |p: f64| rtt[((rtt.len() - 1) as f64 * p) as usize];
    println!(
        "raw zenoh round trip over {}{} ({} B out, {} B back), {steps} samples: mean {mean:.1} us, p50 {:.1} us, p90 {:.1} us, p99 {:.1} us",
        if certs.is_some() { "TLS" } else { "TCP" },
        if one_io { ", one I/O thread" } else { "" },
        ping.len(),
        command().len(),
        q(0.5),
        q(0.9),
        q(0.99)
    );
}
