//! The wire protocol's per-step cost: one measurement and one command (a run on its own keys),
//! each encoded and decoded, sealed and opened; and a lane's batch of 8 sealed items (a sweep's
//! group).
use criterion::{criterion_group, criterion_main, Criterion};
use esaa_wire::seal::transcript;
use esaa_wire::{Batch, Commanded, Direction, Envelope, Ephemeral, Message, RunKey, VERSION};
use std::hint::black_box;

fn command(run: &str) -> Commanded {
    Commanded {
        run: run.into(),
        step: 12345,
        u: (0..10).map(|i| 0.123456789012345 * i as f64).collect(),
        active: (0..10).map(|i| i % 3 == 0).collect(),
        y_hat: 0.123456789012345,
        y_ref: 0.987654321098765,
    }
}

/// Both ends' keys of `run`.
fn keys(run: &str) -> (RunKey, RunKey) {
    let (m, c) = (Ephemeral::new(), Ephemeral::new());
    let t = transcript(run, "c", &m.public_bytes(), &c.public_bytes());
    let to_controller = Direction::ToController;
    (
        m.agree(&c.public_bytes(), &t, run, to_controller).unwrap(),
        c.agree(&m.public_bytes(), &t, run, Direction::ToMaster)
            .unwrap(),
    )
}

fn protocol(c: &mut Criterion) {
    let run = "sweep-0123456789abcdef-0007";
    let m = Message::Measurement {
        v: VERSION,
        run: run.into(),
        step: 12345,
        t: 12.345,
        y: 0.123456789012345,
    };
    let cmd = command(run).into_message();
    let mut g = c.benchmark_group("protocol");
    for (name, msg) in [("measurement", &m), ("command", &cmd)] {
        encode_decode(&mut g, name, msg.encode(), || msg.encode(), Message::decode);
    }
    // The command as the wire carries it: sealed in its frame, and opened again. The frames to
    // open are sealed first (untimed), each with the next counter, as a run's stream is.
    let (mut master, mut controller) = keys(run);
    g.bench_function("command_sealed/seal", |b| {
        b.iter(|| {
            let sealed = controller.seal_one(&cmd.encode());
            black_box(Envelope::from(sealed).encode())
        })
    });
    g.bench_function("command_sealed/open", |b| {
        b.iter_custom(|iters| {
            let frames: Vec<Vec<u8>> = (0..iters)
                .map(|_| {
                    let sealed = controller.seal_one(&cmd.encode());
                    Envelope::from(sealed).encode()
                })
                .collect();
            let began = std::time::Instant::now();
            for bytes in &frames {
                let e = Envelope::decode(black_box(bytes)).unwrap();
                let plain = master.open(&e.sealed).unwrap().unwrap();
                black_box(Message::decode_opened(&plain).unwrap());
            }
            began.elapsed()
        })
    });
    let runs: Vec<String> = (0..8).map(|i| format!("{run}-{i}")).collect();
    let items = |m: &dyn Fn(&str) -> Message| {
        runs.iter()
            .map(|r| keys(r).0.seal_one(&m(r).encode()))
            .collect::<Vec<_>>()
    };
    let ms = Batch::Measurements {
        v: VERSION,
        lane: "lane-0123456789abcdef".into(),
        items: items(&|r| Message::Measurement {
            v: VERSION,
            run: r.into(),
            step: 12345,
            t: 12.345,
            y: 0.123456789012345,
        }),
    };
    let cs = Batch::Commands {
        v: VERSION,
        lane: "lane-0123456789abcdef".into(),
        items: items(&|r| command(r).into_message()),
    };
    for (name, batch) in [("lane_measurements_8", &ms), ("lane_commands_8", &cs)] {
        encode_decode(
            &mut g,
            name,
            batch.encode(),
            || batch.encode(),
            Batch::decode,
        );
    }
    g.finish();
}

/// `NAME/encode` and `NAME/decode` of one payload, `bytes`.
fn encode_decode<T, E: std::fmt::Debug>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    bytes: Vec<u8>,
    encode: impl Fn() -> Vec<u8>,
    decode: impl Fn(&[u8]) -> Result<T, E>,
) {
    g.bench_function(format!("{name}/encode"), |b| b.iter(|| black_box(encode())));
    g.bench_function(format!("{name}/decode"), |b| {
        b.iter(|| decode(black_box(&bytes)).unwrap())
    });
}

criterion_group!(benches, protocol);
criterion_main!(benches);
