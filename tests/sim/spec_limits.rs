//! Limits a spec meets before any work: a waveform bounded in size, and a
//! run that could not start (the paper's step above its stability bound)
//! refused as the spec is read, naming steps_per_cycle and the bound.

use filament::sim::Scene;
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
fn a_run_that_cannot_start_is_refused_by_its_spec() {
    let spec = json!({"drive": {"kind": "heave", "amplitude": 0.5}, "sp": 4.0, "beads": 40,
                      "integrator": "paper", "steps_per_cycle": 4});
    let e = Scene::from_json(&spec.to_string()).expect_err("a step above the bound");
    assert_eq!(e.field, "steps_per_cycle", "{e}");
    assert!(
        e.message.contains("stability bound") && e.message.contains("use at least"),
        "{e}"
    );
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
