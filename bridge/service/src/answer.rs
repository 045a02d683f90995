//! Answering measurements, from zenoh's own thread: a run's sealed measurement on its own keys
//! or in a lane's batch, opened under the run's key, checked, ticked and answered with its
//! sealed command.

use crate::quiet::{run_line, Ignored, Warm};
use esaa_controller::Controller;
use esaa_link::transport;
use esaa_link::LinkError;
use esaa_wire::{
    self as protocol, bounded, Batch, Envelope, ErrorCode, Message, RunKey, Sealed, VERSION,
};
use log::Level;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::{Session, Wait};

/// A run being stepped, shared by the main loop and its subscriber's callback.
pub(crate) struct Stepping {
    pub(crate) controller: Controller,
    pub(crate) next: u64,
    pub(crate) steps: u64,
    pub(crate) last_activity: Instant,
    /// Its master said the run is over (a `stop` that opened under the run's key: only its
    /// master can send one); the service ends it at its next turn.
    pub(crate) stopped: bool,
    /// The error this controller sent, which ends the run at both ends: nothing more of the
    /// run is answered, and the service ends it at its next turn.
    pub(crate) failed: Option<String>,
    /// The command message, reused step after step.
    pub(crate) reply: Message,
    /// The run's key: opens its measurements, seals its answers.
    pub(crate) key: RunKey,
    /// The run's communication step, s: a measurement's `t` must be its step's time.
    pub(crate) dt: f64,
    pub(crate) publisher: Publisher<'static>,
    /// Say when the first command goes out (verbose): the run is then under way.
    pub(crate) announce: bool,
}

impl Stepping {
    /// Seals `m` for the run's master (a step's message: one fragment).
    pub(crate) fn seal(&mut self, m: &Message) -> Sealed {
        self.key.seal_one(&m.encode())
    }

    /// Tells the master why its message cannot be answered (it came under the run's key:
    /// the master's own, so it is told, not ignored).
    fn refuse(&mut self, id: &str, step: Option<u64>, message: String) -> Sealed {
        let sealed = self.seal(&Message::Error {
            v: VERSION,
            run: id.into(),
            step,
            code: ErrorCode::Other,
            message: message.clone(),
        });
        self.failed = Some(message);
        sealed
    }
}

/// Opens `sealed` under the run's key and ticks it into its command, sealed: the one path from a
/// measurement to its command, on a run's own keys and on lanes. Ok(None): nothing to answer
/// (a stop); Err with a reason: not the run's (does not open), ignored.
pub(crate) fn advance(
    id: &str,
    st: &mut Stepping,
    sealed: &Sealed,
) -> Result<Option<Sealed>, String> {
    if st.failed.is_some() {
        return Err("a message of a run ended by its error".into());
    }
    // A master never sends fragments: one is refused unopened, never held (it could hold
    // 64 MiB per run for the idle timeout) and uses up no counter.
    let plain = st.key.open_whole(sealed).map_err(|e| e.to_string())?;
    let (step, t, y) = match Message::decode(&plain) {
        Ok(Message::Measurement {
            run, step, t, y, ..
        }) if run == id => (step, t, y),
        Ok(Message::Stop { run, .. }) if run == id => {
            st.stopped = true;
            return Ok(None);
        }
        Ok(other) => {
            let why = format!("a {} is not a message a master sends", other.kind());
            return Ok(Some(st.refuse(id, None, why)));
        }
        Err(e) => return Ok(Some(st.refuse(id, None, format!("malformed: {e}")))),
    };
    if step != st.next {
        let why = format!("measurement for step {step}, expected {}", st.next);
        return Ok(Some(st.refuse(id, Some(step), why)));
    }
    let expected = step as f64 * st.dt;
    if !(t.is_finite() && (t - expected).abs() <= 0.5 * st.dt) {
        let why = format!("measurement {step} at t = {t} s, expected {expected} s");
        return Ok(Some(st.refuse(id, Some(step), why)));
    }
    let c = match st.controller.tick(step, y) {
        Ok(c) if c.u.iter().all(|u| u.is_finite()) && c.y_hat.is_finite() => c,
        Ok(_) => {
            let why = format!("the measurement y = {y} drives the forces beyond any finite value");
            return Ok(Some(st.refuse(id, Some(step), why)));
        }
        Err(e) => return Ok(Some(st.refuse(id, Some(step), e.to_string()))),
    };
    if let Message::Command {
        step: s,
        u,
        active,
        y_hat,
        y_ref,
        ..
    } = &mut st.reply
    {
        *s = step;
        u.clear();
        u.extend_from_slice(c.u);
        active.clear();
        active.extend_from_slice(c.active);
        *y_hat = c.y_hat;
        *y_ref = c.y_ref;
    }
    st.next += 1;
    st.last_activity = Instant::now();
    if step == 0 && st.announce {
        run_line(Level::Info, || format!("run {id}: stepping"));
    }
    let reply = st.reply.encode();
    Ok(Some(st.key.seal_one(&reply)))
}

/// Answers the next measurement of `run` (called on zenoh's thread); anything else is ignored.
pub(crate) fn on_message(
    id: &str,
    run: &Mutex<Stepping>,
    bytes: &[u8],
    ignored: &Mutex<Ignored>,
    warm: &Warm,
) {
    let ignore = |why: String| {
        ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(|| format!("run {id}: {why}"))
    };
    let sealed = match Envelope::decode(bytes) {
        Ok(e) => e.sealed,
        Err(e) => return ignore(e.to_string()),
    };
    let mut st = run.lock().unwrap_or_else(|p| p.into_inner());
    match advance(id, &mut st, &sealed) {
        Ok(Some(answer)) => {
            if let Err(e) = st.publisher.put(Envelope::from(answer).encode()).wait() {
                run_line(Level::Warn, || format!("run {id}: publish failed: {e}"));
            }
            // Only answers keep the core awake: ignored messages cost no spinning.
            warm.touch();
        }
        Ok(None) => {}
        Err(why) => {
            drop(st);
            ignore(why)
        }
    }
}

