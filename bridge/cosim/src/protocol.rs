//! The wire protocol between a co-simulation master and the controller peer: one schema, in
//! serde, versioned, with the run id and the step index in every message of a run. Documented
//! for other implementations (the Python master) in docs/protocol.md.
//!
//! Two key expressions per namespace carry JSON messages: the master publishes on
//! [`to_controller`], the controller on [`to_master`]. Each side also holds a liveliness token
//! ([`controller_token`], [`master_token`]) so the other notices at once when it goes away.

use crate::Scenario;
use serde::{Deserialize, Serialize};

/// Bumped on any change a peer of the previous version would misread.
pub const VERSION: u32 = 1;

pub fn to_controller(namespace: &str) -> String {
    format!("esaa/{namespace}/to_controller")
}

pub fn to_master(namespace: &str) -> String {
    format!("esaa/{namespace}/to_master")
}

pub fn controller_token(namespace: &str) -> String {
    format!("esaa/{namespace}/alive/controller")
}

pub fn master_token(namespace: &str, run: &str) -> String {
    format!("esaa/{namespace}/alive/master/{run}")
}

/// Every master's token in the namespace, for the controller's liveliness watch.
pub fn master_tokens(namespace: &str) -> String {
    format!("esaa/{namespace}/alive/master/**")
}

/// What the master tells the controller about the plant it runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantInfo {
    /// Number of force inputs.
    pub actuators: usize,
    /// Communication step, s.
    pub dt: f64,
    /// Steps the run will take.
    pub steps: u64,
    /// Model name from the FMU's description (information only).
    pub model: String,
}

/// A window of the switching schedule, 1-based actuators.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Window {
    pub t_on: f64,
    pub t_off: f64,
    pub set: Vec<usize>,
}

/// Phase 1's result: its own K* (which a pinned scenario overrides) and the greedy steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phase1 {
    pub kstar: usize,
    pub steps: Vec<Phase1Step>,
}

/// Phase 1's greedy step k: its set (1-based), performance J*(G) and total J_k = J*(G) + beta k.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phase1Step {
    pub k: usize,
    pub set: Vec<usize>,
    pub performance: f64,
    /// Read as `jstar` too, the name version 1 peers before this change sent.
    #[serde(alias = "jstar")]
    pub total: f64,
}

/// What a plan decided, as the controller reports it in `ready` and metrics.json holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanSummary {
    /// The K* the run uses.
    pub kstar: usize,
    pub kstar_pinned: bool,
    pub phase1: Phase1,
    pub sets: Vec<Window>,
    /// Time spent before the first tick (Phase 1, Phase 2, gains, Kalman gains), s.
    pub plan_time_s: f64,
}

impl From<&esaa_controller::selection::Phase1> for Phase1 {
    fn from(p: &esaa_controller::selection::Phase1) -> Self {
        Self {
            kstar: p.kstar,
            steps: p
                .steps
                .iter()
                .map(|s| Phase1Step {
                    k: s.k,
                    set: one_based(&s.set),
                    performance: s.performance,
                    total: s.total,
                })
                .collect(),
        }
    }
}

/// The switching schedule of a plan as the protocol and metrics.json give it: 1-based sets,
/// windows cut at the end of the run.
pub fn windows(plan: &esaa_controller::Plan, duration: f64) -> Vec<Window> {
    plan.schedule
        .windows
        .iter()
        .map(|w| Window {
            t_on: w.t_on,
            t_off: w.t_off.min(duration),
            set: one_based(&w.set),
        })
        .collect()
}

/// 0-based actuator indices as users read them.
pub fn one_based(set: &[usize]) -> Vec<usize> {
    set.iter().map(|i| i + 1).collect()
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Message {
    /// Master -> controller: begin a run. The scenario's plant section is the controller's
    /// model of the plant; `plant` describes the plant actually simulated.
    Start {
        v: u32,
        run: String,
        plant: PlantInfo,
        scenario: Box<Scenario>,
    },
    /// Controller -> master: planned and ready for step 0.
    Ready {
        v: u32,
        run: String,
        #[serde(flatten)]
        plan: PlanSummary,
    },
    /// Master -> controller: the measurement of step k at t = t0 + k dt.
    Measurement {
        v: u32,
        run: String,
        step: u64,
        t: f64,
        y: f64,
    },
    /// Controller -> master: the forces for step k, the active set, the estimate and reference.
    Command {
        v: u32,
        run: String,
        step: u64,
        u: Vec<f64>,
        active: Vec<bool>,
        y_hat: f64,
        y_ref: f64,
    },
    /// Master -> controller: the run is over (finished or abandoned).
    Stop { v: u32, run: String },
    /// Either way: the run cannot go on; `step` when it concerns one.
    Error {
        v: u32,
        run: String,
        step: Option<u64>,
        message: String,
    },
}

impl Message {
    pub fn run(&self) -> &str {
        match self {
            Message::Start { run, .. }
            | Message::Ready { run, .. }
            | Message::Measurement { run, .. }
            | Message::Command { run, .. }
            | Message::Stop { run, .. }
            | Message::Error { run, .. } => run,
        }
    }

    pub fn version(&self) -> u32 {
        match self {
            Message::Start { v, .. }
            | Message::Ready { v, .. }
            | Message::Measurement { v, .. }
            | Message::Command { v, .. }
            | Message::Stop { v, .. }
            | Message::Error { v, .. } => *v,
        }
    }

    pub fn encode(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("messages are plain data")
    }

    /// Parses and checks the version; the error says what was wrong with the payload.
    pub fn decode(bytes: &[u8]) -> Result<Self, String> {
        let m: Message = serde_json::from_slice(bytes).map_err(|e| {
            let head = String::from_utf8_lossy(&bytes[..bytes.len().min(80)]).into_owned();
            format!("malformed message ({e}): {head:?}")
        })?;
        if m.version() != VERSION {
            return Err(format!(
                "protocol version {} received, this peer speaks version {VERSION}",
                m.version()
            ));
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip_and_bad_payloads_are_described() {
        let m = Message::Command {
            v: VERSION,
            run: "r1".into(),
            step: 7,
            u: vec![0.5, -0.25],
            active: vec![true, false],
            y_hat: 0.1,
            y_ref: 0.2,
        };
        let bytes = m.encode();
        assert_eq!(
            String::from_utf8(bytes.clone()).unwrap(),
            r#"{"type":"command","v":1,"run":"r1","step":7,"u":[0.5,-0.25],"active":[true,false],"y_hat":0.1,"y_ref":0.2}"#
        );
        assert_eq!(Message::decode(&bytes).unwrap(), m);
        assert!(Message::decode(b"\xff\x00garbage")
            .unwrap_err()
            .starts_with("malformed message"));
        let old = br#"{"type":"stop","v":0,"run":"r1"}"#;
        assert_eq!(
            Message::decode(old).unwrap_err(),
            "protocol version 0 received, this peer speaks version 1"
        );
    }
}
