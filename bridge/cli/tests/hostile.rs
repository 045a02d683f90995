//! Hostile and broken peers: forged, fuzzed and flooding messages, fake controllers, crash and
//! memory starts, another protocol version; nothing is applied, the service serves on.

mod common;
use common::cosim::*;

#[test]
fn lanes_answer_their_own_runs_in_one_message_and_nothing_else() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    for (run, lane) in [
        ("ra", Some("L1")),
        ("rb", Some("L1")),
        ("rc", None),
        ("rd", Some("L2")),
    ] {
        assert!(
            matches!(
                raw.start_on(&cid, run, &short(0), lane),
                Message::Ready { .. }
            ),
            "{run}"
        );
    }
    raw.listen(&protocol::lane_to_master("default", &cid, "L1"));
    raw.listen(&protocol::lane_to_master("default", &cid, "L2"));
    let on = |lane: &str| protocol::lane_to_controller("default", &cid, lane);
    // One message for both runs of L1; the run on its own keys, the run of another lane and an
    // unknown run in it are not answered. (A measurement of a step already answered, sealed
    // anew, is its master's error: answered with an error that ends the run.)
    raw.put(
        &on("L1"),
        raw.measurements(
            "L1",
            &[("ra", 0), ("rb", 0), ("rc", 0), ("rd", 0), ("zz", 0)],
        ),
    );
    let seen = replies_until(&raw, "rb", 0);
    assert_eq!(
        seen,
        [("lane:ra".to_string(), 0), ("lane:rb".to_string(), 0)]
    );
    // A laned run takes nothing on its own keys; a lane message whose lane is not its key's,
    // garbage, another version and a command sent to the controller change nothing.
    raw.measure("ra", 1);
    raw.put(&on("L1"), raw.measurements("L2", &[("rd", 0)]));
    raw.put(&on("L2"), b"\xff{garbage".to_vec());
    raw.put(
        &on("L2"),
        br#"{"type":"measurements","v":3,"lane":"L2","items":[]}"#.to_vec(),
    );
    raw.put(&on("nolane"), raw.measurements("nolane", &[("rd", 0)]));
    raw.put(
        &on("L2"),
        Batch::Commands {
            v: VERSION,
            lane: "L2".into(),
            items: Vec::new(),
        }
        .encode(),
    );
    raw.put(&on("L2"), raw.measurements("L2", &[("rd", 0)]));
    assert_eq!(replies_until(&raw, "rd", 0), [("lane:rd".to_string(), 0)]);
    // The runs go on where they were: ra and rb at step 1, rc on its own keys at 0.
    raw.put(&on("L1"), raw.measurements("L1", &[("rb", 1), ("ra", 1)]));
    assert_eq!(
        replies_until(&raw, "ra", 1),
        [("lane:rb".to_string(), 1), ("lane:ra".to_string(), 1)]
    );
    raw.measure("rc", 0);
    assert_eq!(replies_until(&raw, "rc", 0), [("own:rc".to_string(), 0)]);
}

#[test]
fn crash_and_memory_starts_are_refused_and_the_controller_serves_on() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    // Each of these crashed or exhausted the controller before scenarios were bounded.
    for (i, n) in [1usize << 32, 1 << 61, 1_000_000_000_000, 100_000]
        .into_iter()
        .enumerate()
    {
        let mut s = short(0);
        s.plant.actuators = n;
        let (code, message) = refusal(raw.start(&cid, &format!("crash{i}"), &s));
        assert_eq!(code, protocol::ErrorCode::BadScenario, "{message}");
        assert!(message.contains("plant.actuators"), "{message}");
    }
    let mut s = short(0);
    s.duration = 1e12;
    let (code, message) = refusal(raw.start(&cid, "memory", &s));
    assert_eq!(code, protocol::ErrorCode::BadScenario);
    assert!(message.contains("duration"), "{message}");
    // Still serving, and a second start of the active run is ignored.
    assert!(matches!(
        raw.start(&cid, "ok", &short(0)),
        Message::Ready { .. }
    ));
    raw.put(
        &protocol::controller_start("default", &cid),
        br#"{"type":"start","v":2,"run":"ok"}"#.to_vec(),
    );
    raw.measure("ok", 0);
    assert!(matches!(
        raw.next(PATIENCE),
        Some(Message::Command { step: 0, .. })
    ));
}

#[test]
fn a_fake_controller_with_an_implausible_plan_is_refused_and_nothing_is_applied() {
    let (stderr, dir) = master_against_fake(implausible_ready);
    assert!(stderr.contains("implausible plan"), "{stderr}");
    assert!(
        !dir.path().join("out/trace.csv").exists(),
        "no step was taken"
    );
}