/// A subscriber on `key` handing each message (with its key) to `take`; one over
/// [`protocol::MAX_MESSAGE`] is counted as ignored before it is copied.
pub(crate) fn bounded_subscriber(
    session: &Session,
    key: &str,
    ignored: &Arc<Mutex<Ignored>>,
    take: impl Fn(&str, &[u8]) + Send + Sync + 'static,
) -> Result<Subscriber<()>, LinkError> {
    let ignored = ignored.clone();
    transport::on_messages(session, key, take, move |key, n| {
        ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(|| format!("{}: a message of {n} bytes", bounded(key)))
    })
}

/// The runs served on lanes and each lane's publisher, shared by the main loop (which adds and
/// ends runs) and the lanes' one subscriber (which steps them). Bounded by the capacity: a lane
/// exists here only while a run served on it does.
#[derive(Default)]
pub(crate) struct Lanes {
    /// run -> (its lane, its state).
    pub(crate) runs: HashMap<String, (String, Arc<Mutex<Stepping>>)>,
    /// lane -> (its publisher, runs on it).
    pub(crate) publishers: HashMap<String, (Publisher<'static>, usize)>,
}

impl Lanes {
    pub(crate) fn remove(&mut self, run: &str) {
        let Some((lane, _)) = self.runs.remove(run) else {
            return;
        };
        if let Some((_, count)) = self.publishers.get_mut(&lane) {
            *count -= 1;
            if *count == 0 {
                self.publishers.remove(&lane);
            }
        }
    }
}

/// Commands of one lane as messages of at most [`protocol::MAX_MESSAGE`] bytes: halved until
/// they fit (a master decides how many runs share a lane; no item comes near the bound).
pub(crate) fn commands_within(lane: &str, items: Vec<Sealed>, out: &mut Vec<Vec<u8>>) {
    let batch = Batch::Commands {
        v: VERSION,
        lane: lane.into(),
        items,
    };
    let bytes = batch.encode();
    let Batch::Commands { mut items, .. } = batch else {
        unreachable!("built above")
    };
    if bytes.len() <= protocol::MAX_MESSAGE || items.len() < 2 {
        out.push(bytes);
        return;
    }
    let rest = items.split_off(items.len() / 2);
    commands_within(lane, items, out);
    commands_within(lane, rest, out);
}

/// Answers a lane's measurements (on zenoh's thread) with one message of commands: each item
/// is taken as the run's own measurement would be, if the run is served on this lane.
pub(crate) fn on_lane(
    key: &str,
    bytes: &[u8],
    lanes: &Mutex<Lanes>,
    ignored: &Mutex<Ignored>,
    warm: &Warm,
) {
    let ignore = |why: String| {
        ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(|| why)
    };
    let (lane, items) = match Batch::decode(bytes) {
        Ok(Batch::Measurements { lane, items, .. }) if protocol::lane_of(key) == Some(&lane) => {
            (lane, items)
        }
        Ok(_) => return ignore(format!("lane {}: not its measurements", bounded(key))),
        Err(e) => return ignore(format!("lane: {e}")),
    };
    let lanes = lanes.lock().unwrap_or_else(|p| p.into_inner());
    let Some((publisher, _)) = lanes.publishers.get(&lane) else {
        return ignore(format!("lane {lane}: no run of it is served"));
    };
    let mut answers = Vec::with_capacity(items.len());
    for m in items {
        let Some((_, run)) = lanes.runs.get(&m.run).filter(|(l, _)| *l == lane) else {
            ignore(format!("lane {lane}: run {} is not served on it", m.run));
            continue;
        };
        let mut st = run.lock().unwrap_or_else(|p| p.into_inner());
        match advance(&m.run, &mut st, &m) {
            Ok(Some(answer)) => answers.push(answer),
            Ok(None) => {}
            Err(why) => ignore(format!("run {}: {why}", m.run)),
        }
    }
    if answers.is_empty() {
        return;
    }
    let mut messages = Vec::new();
    commands_within(&lane, answers, &mut messages);
    for bytes in messages {
        if let Err(e) = publisher.put(bytes).wait() {
            log::warn!("lane {lane}: publish failed: {e}");
        }
    }
    warm.touch();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lane_reply_too_large_for_one_message_goes_in_several() {
        // A command of 200 actuators sealed is about 8 KB.
        let item = |i: usize| Sealed {
            run: format!("run{i:028}"),
            n: u64::MAX,
            more: false,
            sealed: vec![0xA5; 6000],
        };
        let items: Vec<_> = (0..100).map(item).collect();
        let mut out = Vec::new();
        commands_within("l", items.clone(), &mut out);
        assert!(out.len() > 1);
        let mut back = Vec::new();
        for bytes in &out {
            assert!(bytes.len() <= protocol::MAX_MESSAGE, "{}", bytes.len());
            let Ok(Batch::Commands { items, .. }) = Batch::decode(bytes) else {
                panic!("a lane's commands")
            };
            back.extend(items);
        }
        assert_eq!(back, items);
    }
}
