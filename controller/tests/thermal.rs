//! The thermal mode keeps its rules on every step of a noisy run against the real plant: the
//! controller's predicted temperatures are the plant's, each period's weights are the law's
//! for them, every force stays within the limit the controller knows, and the array runs
//! cooler than with full actuation at the same R.
use esaa_controller::{plan, Controller, Design, Mode, Reference, Selection, TickError};
use esaa_model::{Lti, Params, Plant};

const H: f64 = 1e-3;
const STEPS: u64 = 10_000;

fn sinusoid() -> Reference {
    Reference::Sinusoid {
        amplitude: 1.0,
        frequency: 0.2,
    }
}

fn controller(mode: Mode, params: &Params) -> (Controller, Selection) {
    let lti = Lti::new(params);
    let selection = Selection {
        mode,
        ..Selection::default()
    };
    let design = Design::default();
    let p = plan(&lti, &sinusoid(), &design, &selection, STEPS as f64 * H).unwrap();
    let c = Controller::new(&p, &lti, &sinusoid(), &design, H, STEPS, params).unwrap();
    (c, selection)
}

/// Runs `mode` in lockstep with the plant, calling `each` after every step with the
/// controller, the plant and the step; the plant's peak temperature.
fn run(mode: Mode, params: &Params, mut each: impl FnMut(&Controller, &Plant, u64, &[f64])) -> f64 {
    let (mut c, _) = controller(mode, params);
    let mut plant = Plant::new(params.clone()).unwrap();
    let mut peak = f64::NEG_INFINITY;
    for k in 0..STEPS {
        let u = c.tick(k, plant.y()).unwrap().u.to_vec();
        plant.step(&u, H).unwrap();
        each(&c, &plant, k, &u);
        peak = plant.temperatures().iter().fold(peak, |m, &t| m.max(t));
    }
    peak
}

#[test]
fn the_thermal_mode_predicts_the_plants_temperatures_weighs_by_them_and_keeps_the_limit() {
    let params = Params {
        u_max: Some(0.6),
        ..Params::default()
    };
    let (_, selection) = controller(Mode::Thermal, &params);
    let every = (selection.reweight_period / H).round() as u64;
    let r = Design::default().r;
    let (mut limited, mut reweighed) = (0, 0);
    // The weights in use and those being solved, as the law gives them: the weights of one
    // period's end take effect at the next period's end.
    let (mut in_use, mut asked) = (vec![r; params.actuators], Vec::new());
    run(Mode::Thermal, &params, |c, plant, k, u| {
        let (predicted, weights) = c.thermal();
        // The prediction is the plant's own thermal model on the same forces: exact.
        assert_eq!(predicted, plant.temperatures(), "step {k}");
        assert!(u.iter().all(|v| v.abs() <= 0.6), "step {k}: {u:?}");
        limited += u.iter().filter(|v| v.abs() == 0.6).count();
        if (k + 1).is_multiple_of(every) {
            if !asked.is_empty() {
                reweighed += 1;
                in_use = std::mem::take(&mut asked);
            }
            let law: Vec<f64> = predicted
                .iter()
                .map(|t| selection.thermal_weight(r, *t))
                .collect();
            if law != in_use {
                asked = law;
            }
        }
        assert_eq!(weights, &in_use[..], "step {k}: the weights in use");
        assert_eq!(
            c.pending_weights(),
            &asked[..],
            "step {k}: the weights asked for"
        );
    });
    assert!(limited > 0, "the limit never bound: the test shows nothing");
    assert!(reweighed > 50, "the gains were re-solved {reweighed} times");
    // The hotter actuator weighs more: the law is increasing.
    assert!(selection.thermal_weight(r, 0.2) > selection.thermal_weight(r, 0.1));
    assert_eq!(selection.thermal_weight(r, -1.0), r);
    // Capped: at 1e6 R, and at the largest R a scenario may give.
    assert_eq!(selection.thermal_weight(r, 1e300), r * 1e6);
    assert_eq!(selection.thermal_weight(1e6, 1e300), 1e9);
    assert_eq!(selection.thermal_weight(1e9, 1e300), 1e9);
}