#[test]
fn nonsense_from_a_controller_fails_the_master_clearly_not_fatally() {
    // A controller that answers every measurement with garbage, another version, a command for
    // the wrong step, or the right command under a key not the run's: never applied, the run
    // fails in time.
    fn garbage(m: Message) -> Vec<Reply> {
        match m {
            // A genuine plan, so that only the commands are wrong.
            Message::Start { run, scenario, .. } => vec![Reply::Sealed(Message::Ready {
                v: VERSION,
                run,
                controller: "fake".into(),
                lane: None,
                plan: esaa_cosim::run::plan_run(&scenario, scenario.steps())
                    .unwrap()
                    .summary,
            })],
            Message::Measurement { run, step, .. } => {
                let command = |step| Message::Command {
                    v: VERSION,
                    run: run.clone(),
                    step,
                    u: vec![0.0; 10],
                    active: vec![false; 10],
                    y_hat: 0.0,
                    y_ref: 0.0,
                };
                vec![match step % 4 {
                    0 => Reply::Raw(b"{\"type\": \"command\", \"v\": 3, \"u\": ".to_vec()),
                    1 => {
                        Reply::Raw(format!(r#"{{"type":"stop","v":1,"run":"{run}"}}"#).into_bytes())
                    }
                    2 => Reply::Sealed(command(step + 7)),
                    // The right command, in the clear or under another key: not the run's.
                    _ => Reply::Raw(forged(&run, step + 1, &command(step))),
                }]
            }
            _ => vec![],
        }
    }
    let (stderr, dir) = master_against_fake(garbage);
    assert!(
        stderr.contains("no command from the controller"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        trace(&dir.path().join("out")).is_empty(),
        "nothing was applied"
    );
}

#[test]
fn forged_lane_commands_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let peer = Peer::start(&["--quiet"]);
    // Eve watches the lanes' commands and sends each item back again (a replay), and one of
    // her own for the next step, 1000 cN on every actuator, under a key of hers; and garbage.
    let mut eve = Raw::connect(&peer.endpoint);
    let cid = eve.controller();
    eve.listen(&format!("esaa/default/controller/{cid}/lane/*/to_master"));
    let attack = eve.attack(move |eve| {
        let Ok(Event::Message(bytes)) = eve.events.recv_timeout(Duration::from_millis(200)) else {
            return false;
        };
        let Ok(Batch::Commands { lane, items, .. }) = Batch::decode(&bytes) else {
            return false;
        };
        let key = protocol::lane_to_master("default", &cid, &lane);
        let mut replayed = items.clone();
        for item in &items {
            let command = Message::Command {
                v: VERSION,
                run: item.run.clone(),
                step: item.n,
                u: vec![1000.0; 10],
                active: vec![true; 10],
                y_hat: 0.0,
                y_ref: 0.0,
            };
            let mut s = stranger_key(&item.run).seal_one(&command.encode());
            s.n = item.n + 1;
            replayed.push(s);
        }
        eve.put(
            &key,
            Batch::Commands {
                v: VERSION,
                lane,
                items: replayed,
            }
            .encode(),
        );
        eve.put(&key, b"\x00garbage".to_vec());
        true
    });
    let sweep = short_sweep(dir.path(), 3);
    sweep_equal_to_in_process(dir.path(), &sweep, &peer.endpoint, 3);
    assert!(attack.end() > 100, "the attack hardly ran");
}

/// The takeover of finding 1 of the run-security issue, and every message that once killed a
/// run: Eve sees every run's traffic and, for each message the controller sends, replays it to
/// both sides, injects the next command (1000 cN on every actuator, under a key of hers: the
/// master's measurement k+1 raced and answered, as she did on version 2 for 4 499 of 5 000
/// steps), and now and then a forged error, stop, measurement, garbage and a second start.
fn takeover(mut eve: Raw, cid: String) -> Attack {
    eve.listen("esaa/default/run/*/to_master");
    eve.listen("esaa/default/run/*/to_controller");
    eve.attack(move |eve| {
        let Ok(Event::Message(bytes)) = eve.events.recv_timeout(Duration::from_millis(200)) else {
            return false;
        };
        let Ok(Envelope { sealed, .. }) = Envelope::decode(&bytes) else {
            return false;
        };
        let run = sealed.run.clone();
        let to_master = protocol::to_master("default", &run);
        let to_controller = protocol::to_controller("default", &run);
        // A replay of the controller's message, to both sides.
        eve.put(&to_master, bytes.clone());
        eve.put(&to_controller, bytes.clone());
        // Injection: the next message's command, 1000 cN on every actuator, under her key.
        let command = Message::Command {
            v: VERSION,
            run: run.clone(),
            step: sealed.n,
            u: vec![1000.0; 10],
            active: vec![true; 10],
            y_hat: 0.0,
            y_ref: 0.0,
        };
        eve.put(&to_master, forged(&run, sealed.n + 1, &command));
        if sealed.n % 50 == 0 {
            // The messages that each killed a run before.
            eve.put(&to_master, b"\x00garbage".to_vec());
            eve.put(&to_controller, b"{not json".to_vec());
            let error = Message::Error {
                v: VERSION,
                run: run.clone(),
                step: None,
                code: protocol::ErrorCode::Other,
                message: "forged".into(),
            };
            eve.put(&to_master, forged(&run, sealed.n + 1, &error));
            // While the master waits for its plan (after `accepted`, n = 0): a forged `busy`
            // and a forged, plausible-looking `ready`, each of which once ended or stalled it.
            let busy = Message::Error {
                v: VERSION,
                run: run.clone(),
                step: None,
                code: protocol::ErrorCode::Busy,
                message: "busy".into(),
            };
            eve.put(&to_master, forged(&run, sealed.n + 1, &busy));
            if let Some(Reply::Sealed(ready)) =
                implausible_ready(eve.start_message(&cid, &run, &short(0), None)).pop()
            {
                eve.put(&to_master, forged(&run, sealed.n + 1, &ready));
            }
            let stop = Message::Stop {
                v: VERSION,
                run: run.clone(),
            };
            eve.put(&to_controller, forged(&run, sealed.n + 1, &stop));
            let measurement = Message::Measurement {
                v: VERSION,
                run: run.clone(),
                step: sealed.n,
                t: 0.0,
                y: 1e6,
            };
            eve.put(&to_controller, forged(&run, sealed.n, &measurement));
            let start = eve.start_message(&cid, &run, &short(0), None);
            eve.put(&protocol::controller_start("default", &cid), start.encode());
        }
        true
    })
}

/// Runs case 4 for 2 s through `endpoint` under [`takeover`] by a peer connected to `eve_at`:
/// equal to the in-process run, no forced force applied.
fn taken_over_run_is_untouched(endpoint: &str, eve_at: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut eve = Raw::connect(eve_at);
    let cid = eve.controller();
    let attack = takeover(eve, cid);
    let file = case(dir.path(), 4, 2.0, false);
    let d = equal_to_in_process(dir.path(), &file, endpoint, "attacked");
    // How many messages Eve got to attack depends on how fast her thread runs beside the run
    // (995 of 2 000 steps on a loaded CI machine); that she attacked at all is what matters.
    let forged = attack.end();
    assert!(forged > 100, "the attacker forged only {forged} commands");
    assert!(
        d <= 1e-9,
        "the attacked run differs from the in-process run by {d:e}"
    );
    let rows = trace(&dir.path().join("co-attacked"));
    assert!(
        rows.iter()
            .all(|r| r[5..15].iter().all(|u| u.abs() < 100.0)),
        "a forged force was applied"
    );
}

#[test]
fn forged_and_run_killing_messages_change_nothing() {
    let peer = Peer::start(&["--quiet"]);
    taken_over_run_is_untouched(&peer.endpoint, &peer.endpoint);
}

#[test]
fn a_takeover_through_a_router_changes_nothing() {
    let router = Logged::spawn(esaa().args(["router", "--listen", "tcp/127.0.0.1:0"]));
    let at = format!("tcp/127.0.0.1:{}", port(&router.endpoint("tcp")));
    let _controller = Reap(
        esaa()
            .args(["controller", "--quiet", "--connect", &at])
            .spawn()
            .unwrap(),
    );
    taken_over_run_is_untouched(&at, &at);
}

#[test]
fn a_flood_and_fuzzed_starts_get_no_reply_bounded_logs_and_the_controller_serves_on() {
    use rand::{Rng, SeedableRng};
    let dir = tempfile::tempdir().unwrap();
    let peer = Peer::start(&[]);
    let mut eve = Raw::connect(&peer.endpoint);
    let cid = eve.controller();
    eve.listen("esaa/**");
    let start_key = protocol::controller_start("default", &cid);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    // Huge messages, and the 1 MB run id that was echoed into replies and logs.
    let huge_id = format!(
        r#"{{"type":"start","v":3,"run":"{}"}}"#,
        "x".repeat(1 << 20)
    );
    for _ in 0..100 {
        eve.put(&start_key, huge_id.clone().into_bytes());
        eve.put(
            &protocol::v1::to_controller("default"),
            huge_id.clone().into_bytes(),
        );
    }
    // Arbitrary bytes, and valid starts with one field replaced by an arbitrary JSON value.
    let valid: serde_json::Value = serde_json::from_slice(
        &Message::Start {
            v: VERSION,
            run: "fuzz".into(),
            key: Ephemeral::new().public(),
            plant: PlantInfo {
                actuators: 10,
                dt: 1e-3,
                steps: 10,
                model: "m".into(),
            },
            scenario: Box::new(short(0)),
            lane: None,
        }
        .encode(),
    )
    .unwrap();
    let paths = [
        "/plant/actuators",
        "/plant/dt",
        "/plant/steps",
        "/scenario/duration",
        "/scenario/dt",
        "/scenario/plant/actuators",
        "/scenario/plant/noise_step",
        "/scenario/plant/m",
        "/scenario/plant/k1",
        "/scenario/name",
        "/scenario/reference/amplitude",
        "/scenario/selection/kstar",
        "/scenario/selection/active_time",
        "/scenario/controller/R",
    ];
    let mut fuzzed = 0;
    for i in 0..3000 {
        if i % 3 == 0 {
            let len = rng.random_range(0..300);
            eve.put(&start_key, (0..len).map(|_| rng.random::<u8>()).collect());
            continue;
        }
        let mut m = valid.clone();
        m["run"] = format!("fuzz{i}").into();
        let value: serde_json::Value = match rng.random_range(0..7) {
            0 => serde_json::json!(rng.random::<u64>()),
            1 => serde_json::json!(rng.random::<i64>()),
            2 => serde_json::json!(f64::from_bits(rng.random::<u64>()).to_string()),
            3 => serde_json::json!(rng.random::<f64>() * 10f64.powi(rng.random_range(-300..300))),
            4 => serde_json::json!("../".repeat(rng.random_range(1..100))),
            5 => serde_json::json!([1, 2, {"a": null}]),
            _ => serde_json::json!(null),
        };
        *m.pointer_mut(paths[rng.random_range(0..paths.len())])
            .unwrap() = value;
        eve.put(&start_key, serde_json::to_vec(&m).unwrap());
        fuzzed += 1;
    }
    // The honest run, meanwhile and after: served, equal to the in-process run.
    let file = case(dir.path(), 1, 1.0, false);
    let d = equal_to_in_process(dir.path(), &file, &peer.endpoint, "flood");
    assert!(d <= 1e-9);
    // Replies: none to a fuzzed start, whose master holds no token, nor to garbage.
    let mut replies = 0;
    while let Ok(e) = eve.events.recv_timeout(Duration::from_millis(500)) {
        if let Event::Message(bytes) = e {
            if let Ok(e) = Envelope::decode(&bytes) {
                assert!(
                    !e.sealed.run.starts_with("fuzz"),
                    "a fuzzed start was answered"
                );
                replies += 1;
            }
        }
    }
    assert!(replies > 0, "the honest run's answers were seen");
    assert!(fuzzed > 1000);
    let rss = peak_rss_of(peer.id());
    let log = peer.log();
    assert!(
        log.len() < 2 * fuzzed * 200,
        "the log grew to {} bytes",
        log.len()
    );
    assert!(
        !log.contains(&"x".repeat(100)),
        "the huge id was echoed into the log"
    );
    assert!(rss < 300.0, "controller peak memory {rss} MiB");
}

#[test]
fn a_version_1_master_gets_a_clear_refusal() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    raw.controller();
    raw.listen(&protocol::v1::to_master("default"));
    raw.put(
        &protocol::v1::to_controller("default"),
        br#"{"type":"start","v":1,"run":"old-master","plant":{},"scenario":{}}"#.to_vec(),
    );
    // In version 1's own form, which that master reads.
    let Ok(Event::Message(bytes)) = raw.events.recv_timeout(PATIENCE) else {
        panic!("no refusal");
    };
    let m: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(
        (&m["type"], &m["v"], &m["code"]),
        (&"error".into(), &1.into(), &"version".into())
    );
    assert!(
        m["message"]
            .as_str()
            .unwrap()
            .contains(&format!("protocol version {VERSION}")),
        "{m}"
    );
    // A version-2 master, likewise, in version 2's form on its run's key (refusals go out at
    // most once a second: it asks until one comes, as its retries would).
    let cid = raw.controller();
    // The first answer to `start` of `run` offered again every 300 ms, past late answers to
    // the starts of the runs `before`.
    let mut refusal = |run: &str, start: &[u8], before: &[&str]| {
        raw.listen(&protocol::to_master("default", run));
        let deadline = Instant::now() + PATIENCE;
        loop {
            assert!(Instant::now() < deadline, "no refusal for {run}");
            raw.put(&protocol::controller_start("default", &cid), start.to_vec());
            if let Ok(Event::Message(bytes)) = raw.events.recv_timeout(Duration::from_millis(300)) {
                let m = serde_json::from_slice::<serde_json::Value>(&bytes).unwrap();
                if !before.iter().any(|b| m["run"] == *b) {
                    return m;
                }
            }
        }
    };
    let answer = refusal(
        "v2run",
        br#"{"type":"start","v":2,"run":"v2run","plant":{},"scenario":{}}"#,
        &[],
    );
    assert_eq!(
        (&answer["v"], &answer["code"], &answer["run"]),
        (&2.into(), &"version".into(), &"v2run".into())
    );
    // A version-3 master reads a JSON message as the refusal of the version it names: this one.
    let answer = refusal(
        "v3run",
        br#"{"type":"start","v":3,"run":"v3run","key":"k","plant":{},"scenario":{}}"#,
        &["v2run"],
    );
    assert_eq!(
        (&answer["v"], &answer["code"], &answer["run"]),
        (&VERSION.into(), &"version".into(), &"v3run".into())
    );
}

/// Finding 9 of the run-security issue: a start that is valid JSON but not a valid scenario was
/// logged "malformed" and never answered. Now each is answered `bad_scenario` naming the field,
/// and a measurement that drives the forces beyond any finite value (finding 11) gets an error,
/// not `"u": [null, ...]`.
#[test]
fn every_start_is_answered_and_a_bad_one_names_its_field() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    /// A start's JSON spoiled one way.
    type Spoil = fn(&mut serde_json::Value);
    let cases: [(&str, Spoil, &str); 8] = [
        // Issue 34: an extra top-level field was accepted and planned, and a plant that runs
        // another number of steps was refused without naming `plant.steps`.
        ("extra", |m| m["padding"] = 1.into(), "padding"),
        ("count", |m| m["plant"]["steps"] = 9.into(), "plant.steps"),
        (
            "unknown",
            |m| m["scenario"]["plant"]["stiffness"] = 1.into(),
            "stiffness",
        ),
        (
            "type",
            |m| m["scenario"]["plant"]["k1"] = "stiff".into(),
            "scenario.plant.k1",
        ),
        (
            "enum",
            |m| m["scenario"]["selection"]["mode"] = "all".into(),
            "scenario.selection.mode",
        ),
        (
            "null",
            |m| m["scenario"]["reference"] = serde_json::Value::Null,
            "scenario.reference",
        ),
        (
            "integer",
            |m| m["plant"]["steps"] = 10.0.into(),
            "plant.steps",
        ),
        (
            "field",
            |m| m["scenario"]["x".repeat(60_000).as_str()] = 1.into(),
            "xxxx",
        ),
    ];
    for (run, spoil, field) in cases {
        raw.hold(run);
        let start = raw.start_message(&cid, run, &short(0), None);
        let mut json: serde_json::Value = serde_json::from_slice(&start.encode()).unwrap();
        spoil(&mut json);
        raw.put(
            &protocol::controller_start("default", &cid),
            serde_json::to_vec(&json).unwrap(),
        );
        let (code, message) = refusal(raw.next(PATIENCE).expect("an answer"));
        assert_eq!(code, protocol::ErrorCode::BadScenario, "{run}: {message}");
        assert!(message.contains(field), "{run}: {message}");
        assert!(message.len() < 400, "{run}: {} bytes", message.len());
    }
    assert!(matches!(
        raw.start(&cid, "ok", &short(0)),
        Message::Ready { .. }
    ));
    // A measurement whose time is not its step's is refused, and changes nothing.
    let late = Message::Measurement {
        v: VERSION,
        run: "ok".into(),
        step: 0,
        t: 5.0,
        y: 0.0,
    };
    raw.send(&late);
    let (code, message) = refusal(raw.next(PATIENCE).expect("an answer"));
    assert_eq!(code, protocol::ErrorCode::Other);
    assert!(message.contains("t = 5"), "{message}");
    // A sealed error ends the run at both ends (issue 34: the controller answered on).
    raw.measure("ok", 0);
    assert_eq!(
        raw.next(Duration::from_secs(2)),
        None,
        "the ended run answered"
    );
    assert!(matches!(
        raw.start(&cid, "ok2", &short(0)),
        Message::Ready { .. }
    ));
    // Every command finite (as long as the state stays finite), else an error: never a `null`.
    for step in 0..100 {
        let m = Message::Measurement {
            v: VERSION,
            run: "ok2".into(),
            step,
            t: step as f64 * 1e-3,
            y: 1e300,
        };
        raw.send(&m);
        match raw.next(PATIENCE).expect("an answer") {
            Message::Command { u, .. } => assert!(u.iter().all(|u| u.is_finite()), "{u:?}"),
            m => {
                let (code, message) = refusal(m);
                assert_eq!(code, protocol::ErrorCode::Other);
                assert!(message.contains("finite"), "{message}");
                return;
            }
        }
    }
}

