//! A controller restored to a tick state answers exactly as the one it was taken from (the
//! controller FMU's FMU states), and a state that does not fit is refused with nothing changed.
use esaa_controller::{plan, Controller, Design, Reference, Selection};
use esaa_model::{Lti, Params};

#[test]
fn a_restored_controller_answers_as_the_original_and_a_foreign_state_is_refused() {
    let lti = Lti::new(&Params::default());
    let reference = Reference::Sinusoid {
        amplitude: 1.0,
        frequency: 0.2,
    };
    let (design, selection) = (Design::default(), Selection::default());
    let p = plan(&lti, &reference, &design, &selection, 12.0).unwrap();
    let mut a = Controller::new(
        &p,
        &lti,
        &reference,
        &design,
        1e-3,
        12_000,
        &Params::default(),
    )
    .unwrap();
    let y = |k: u64| (k as f64 * 1e-3).sin();
    // Past a switching boundary (every 5 s) before the state is taken.
    for k in 0..6_000 {
        a.tick(k, y(k)).unwrap();
    }
    let state = a.tick_state();
    let mut b = a.clone();
    let ahead: Vec<Vec<f64>> = (6_000..9_000)
        .map(|k| a.tick(k, y(k)).unwrap().u.to_vec())
        .collect();
    // b goes elsewhere, then back to the state.
    for k in 6_000..6_500 {
        b.tick(k, -y(k)).unwrap();
    }
    b.restore(&state).unwrap();
    let again: Vec<Vec<f64>> = (6_000..9_000)
        .map(|k| b.tick(k, y(k)).unwrap().u.to_vec())
        .collect();
    assert_eq!(ahead, again);

    let before = b.tick_state();
    let mut wrong = state.clone();
    wrong.zhat.pop();
    assert!(b.restore(&wrong).is_err());
    let mut wrong = state.clone();
    wrong.segment = 0; // not the segment of step 6000
    assert!(b.restore(&wrong).is_err());
    let mut wrong = state.clone();
    wrong.r[0] = f64::NAN;
    assert!(b.restore(&wrong).is_err());
    assert_eq!(b.tick_state(), before);
}
