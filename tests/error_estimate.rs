//! The error estimate is honest: on a matrix of 12 scenes (heave and
//! torque, Sp 1 to 30, amplitudes 0.01 to 0.5), the estimated error of the
//! velocity bounds the true error, measured against a reference run at 4x
//! finer dt and 2x more beads, in at least 11 of 12, and overestimates it by
//! no more than 10x in at least 10 of 12. A tolerance-driven spec with no
//! resolution fields meets its tolerance against a fine reference.

mod common;
use common::scene;
use filament::sim::estimate::Parallel;
use filament::sim::{run, solve};
use serde_json::{json, Value};

fn matrix() -> Vec<Value> {
    let heave = |sp: f64, a: f64| json!({"kind": "heave", "amplitude": a, "sp": sp});
    let torque = |sp: f64, b: f64| json!({"kind": "torque", "amplitude": b, "sp": sp});
    vec![
        heave(1.0, 0.1),
        heave(2.0, 0.01),
        heave(4.0, 0.1),
        heave(4.0, 0.5),
        heave(8.0, 0.01),
        heave(12.0, 0.25),
        heave(20.0, 0.1),
        heave(30.0, 0.05),
        torque(2.0, 0.5),
        torque(4.0, 2.0),
        torque(8.0, 4.0),
        torque(16.0, 5.0),
    ]
}

fn spec(d: &Value, beads: usize, steps: usize) -> Value {
    json!({"drive": {"kind": d["kind"], "amplitude": d["amplitude"]}, "sp": d["sp"],
           "beads": beads, "steps_per_cycle": steps, "tolerance": 1e-6, "cycles": 2000,
           "start": "linear"})
}

#[test]
fn estimated_velocity_error_bounds_the_true_error() {
    let mut bounded = 0;
    let mut tight = 0;
    let rows = matrix();
    for d in &rows {
        let sp = d["sp"].as_f64().unwrap_or_default();
        let beads = 30 + 2 * sp as usize;
        let est = solve(&scene(spec(d, beads, 100)), &|_| true, Parallel::Yes).expect("run");
        let reference = run(&scene(spec(d, 2 * (beads - 1) + 1, 400))).expect("reference");
        let e = est.error_estimate.expect("estimate").velocity;
        let truth = (est.run.cycle_averages.velocity - reference.cycle_averages.velocity).abs();
        let ratio = e / truth;
        eprintln!("{d}: beads {beads}: estimated {e:.3e}, true {truth:.3e}, ratio {ratio:.2}");
        bounded += usize::from(ratio >= 1.0);
        tight += usize::from((1.0..=10.0).contains(&ratio));
    }
    eprintln!("bounded {bounded}/12, within 10x {tight}/12");
    assert!(
        bounded >= 11,
        "estimate bounds the true error in only {bounded} of 12"
    );
    assert!(
        tight >= 10,
        "estimate within 10x of the true error in only {tight} of 12"
    );
}

#[test]
fn tolerance_without_resolution_meets_it() {
    let spec = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "tolerance": 1e-3});
    let e = solve(&scene(spec), &|_| true, Parallel::Yes).expect("run");
    let res = e
        .resolution
        .clone()
        .expect("resolution chosen by the solver");
    eprintln!(
        "chose beads {} steps {} in {} iterations, met {}, estimated {:.2e}/{:.2e}, {:.2} s",
        res.beads,
        res.steps_per_cycle,
        res.iterations,
        res.met,
        res.relative_error_velocity,
        res.relative_error_power,
        res.total_run_time_s
    );
    assert!(res.met, "{res:?}");
    // Reference: Richardson in beads (first order) from 2x and 4x the chosen
    // links, both at 4x the steps: finer than any run the estimate used.
    let fine = |b: usize| {
        run(&scene(
            json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": b,
            "steps_per_cycle": 4 * res.steps_per_cycle, "tolerance": 1e-8, "start": "linear"}),
        ))
        .expect("reference")
        .cycle_averages
    };
    let (a, b) = (fine(2 * (res.beads - 1) + 1), fine(4 * (res.beads - 1) + 1));
    let (v_ref, p_ref) = (2.0 * b.velocity - a.velocity, 2.0 * b.power - a.power);
    let c = &e.run.cycle_averages;
    let (ev, ep) = (
        (c.velocity / v_ref - 1.0).abs(),
        (c.power / p_ref - 1.0).abs(),
    );
    eprintln!("true relative error: velocity {ev:.2e}, power {ep:.2e}");
    assert!(
        ev < 1e-3 && ep < 1e-3,
        "true errors {ev:.2e}, {ep:.2e} above the tolerance 1e-3"
    );
}