/// Finding 5 of the run-security issue: with `controller.V = 0` and an undamped plant the
/// Kalman gains never converge, and the controller stored one per step (+375 B a step: 1.5 GB
/// and an abort under a 2.5 GB cap, taking a concurrent run down). Now the gains are bounded in
/// memory as in time: the start is refused with `budget`, the controller stays small and
/// serves the next run.
#[test]
fn gains_that_never_converge_are_refused_within_their_memory_bound() {
    let dir = tempfile::tempdir().unwrap();
    // 16 MiB of gains: refused after 50 000 steps of the recursion, in seconds.
    let peer = Peer::start(&["--plan-memory", "16"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    let mut s = paper_case(2);
    s.controller.v = 0.0;
    s.plant.c1 = 0.0;
    s.plant.c2 = 0.0;
    s.duration = 5000.0;
    s.dt = 1e-3;
    let (code, message) = refusal(raw.start(&cid, "bomb", &s));
    assert_eq!(code, protocol::ErrorCode::Budget, "{message}");
    assert!(message.contains("Kalman gains"), "{message}");
    let file = case(dir.path(), 1, 1.0, false);
    assert!(equal_to_in_process(dir.path(), &file, &peer.endpoint, "after") <= 1e-9);
    let rss = peak_rss_of(peer.id());
    // 16 MiB of gains at most, and the rest of a controller.
    assert!(rss < 200.0, "controller peak memory {rss} MiB");
}

/// Finding 8 of the run-security issue: over ~1 400 switching windows the `ready` exceeded the
/// 64 KiB message bound (case 4 for 8 000 s at dt 0.01: 76 154 bytes), both sides dropped it and
/// the run could never start. Now a long message goes in sealed fragments; the largest plan the
/// bounds allow is checked in esaa-wire's `the_largest_message_travels_in_fragments...` and in
/// `a_plan_of_the_most_windows_goes_in_fragments`.
#[test]
fn a_plan_too_long_for_one_message_reaches_the_master() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    let mut s = paper_case(3);
    // Windows of 0.4 s for 700 s: as many as case 4 has in 8 000 s, planned in seconds.
    s.duration = 700.0;
    s.selection.active_time = 0.6;
    s.selection.rest_time = 0.2;
    let Message::Ready { plan, .. } = raw.start(&cid, "long", &s) else {
        panic!("no plan: {:?}", raw.start(&cid, "long2", &s))
    };
    assert!(plan.sets.len() > 1400, "{} windows", plan.sets.len());
    let one = serde_json::to_vec(&plan).unwrap().len();
    assert!(one > protocol::MAX_MESSAGE, "{one} bytes");
    assert!(esaa_cosim::summary::plausible(&plan, &s).is_ok());
}

/// Finding 7 of the run-security issue: a fake controller that takes starts and never answers
/// stalled a master for 301 s while an honest controller was up. Now a controller answers a
/// start at once (`accepted`), and the master passes over one silent past `--answer-timeout`,
/// asking the next meanwhile.
#[test]
fn a_silent_controller_is_passed_over_for_an_honest_one() {
    // The honest one is asked while the silent one is still awaited (issue 34: hedged offers).
    honest_after_silent(1, &["--answer-timeout", "10"]);
}

/// A run of paper case 1 (1 s) whose master finds only `silent` silent controllers (tokens
/// held, starts taken, nothing answered), started with `extra`; once a start has reached one of
/// them, an honest controller comes up beside them. The run must equal the in-process run.
fn honest_after_silent(silent: usize, extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (started_tx, started) = mpsc::channel();
    let (done_tx, done) = mpsc::channel::<()>();
    // All on one session, alive until the test is done with them.
    let (fakes_at, fakes) = hand_written_controller("silent0", move |session, rx| {
        let (tx, more) = mpsc::channel();
        let held: Vec<_> = (1..silent)
            .map(|i| {
                let name = format!("silent{i}");
                let token = session
                    .liveliness()
                    .declare_token(protocol::controller_alive("default", &name))
                    .wait()
                    .unwrap();
                let key = protocol::controller_start("default", &name);
                (
                    token,
                    transport::subscribe(session, &key, tx.clone()).unwrap(),
                )
            })
            .collect();
        while matches!(done.try_recv(), Err(mpsc::TryRecvError::Empty)) {
            let got = rx.recv_timeout(Duration::from_millis(50)).ok();
            if let Some(Event::Message(_)) = got.or_else(|| more.try_recv().ok()) {
                let _ = started_tx.send(());
            }
        }
        drop(held);
    });
    let file = case(dir.path(), 1, 1.0, false);
    let out = dir.path().join("co");
    let run = master(&file, &fakes_at, &out, extra);
    started
        .recv_timeout(PATIENCE)
        .expect("a start reached a silent controller");
    let _honest = Reap(
        esaa()
            .args(["controller", "--quiet", "--connect", &fakes_at])
            .spawn()
            .unwrap(),
    );
    let o = run.wait_with_output().unwrap();
    check(&o);
    let inproc = in_process(dir.path(), &file, "in");
    assert!(max_difference(&trace(&inproc), &trace(&out)) <= 1e-9);
    done_tx.send(()).unwrap();
    fakes.join().unwrap();
}

/// Finding 6 of the run-security issue: one session declaring 12 000 run tokens puts the
/// controller at a full core inside zenoh's routing for about as many milliseconds (zenoh 1.10
/// handles each declaration in about 1 ms here, whoever declared it and whether or not anyone
/// watches it: a bare `esaa router` spent 7.2 s of CPU on the same flood), and a run stepping
/// meanwhile with the default 1 s command timeout fails. That cost is zenoh's, not bounded here
/// (docs/protocol.md, "Threat model"); what is ours: the controller neither dies nor grows, and
/// an honest run beside the flood, given a command timeout longer than the flood lasts, is
/// served and equals the in-process run.
#[test]
fn a_flood_of_run_tokens_delays_but_does_not_corrupt_an_honest_run() {
    let dir = tempfile::tempdir().unwrap();
    let peer = Peer::start(&[]);
    let mut eve = Raw::connect(&peer.endpoint);
    eve.controller();
    for i in 0..12_000 {
        let token = eve
            .session
            .liveliness()
            .declare_token(protocol::master_alive("default", &format!("flood{i}")))
            .wait()
            .unwrap();
        eve.tokens.push(token);
    }
    let file = case(dir.path(), 4, 2.0, false);
    let extra = ["--command-timeout", "120"];
    let d = equal_to_in_process_with(dir.path(), &file, &peer.endpoint, "flooded", &extra);
    assert!(d <= 1e-9);
    drop(eve);
    let rss = peak_rss_of(peer.id());
    assert!(rss < 300.0, "controller peak memory {rss} MiB");
}

/// Finding 10 of the run-security issue: every bad start was answered and logged with no rate
/// limit (10 000 lines and replies in seconds). Now refusals go out at most 50 a second, and the
/// log says so in bounded form.
#[test]
fn refusals_are_rate_limited() {
    let peer = Peer::start(&[]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    let mut bad = short(0);
    bad.plant.actuators = 1 << 40;
    let runs: Vec<String> = (0..400).map(|i| format!("bad{i}")).collect();
    for run in &runs {
        raw.hold(run);
    }
    let began = Instant::now();
    for run in &runs {
        let start = raw.start_message(&cid, run, &bad, None);
        raw.put(&protocol::controller_start("default", &cid), start.encode());
    }
    // One honest start after them is answered (possibly after the quota's second).
    let mut answered = 0;
    let mut honest = None;
    for attempt in 0.. {
        let run = format!("ok{attempt}");
        raw.hold(&run);
        let start = raw.start_message(&cid, &run, &short(0), None);
        raw.put(&protocol::controller_start("default", &cid), start.encode());
        while let Some(m) = raw.next(Duration::from_millis(500)) {
            match m {
                Message::Error { run, .. } if run.starts_with("bad") => answered += 1,
                // This attempt's or an earlier one's, answered late on a loaded machine.
                Message::Ready { run: r, .. } if r.starts_with("ok") => honest = Some(r),
                _ => {}
            }
        }
        if honest.is_some() || attempt > 20 {
            break;
        }
    }
    let elapsed = began.elapsed().as_secs_f64();
    assert!(honest.is_some(), "the honest start was not answered");
    assert!(answered > 0);
    assert!(
        (answered as f64) <= 50.0 * (elapsed + 1.0),
        "{answered} refusals in {elapsed:.1} s"
    );
    let log = peer.log();
    let refusals = log
        .lines()
        .filter(|l| l.contains("plant.actuators"))
        .count();
    assert!(
        refusals <= answered + 5,
        "{refusals} log lines for {answered} refusals"
    );
}

/// Issue 34, finding 2: a peer that sees a run's token and sends at once a start with that run
/// id and a key of its own had its start planned, and the master's own start ignored as "a
/// second start of active run": the master could open no answer and failed. A run is now its id
/// and its master's key: the second start, under another key, is answered and served on its own
/// (here: on its own keys though it asks for a lane), and each side opens only its own.
#[test]
fn a_start_that_takes_a_runs_id_first_does_not_take_its_place() {
    let peer = Peer::start(&["--quiet"]);
    let mut eve = Raw::connect(&peer.endpoint);
    let mut honest = Raw::connect(&peer.endpoint);
    let cid = eve.controller();
    honest.controllers(1);
    assert!(matches!(
        eve.start(&cid, "victim", &short(0)),
        Message::Ready { .. }
    ));
    // The master's own start of the same id, under its own key, asking for a lane.
    honest.hold("victim");
    let start = honest.start_message(&cid, "victim", &short(0), Some("L1"));
    honest.put(&protocol::controller_start("default", &cid), start.encode());
    let ready = loop {
        match honest.next(Duration::from_secs(20)) {
            Some(Message::Accepted { .. }) => continue,
            other => break other,
        }
    };
    let Some(Message::Ready { lane, .. }) = ready else {
        panic!("the master's start was not answered: {ready:?}");
    };
    assert_eq!(lane, None, "a second run of one id is never put on a lane");
    for step in 0..3 {
        honest.measure("victim", step);
        assert!(
            matches!(honest.next(PATIENCE), Some(Message::Command { step: s, .. }) if s == step),
            "step {step}"
        );
    }
    // Eve's run is hers alone, and answers her.
    eve.measure("victim", 0);
    assert!(matches!(
        eve.next(PATIENCE),
        Some(Message::Command { step: 0, .. })
    ));
}

/// Issue 34, findings on fragments: the `more` flag was outside the associated data (version 3),
/// so a copy of a master's sealed measurement re-marked `more` opened, was held as a fragment
/// (up to 64 MiB a run, for the idle timeout) and used up its counter: the genuine measurement
/// was then a replay and the run got no command. A master never sends fragments; the controller
/// now refuses one unopened, and the genuine measurement is answered.
#[test]
fn a_measurement_re_marked_as_a_fragment_is_dropped_and_the_genuine_one_answered() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    assert!(matches!(
        raw.start(&cid, "marked", &short(0)),
        Message::Ready { .. }
    ));
    let genuine = raw.seal(&Message::Measurement {
        v: VERSION,
        run: "marked".into(),
        step: 0,
        t: 0.0,
        y: 0.0,
    });
    let re_marked = protocol::Sealed {
        more: true,
        ..genuine.clone()
    };
    let key = protocol::to_controller("default", "marked");
    raw.put(&key, Envelope::from(re_marked).encode());
    raw.put(&key, Envelope::from(genuine).encode());
    assert!(matches!(
        raw.next(PATIENCE),
        Some(Message::Command { step: 0, .. })
    ));
}

/// Issue 34, finding 10: the master takes fragments until its plan is in, and in version 3 a
/// copy of the plan re-marked `more` (by someone on the path, ahead of the genuine frame) opened
/// there, was held as a fragment, and made the genuine plan a replay: the master waited out its
/// plan timeout. The flags are now authenticated: the re-marked copy does not open, and the
/// genuine plan is read (here refused as implausible, as it should be).
#[test]
fn a_plan_re_marked_as_a_fragment_on_its_way_is_still_read_by_the_master() {
    let (stderr, _dir) = master_against_fake(|m| {
        implausible_ready(m)
            .into_iter()
            .map(|r| match r {
                Reply::Sealed(m @ Message::Ready { .. }) => Reply::ReMarked(m),
                r => r,
            })
            .collect()
    });
    assert!(stderr.contains("implausible plan"), "{stderr}");
}

/// Issue 34, finding 4: a peer holding a few run tokens and sending light starts as fast as it
/// can spent the controller's 50-a-second refusal quota, and an honest master then got no
/// answer at all (passed over, "no answer"). `busy` now has its own quota, and each run id
/// hears at most one `busy` in 150 ms (a master offers again every 200 ms; repeats are dropped
/// unread), so a flood from few tokens cannot spend it: the honest master hears `busy` and
/// says so, with the controller's count of the starts it turned away.
#[test]
fn a_master_hears_busy_through_a_flood_of_starts() {
    // Capacity 2, not 1: a controller of capacity 1 does zenoh's I/O on one thread, where a
    // flood on any link delays every other (zenoh's cost, docs/protocol.md).
    let peer = Peer::start(&["--quiet", "--capacity", "2", "--idle-timeout", "600"]);
    let mut eve = Raw::connect(&peer.endpoint);
    let cid = eve.controller();
    // Eve's runs hold both places.
    for place in ["place0", "place1"] {
        assert!(matches!(
            eve.start(&cid, place, &short(0)),
            Message::Ready { .. }
        ));
    }
    // Ten times the refusal quota.
    let flood = eve.flood(&cid, (0..20).map(|i| format!("flood{i}")).collect());
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 1, 1.0, false);
    let o = master(
        &file,
        &peer.endpoint,
        &dir.path().join("co"),
        &["--controller-timeout", "8"],
    )
    .wait_with_output()
    .unwrap();
    let sent = flood.end();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("1 busy") && stderr.contains("turned away"),
        "{sent} flooding starts: {stderr}"
    );
}

