//! Answering measurements, from zenoh's own thread: a run's measurement on its own keys or a
//! lane's batch, each checked, ticked and answered with its command.

use crate::quiet::{Ignored, Warm};
use esaa_controller::Controller;
use esaa_link::transport;
use esaa_link::LinkError;
use esaa_wire::{self as protocol, bounded, Batch, ErrorCode, Message, VERSION};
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
    /// The command message, reused step after step.
    pub(crate) reply: Message,
    pub(crate) publisher: Publisher<'static>,
    /// Say when the first command goes out (verbose): the run is then under way.
    pub(crate) announce: bool,
}

/// Ticks the run for the measurement `(step, nonce, y)` into its command message `st.reply`:
/// the one path from a measurement to its command, on a run's own keys and on lanes. Err with
/// a reason: not the step awaited, ignored; without: the tick refused it, and the run's master
/// has been told.
pub(crate) fn advance(
    id: &str,
    st: &mut Stepping,
    step: u64,
    nonce: u64,
    y: f64,
) -> Result<(), Option<String>> {
    if step != st.next {
        return Err(Some(format!(
            "measurement for step {step}, expected {}",
            st.next
        )));
    }
    let c = match st.controller.tick(step, y) {
        Ok(c) => c,
        Err(e) => {
            let error = Message::Error {
                v: VERSION,
                run: id.into(),
                step: Some(step),
                code: ErrorCode::Other,
                message: e.to_string(),
            };
            let _ = st.publisher.put(error.encode()).wait();
            return Err(None);
        }
    };
    if let Message::Command {
        step: s,
        nonce: n,
        u,
        active,
        y_hat,
        y_ref,
        ..
    } = &mut st.reply
    {
        *s = step;
        *n = nonce;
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
        log::info!("run {id}: stepping");
    }
    Ok(())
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
    let (step, nonce, y) = match Message::decode(bytes) {
        Ok(Message::Measurement {
            run: r,
            step,
            nonce,
            y,
            ..
        }) if r == id => (step, nonce, y),
        Ok(Message::Stop { .. }) => return, // advisory: the token ends the run
        Ok(other) => return ignore(format!("a {} message", other.kind())),
        Err(e) => return ignore(e.to_string()),
    };
    let mut st = run.lock().unwrap_or_else(|p| p.into_inner());
    match advance(id, &mut st, step, nonce, y) {
        Ok(()) => {
            if let Err(e) = st.publisher.put(st.reply.encode()).wait() {
                log::warn!("run {id}: publish failed: {e}");
            }
            // Only answers keep the core awake: ignored messages cost no spinning.
            warm.touch();
        }
        Err(Some(why)) => {
            drop(st);
            ignore(why)
        }
        Err(None) => {}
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
pub(crate) fn commands_within(lane: &str, items: Vec<protocol::Commanded>, out: &mut Vec<Vec<u8>>) {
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
        match advance(&m.run, &mut st, m.step, m.nonce, m.y) {
            Ok(()) => {
                if let Message::Command {
                    u,
                    active,
                    y_hat,
                    y_ref,
                    ..
                } = &st.reply
                {
                    answers.push(protocol::Commanded {
                        run: m.run,
                        step: m.step,
                        nonce: m.nonce,
                        u: u.clone(),
                        active: active.clone(),
                        y_hat: *y_hat,
                        y_ref: *y_ref,
                    });
                }
            }
            Err(Some(why)) => ignore(format!("run {}: {why}", m.run)),
            Err(None) => {}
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
        let item = |i: usize| protocol::Commanded {
            run: format!("run{i:028}"),
            step: u64::MAX,
            nonce: (1 << 53) - 1,
            u: vec![-1.234_567_890_123_456_7e-300; 200],
            active: vec![false; 200],
            y_hat: f64::MIN_POSITIVE,
            y_ref: -f64::MAX,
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
