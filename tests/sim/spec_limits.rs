//! Limits a spec meets before any work: a waveform bounded in size, and a
//! run that cannot start (the paper's step above its stability bound)
//! failing with that cause even when an error estimate was asked for.

use filament::sim::estimate::Parallel;
use filament::sim::{solve, Scene, SimError};
use serde_json::json;

#[test]
fn waveform_size_is_bounded() {
    let spec = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 2000,
                      "steps_per_cycle": 1000, "outputs": {"waveform": {"snapshots": 1000}}});
    let e = Scene::from_json(&spec.to_string()).expect_err("too large");
    assert_eq!(e.field, "outputs.waveform.snapshots", "{e}");
    let ok = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 100,
                    "steps_per_cycle": 1000, "outputs": {"waveform": {"snapshots": 1000}}});
    assert!(Scene::from_json(&ok.to_string()).is_ok());
}

#[test]
fn a_run_that_cannot_start_fails_with_its_cause() {
    let spec = json!({"drive": {"kind": "heave", "amplitude": 0.5}, "sp": 4.0, "beads": 40,
                      "integrator": "paper", "steps_per_cycle": 4});
    let scene = Scene::from_json(&spec.to_string()).expect("valid spec");
    for parallel in [Parallel::Yes, Parallel::No] {
        match solve(&scene, &|_| true, parallel) {
            Err(SimError::StepAboveBound { dt, bound, .. }) => assert!(dt > bound),
            other => panic!(
                "expected step_above_bound, got {:?}",
                other.map(|_| "a result")
            ),
        }
    }
}

#[test]
fn discretisation_defaults_to_the_integrators_and_the_paper_integrator_refuses_trapezoid() {
    let scene = |extra: serde_json::Value| {
        let mut s = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0});
        for (k, v) in extra.as_object().expect("object") {
            s[k] = v.clone();
        }
        Scene::from_json(&s.to_string())
    };
    use filament::sim::model::Discretisation;
    let implicit = scene(json!({})).expect("valid");
    assert_eq!(implicit.discretisation(), Discretisation::Trapezoid);
    assert_eq!(
        implicit.to_input().discretisation,
        Some(Discretisation::Trapezoid)
    );
    let paper = scene(json!({"integrator": "paper"})).expect("valid");
    assert_eq!(paper.discretisation(), Discretisation::Paper);
    let e = scene(json!({"integrator": "paper", "discretisation": "trapezoid"}))
        .expect_err("the paper integrator runs the paper's model only");
    assert_eq!(e.field, "discretisation", "{e}");
    let e = scene(json!({"discretisation": "simpson"})).expect_err("unknown variant");
    assert_eq!(e.field, "discretisation", "{e}");
}