/// Issue 34, finding 5: 2 x 10 000 starts of 60.9 KB with an unknown field, and no token, raised
/// the controller from 13 MB to 826 MB resident: its start channel held the whole backlog (14 ->
/// 59 MiB here). The starts waiting to be read are now bounded in bytes (what does not fit is
/// dropped, counted; 14 -> 20 MiB), and the controller serves an honest run after the flood.
#[test]
fn a_flood_of_large_starts_is_held_within_a_bounded_queue() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    let mut start: serde_json::Value =
        serde_json::from_slice(&raw.start_message(&cid, "flood", &short(0), None).encode())
            .unwrap();
    start["padding"] = serde_json::Value::String("x".repeat(60_000));
    let key = protocol::controller_start("default", &cid);
    let before = peak_rss_of(peer.id());
    let floods: Vec<_> = (0..2)
        .map(|f| {
            let (endpoint, key, mut start) = (peer.endpoint.clone(), key.clone(), start.clone());
            std::thread::spawn(move || {
                // Blocking on congestion: every start reaches the controller.
                let flood = transport::open(&Network {
                    connect: vec![endpoint],
                    ..Network::default()
                })
                .unwrap();
                for i in 0..10_000 {
                    start["run"] = serde_json::Value::String(format!("flood{f}x{i}"));
                    flood
                        .put(&key, serde_json::to_vec(&start).unwrap())
                        .congestion_control(zenoh::qos::CongestionControl::Block)
                        .wait()
                        .unwrap();
                }
            })
        })
        .collect();
    for f in floods {
        f.join().unwrap();
    }
    assert!(matches!(
        raw.start(&cid, "after", &short(0)),
        Message::Ready { .. }
    ));
    let peak = peak_rss_of(peer.id());
    eprintln!("peak resident memory {before:.0} MiB before the flood, {peak:.0} MiB after");
    // The queue holds at most 4 MiB; before it was bounded, the backlog took 45 MiB here (quiet
    // machine; 800 MB where the issue measured it).
    assert!(peak < before + 25.0, "{before:.0} MiB -> {peak:.0} MiB");
}

