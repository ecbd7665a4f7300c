//! The error estimate is honest. On a matrix of scenes (heave and torque,
//! Sp 1 to 30, amplitudes 0.01 to 0.6, torque by angle at 60 degrees), the
//! estimated error of the reported velocity (the extrapolated value unless
//! the estimate says why not) bounds its true error, measured against the
//! extrapolated value of a run with 4x the links and 4x the steps, and
//! overstates it no more than 10x, with the paper's model and with the
//! trapezoid one. A tolerance-driven spec with no resolution fields meets
//! its tolerance against a fine reference.

use crate::common::scene;
use filament::sim::estimate::Parallel;
use filament::sim::model::default_steps_per_cycle;
use filament::sim::{run, solve};
use serde_json::{json, Value};

fn heave(sp: f64, a: f64) -> Value {
    json!({"drive": {"kind": "heave", "amplitude": a}, "sp": sp})
}
fn torque(sp: f64, b: f64) -> Value {
    json!({"drive": {"kind": "torque", "amplitude": b}, "sp": sp})
}
fn torque_angle(sp: f64, deg: f64) -> Value {
    json!({"drive": {"kind": "torque", "max_angle_deg": deg}, "sp": sp})
}

/// The discretisation a matrix runs, and how far its estimate may overstate.
#[derive(Clone, Copy)]
struct Model {
    name: &'static str,
    most_overstated: f64,
}

const PAPER: Model = Model {
    name: "paper",
    most_overstated: 10.0,
};
const TRAPEZOID: Model = Model {
    name: "trapezoid",
    most_overstated: 10.0,
};

fn at(d: &Value, beads: usize, steps: usize, tolerance: f64) -> Value {
    let mut s = d.clone();
    s["beads"] = json!(beads);
    s["steps_per_cycle"] = json!(steps);
    s["tolerance"] = json!(tolerance);
    s["cycles"] = json!(3000);
    s["start"] = json!("linear");
    s
}

/// Runs each scene at 30 + 2 Sp beads and 100 steps per cycle (half the
/// default at Sp < 2, where fewer steps leave BDF2's asymptotic range) and checks
/// that its estimated velocity error is between 1x and the model's
/// `most_overstated` times the true error against a run with 4x the links
/// and 4x the steps (its own reported, extrapolated value).
fn check_scenes(model: Model, scenes: &[Value]) {
    let mut failures = Vec::new();
    for d in scenes {
        let mut d = d.clone();
        d["discretisation"] = json!(model.name);
        let d = &d;
        let sp = d["sp"].as_f64().unwrap_or_default();
        let beads = 30 + 2 * sp as usize;
        let steps = (default_steps_per_cycle(sp) / 2).max(100);
        let e = solve(&scene(at(d, beads, steps, 1e-5)), &|_| true, Parallel::Yes).expect("run");
        let fine = at(d, 4 * (beads - 1) + 1, 4 * steps, 1e-6);
        let r = solve(&scene(fine), &|_| true, Parallel::Yes).expect("reference");
        let est = e.error_estimate.expect("estimate");
        let ref_est = r.error_estimate.expect("reference estimate");
        let v = e.run.cycle_averages.velocity;
        let truth = (v - r.run.cycle_averages.velocity).abs();
        let ratio = est.velocity / truth;
        eprintln!(
            "{d}: {beads} beads: reported {:?} ({}), orders n {:?} dt {:?}: estimated {:.3e}, true {:.3e} (the reference's own estimate {:.1e}), ratio {ratio:.2}",
            est.reported,
            est.reason.as_deref().unwrap_or("-"),
            est.order_beads,
            est.order_steps,
            est.velocity / v.abs(),
            truth / v.abs(),
            ref_est.velocity / v.abs(),
        );
        if !(1.0..=model.most_overstated).contains(&ratio) {
            failures.push(format!("{d}: ratio {ratio:.2}"));
        }
    }
    assert!(
        failures.is_empty(),
        "estimate not within 1x to {}x of the true error: {failures:#?}",
        model.most_overstated
    );
}

#[test]
fn small_and_moderate_amplitudes() {
    check_scenes(
        PAPER,
        &[
            heave(1.0, 0.1),
            heave(2.0, 0.01),
            heave(4.0, 0.1),
            heave(8.0, 0.01),
            torque(2.0, 0.5),
            torque(8.0, 4.0),
        ],
    );
}

#[test]
fn high_sperm_numbers() {
    check_scenes(
        PAPER,
        &[heave(20.0, 0.1), heave(30.0, 0.05), torque(16.0, 5.0)],
    );
}

#[test]
fn large_heave_amplitudes_at_sp4() {
    check_scenes(PAPER, &[heave(4.0, 0.4), heave(4.0, 0.5), heave(4.0, 0.6)]);
}

#[test]
fn torque_by_angle_at_60_degrees() {
    check_scenes(
        PAPER,
        &[
            torque_angle(2.0, 60.0),
            torque_angle(3.0, 60.0),
            torque_angle(4.0, 60.0),
        ],
    );
}

#[test]
fn large_heave_amplitude_at_high_sp() {
    check_scenes(
        PAPER,
        &[heave(12.0, 0.25), heave(16.0, 0.25), heave(20.0, 0.25)],
    );
}

#[test]
fn trapezoid_model_across_the_matrix() {
    check_scenes(
        TRAPEZOID,
        &[
            heave(2.0, 0.01),
            heave(4.0, 0.1),
            heave(4.0, 0.5),
            heave(20.0, 0.1),
            heave(20.0, 0.25),
            torque(8.0, 4.0),
            torque_angle(3.0, 60.0),
        ],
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
    // Reference: Richardson in beads (the chosen discretisation's order)
    // from 2x and 4x the chosen links, both at 4x the steps: finer than any
    // run the estimate used.
    let model = e.run.spec.discretisation.expect("discretisation as run");
    let fine = |b: usize| {
        run(&scene(
            json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": b,
            "discretisation": model,
            "steps_per_cycle": 4 * res.steps_per_cycle, "tolerance": 1e-8, "start": "linear"}),
        ))
        .expect("reference")
        .cycle_averages
    };
    let (a, b) = (fine(2 * (res.beads - 1) + 1), fine(4 * (res.beads - 1) + 1));
    let k = 2f64.powf(model.order()) - 1.0;
    let extrapolate = |coarse: f64, finer: f64| finer + (finer - coarse) / k;
    let (v_ref, p_ref) = (
        extrapolate(a.velocity, b.velocity),
        extrapolate(a.power, b.power),
    );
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