#[test]
fn a_thermal_controller_counts_what_its_re_solves_keep() {
    let params = Params::default();
    let (full, _) = controller(Mode::Full, &params);
    let (thermal, _) = controller(Mode::Thermal, &params);
    let lti = Lti::new(&params);
    let problem = esaa_controller::TrackingProblem::new(&lti, &sinusoid(), &Design::default());
    // The problem with its shifted inverses; the sampled model is the tick's, shared.
    let ns = lti.states();
    assert!(
        problem.held_bytes() > 2 * ns * ns * 8,
        "{}",
        problem.held_bytes()
    );
    assert_eq!(
        thermal.held_bytes(),
        full.held_bytes() + problem.held_bytes()
    );
}

#[test]
fn the_thermal_mode_runs_cooler_than_full_actuation() {
    let params = Params::default();
    let full = run(Mode::Full, &params, |_, _, _, _| {});
    let thermal = run(Mode::Thermal, &params, |_, _, _, _| {});
    assert!(
        thermal < 0.5 * full,
        "peak temperature {thermal} (thermal) against {full} (full)"
    );
}

#[test]
fn a_restored_thermal_controller_answers_as_the_original() {
    let params = Params::default();
    let (mut a, _) = controller(Mode::Thermal, &params);
    let y = |k: u64| (k as f64 * 1e-3).sin();
    for k in 0..3_050 {
        a.tick(k, y(k)).unwrap();
    }
    let state = a.tick_state();
    assert!(state.weights.iter().any(|w| *w > 0.01), "cold: {state:?}");
    assert!(!state.pending.is_empty(), "no gain being solved: {state:?}");
    let mut b = a.clone();
    let ahead: Vec<Vec<f64>> = (3_050..4_000)
        .map(|k| a.tick(k, y(k)).unwrap().u.to_vec())
        .collect();
    for k in 3_050..3_500 {
        b.tick(k, -y(k)).unwrap();
    }
    b.restore(&state).unwrap();
    let again: Vec<Vec<f64>> = (3_050..4_000)
        .map(|k| b.tick(k, y(k)).unwrap().u.to_vec())
        .collect();
    assert_eq!(ahead, again);
    // A full-actuation controller takes no thermal state, nor the thermal one a plain state.
    let (mut full, _) = controller(Mode::Full, &params);
    assert!(full.restore(&state).is_err());
}

#[test]
fn a_re_solve_not_done_within_its_period_of_real_time_fails_the_run_naming_the_step() {
    // A period of one step gives each re-solve 1 ms of real time; at n = 50 one takes about
    // 20 ms here, and no machine does it in 1.
    let params = Params {
        actuators: 50,
        ..Params::default()
    };
    let lti = Lti::new(&params);
    let selection = Selection {
        mode: Mode::Thermal,
        reweight_period: H,
        ..Selection::default()
    };
    let design = Design::default();
    let p = plan(&lti, &sinusoid(), &design, &selection, 10.0 * H).unwrap();
    let mut c = Controller::new(&p, &lti, &sinusoid(), &design, H, 10, &params).unwrap();
    c.tick(0, 1.0).unwrap();
    assert!(!c.pending_weights().is_empty(), "step 0 asked for no gain");
    let e = c.tick(1, 1.0).unwrap_err();
    let TickError::Reweight {
        step: 1, reason, ..
    } = &e
    else {
        panic!("{e:?}")
    };
    assert!(reason.contains("asked at step 0"), "{reason}");
    assert!(reason.contains("reweight_period"), "{reason}");
    // Fifty weights are shown by their range, not one by one.
    assert!(
        e.to_string().contains("R = [50 actuators, from 0.01"),
        "{e}"
    );
}
