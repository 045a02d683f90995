//! The wire protocol's per-step cost: one measurement and one command (a run on its own keys),
//! and a lane's batch of 8 (a sweep's group), each encoded and decoded.
use criterion::{criterion_group, criterion_main, Criterion};
use esaa_wire::{Batch, Commanded, Measured, Message, VERSION};
use std::hint::black_box;

fn command(run: &str) -> Commanded {
    Commanded {
        run: run.into(),
        step: 12345,
        nonce: 1234567890123456789 >> 11,
        u: (0..10).map(|i| 0.123456789012345 * i as f64).collect(),
        active: (0..10).map(|i| i % 3 == 0).collect(),
        y_hat: 0.123456789012345,
        y_ref: 0.987654321098765,
    }
}

fn measured(run: &str) -> Measured {
    Measured {
        run: run.into(),
        step: 12345,
        nonce: 1234567890123456789 >> 11,
        t: 12.345,
        y: 0.123456789012345,
    }
}

fn protocol(c: &mut Criterion) {
    let run = "sweep-0123456789abcdef-0007";
    let m = Message::Measurement {
        v: VERSION,
        run: run.into(),
        step: 12345,
        nonce: 1234567890123456789 >> 11,
        t: 12.345,
        y: 0.123456789012345,
    };
    let cmd = command(run).into_message();
    let runs: Vec<String> = (0..8).map(|i| format!("{run}-{i}")).collect();
    let ms = Batch::Measurements {
        v: VERSION,
        lane: "lane-0123456789abcdef".into(),
        items: runs.iter().map(|r| measured(r)).collect(),
    };
    let cs = Batch::Commands {
        v: VERSION,
        lane: "lane-0123456789abcdef".into(),
        items: runs.iter().map(|r| command(r)).collect(),
    };
    let mut g = c.benchmark_group("protocol");
    for (name, msg) in [("measurement", &m), ("command", &cmd)] {
        encode_decode(&mut g, name, msg.encode(), || msg.encode(), Message::decode);
    }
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