/// Issue 34, finding 8: each accepted start wrote its own log lines (planning, planned, the
/// master went away: 9 754 lines for 4 773 starts in 43 s, about 73 MB an hour). Per-run lines
/// now have a quota a second, like refusals, and what is held back is counted in one line a
/// second (150 starts at once: planned or `busy`, each with its lines).
#[test]
fn accepted_starts_do_not_make_the_log_grow_with_them() {
    let peer = Peer::start(&[]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    let began = Instant::now();
    // 150 light starts at once: each is planned or answered `busy`, and each writes its lines.
    let runs: Vec<String> = (0..150).map(|i| format!("light{i}")).collect();
    for run in &runs {
        raw.hold(run);
    }
    for run in &runs {
        let start = raw.start_message(&cid, run, &short(0), None);
        raw.put(&protocol::controller_start("default", &cid), start.encode());
    }
    let mut answered = std::collections::HashSet::new();
    while answered.len() < runs.len() {
        match raw.next(PATIENCE) {
            Some(Message::Ready { run, .. } | Message::Error { run, .. }) => {
                answered.insert(run);
            }
            Some(_) => {}
            None => panic!("{} of {} starts answered", answered.len(), runs.len()),
        }
    }
    // The masters go away: the planned runs end.
    raw.tokens.clear();
    peer.wait_for("not shown");
    let log = peer.log();
    let elapsed = began.elapsed().as_secs_f64();
    let run_lines = log.lines().filter(|l| l.contains("run light")).count();
    assert!(
        run_lines as f64 <= 20.0 * (elapsed + 1.0),
        "{run_lines} run lines for {} starts in {elapsed:.1} s",
        runs.len()
    );
}

/// Issue 34, finding 7: `--plan-memory` bounds each plan, not the controller: 16 Kalman-gain
/// bombs at once were all accepted and the controller rose toward 16 x the plan's budget. A
/// controller-wide `--memory` now admits each plan with a grant within what the runs leave: 16
/// bombs at once are each answered `busy` or refused `budget`, and the controller's peak stays
/// below its budget (it rose past 1 GB before: one bomb per place, 64 MiB of gains each).
#[test]
fn gain_bombs_at_once_stay_within_the_controllers_memory_budget() {
    let peer = Peer::start(&["--quiet", "--plan-memory", "64", "--memory", "200"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    let mut bomb = paper_case(2);
    bomb.controller.v = 0.0;
    bomb.plant.c1 = 0.0;
    bomb.plant.c2 = 0.0;
    bomb.duration = 5000.0;
    let runs: Vec<String> = (0..16).map(|i| format!("bomb{i}")).collect();
    for run in &runs {
        raw.hold(run);
    }
    for run in &runs {
        let start = raw.start_message(&cid, run, &bomb, None);
        raw.put(&protocol::controller_start("default", &cid), start.encode());
    }
    let (mut busy, mut budget) = (0, 0);
    while busy + budget < runs.len() {
        match raw.next(Duration::from_secs(120)) {
            Some(Message::Error {
                code: protocol::ErrorCode::Busy,
                ..
            }) => busy += 1,
            Some(Message::Error {
                code: protocol::ErrorCode::Budget,
                ..
            }) => budget += 1,
            Some(Message::Accepted { .. }) => {}
            other => panic!("{busy} busy, {budget} over budget, then {other:?}"),
        }
    }
    let rss = peak_rss_of(peer.id());
    eprintln!("{busy} busy, {budget} over budget, peak {rss:.0} MiB");
    assert!(rss < 200.0, "controller peak memory {rss:.0} MiB");
    assert!(
        budget >= 1 && busy >= 1,
        "{busy} busy, {budget} over budget"
    );
}

/// Issue 34, finding 3: six silent fake controllers before the honest one delayed a run by 31 s
/// (5 s each), and the offers never looked at the controller timeout. The search is now bounded
/// by the controller timeout, and offers are hedged: while none has accepted, the next
/// controller is asked every 250 ms. With an answer timeout longer than the whole search, the
/// honest controller that comes up after six silent ones still takes the run (before: no
/// controller, after the 20 s search spent on the first silent one).
#[test]
fn silent_controllers_cost_a_hedge_each_and_the_search_stays_within_its_timeout() {
    honest_after_silent(6, &["--answer-timeout", "30", "--controller-timeout", "20"]);
}
