//! Lanes, the master's end (docs/protocol.md, "Lanes"): the runs a master has on one controller
//! send their measurements together and get their commands back together, one message each way
//! per round instead of one per run. On a small machine every message costs thread wake-ups
//! (zenoh's tx and rx tasks on both sides, then the run's thread), and those, not the numbers,
//! are most of a lockstep step; a lane shares them among its runs.
//!
//! A round goes out when every run on the lane has put its measurement in, or as soon as one
//! run has waited [`LINGER`]: a slow plant delays the others by that much a step and fails
//! none. Each run still checks its own command exactly as on its own keys
//! ([`crate::remote`]); a lane only carries them.

use crate::transport::Event;
use crate::LinkError;
use esaa_wire::{self as protocol, Batch, Sealed, VERSION};
use std::collections::HashMap;
use std::sync::{mpsc, Arc, Mutex, MutexGuard};
use std::time::Duration;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::{Session, Wait};

/// How long a run's measurement waits for the rest of its lane before it goes out anyway.
pub const LINGER: Duration = Duration::from_millis(1);

/// Most runs on one lane: their commands (n = 10: ~400 bytes each) stay far below
/// [`protocol::MAX_MESSAGE`], which the controller keeps to by splitting a reply.
pub const MAX_LANE: usize = 64;

/// The lanes of one session, by controller; a lane lives while a run holds a seat on it.
pub struct Lanes {
    session: Session,
    ns: String,
    open: Arc<Mutex<HashMap<String, Vec<Arc<Lane>>>>>,
}

struct Lane {
    id: String,
    publisher: Publisher<'static>,
    state: Arc<Mutex<State>>,
    _subscriber: Subscriber<()>,
}

#[derive(Default)]
struct State {
    /// Runs holding a seat: starting (their controller has not planned them yet) or members.
    seats: usize,
    /// Runs stepping on the lane, and where their commands go.
    members: HashMap<String, mpsc::Sender<Event>>,
    /// This round's measurements.
    pending: Vec<Sealed>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Lanes {
    pub fn new(session: &Session, ns: &str) -> Self {
        Self {
            session: session.clone(),
            ns: ns.into(),
            open: Arc::default(),
        }
    }

    /// A seat for `run` on a lane to controller `cid` with fewer than `size` seats taken,
    /// opened if none has room.
    pub fn seat(&self, cid: &str, run: &str, size: usize) -> Result<Seat, LinkError> {
        let size = size.clamp(1, MAX_LANE);
        let mut open = lock(&self.open);
        let lanes = open.entry(cid.to_owned()).or_default();
        let lane = match lanes.iter().find(|l| lock(&l.state).seats < size) {
            Some(l) => l.clone(),
            None => {
                let lane = Arc::new(Lane::open(&self.session, &self.ns, cid)?);
                lanes.push(lane.clone());
                lane
            }
        };
        lock(&lane.state).seats += 1;
        Ok(Seat {
            lane,
            cid: cid.to_owned(),
            run: run.to_owned(),
            open: self.open.clone(),
        })
    }
}

impl Lane {
    fn open(session: &Session, ns: &str, cid: &str) -> Result<Self, LinkError> {
        // As unguessable as a run id: nobody can publish on a lane before seeing it.
        let id = format!("{:032x}", rand::random::<u128>());
        let state: Arc<Mutex<State>> = Arc::default();
        let publisher = crate::transport::lockstep_publisher(
            session,
            protocol::lane_to_controller(ns, cid, &id),
        )?;
        let subscriber = {
            let (state, id) = (state.clone(), id.clone());
            let key = protocol::lane_to_master(ns, cid, &id);
            let deliver = move |_: &str, bytes: &[u8]| {
                // Anything else is ignored here; each run checks its own command.
                let Ok(Batch::Commands { lane, items, .. }) = Batch::decode(bytes) else {
                    return;
                };
                if lane != id {
                    return;
                }
                let state = lock(&state);
                for item in items {
                    if let Some(tx) = state.members.get(&item.run) {
                        let _ = tx.send(Event::Sealed(item));
                    }
                }
            };
            crate::transport::on_messages(session, &key, deliver, |_, _| {})?
        };
        Ok(Self {
            id,
            publisher,
            state,
            _subscriber: subscriber,
        })
    }

    fn send(&self, items: Vec<Sealed>) -> Result<(), LinkError> {
        if items.is_empty() {
            return Ok(());
        }
        let batch = Batch::Measurements {
            v: VERSION,
            lane: self.id.clone(),
            items,
        };
        self.publisher
            .put(batch.encode())
            .wait()
            .map_err(|e| LinkError::zenoh("publish", e))
    }
}

/// The round, if it is complete: every member's measurement in.
fn complete(state: &mut State) -> Vec<Sealed> {
    if !state.pending.is_empty() && state.pending.len() >= state.members.len() {
        std::mem::take(&mut state.pending)
    } else {
        Vec::new()
    }
}

/// One run's place on a lane; leaving it (drop) lets the lane's next round go without it.
pub struct Seat {
    lane: Arc<Lane>,
    cid: String,
    run: String,
    open: Arc<Mutex<HashMap<String, Vec<Arc<Lane>>>>>,
}

impl Seat {
    /// The lane's id, for the run's `start`.
    pub fn lane(&self) -> &str {
        &self.lane.id
    }

    /// The run is planned and steps on the lane from now on: its commands go to `tx`.
    pub fn join(&self, tx: mpsc::Sender<Event>) {
        lock(&self.lane.state).members.insert(self.run.clone(), tx);
    }

    /// Puts this run's sealed measurement into the round, which goes out if it is now complete.
    pub fn submit(&self, m: Sealed) -> Result<(), LinkError> {
        let round = {
            let mut state = lock(&self.lane.state);
            state.pending.push(m);
            complete(&mut state)
        };
        self.lane.send(round)
    }

    /// Sends the round now if this run's measurement still waits in it.
    pub fn hurry(&self) -> Result<(), LinkError> {
        let round = {
            let mut state = lock(&self.lane.state);
            if state.pending.iter().any(|m| m.run == self.run) {
                std::mem::take(&mut state.pending)
            } else {
                Vec::new()
            }
        };
        self.lane.send(round)
    }
}

impl Drop for Seat {
    fn drop(&mut self) {
        let mut open = lock(&self.open);
        let round = {
            let mut state = lock(&self.lane.state);
            state.seats -= 1;
            state.members.remove(&self.run);
            state.pending.retain(|m| m.run != self.run);
            complete(&mut state)
        };
        if lock(&self.lane.state).seats == 0 {
            if let Some(lanes) = open.get_mut(&self.cid) {
                lanes.retain(|l| !Arc::ptr_eq(l, &self.lane));
                if lanes.is_empty() {
                    open.remove(&self.cid);
                }
            }
        }
        drop(open);
        let _ = self.lane.send(round);
    }
}
