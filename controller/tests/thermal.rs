//! The thermal mode keeps its rules on every step of a noisy run against the real plant: the
//! controller's predicted temperatures are the plant's, each period's weights are the law's
//! for them, every force stays within the limit the controller knows, and the array runs
//! cooler than with full actuation at the same R.
use esaa_controller::{plan, Controller, Design, Mode, Reference, Selection};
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
    let mut last = vec![r; params.actuators];
    run(Mode::Thermal, &params, |c, plant, k, u| {
        let (predicted, weights) = c.thermal();
        // The prediction is the plant's own thermal model on the same forces: exact.
        assert_eq!(predicted, plant.temperatures(), "step {k}");
        assert!(u.iter().all(|v| v.abs() <= 0.6), "step {k}: {u:?}");
        limited += u.iter().filter(|v| v.abs() == 0.6).count();
        if (k + 1).is_multiple_of(every) {
            let law: Vec<f64> = predicted
                .iter()
                .map(|t| selection.thermal_weight(r, *t))
                .collect();
            assert_eq!(weights, &law[..], "step {k}");
            reweighed += usize::from(weights != &last[..]);
            last = weights.to_vec();
        } else {
            assert_eq!(
                weights,
                &last[..],
                "step {k}: the weights changed between periods"
            );
        }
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
fn the_thermal_mode_is_refused_beyond_its_array_size_naming_the_field() {
    let selection = Selection {
        mode: Mode::Thermal,
        ..Selection::default()
    };
    assert!(selection.validate(50).is_ok());
    let e = selection.validate(51).unwrap_err();
    assert_eq!(e.field, "mode");
    assert!(e.reason.contains("at most 50"), "{e}");
}
