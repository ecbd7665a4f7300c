//! Physical units: a spec in lab units (length, bending rigidity,
//! frequency, viscosity and radius) runs the same scene as the Sp and drag
//! ratio it implies, and its result adds dimensional values consistent
//! with the dimensionless ones.

use crate::common::scene;
use filament::sim::estimate::Parallel;
use filament::sim::{solve, Scene};
use serde_json::json;

fn lab() -> serde_json::Value {
    json!({"length_um": 10.0, "bending_rigidity_pn_um2": 0.066, "frequency_hz": 2.0,
           "viscosity_mpa_s": 1.0, "radius_nm": 12.0})
}

#[test]
fn physical_spec_matches_its_dimensionless_twin() {
    let drive = json!({"kind": "heave", "amplitude": 0.1});
    let phys = solve(
        &scene(json!({"drive": drive, "physical": lab(), "beads": 40, "steps_per_cycle": 100})),
        &|_| true,
        Parallel::Yes,
    )
    .expect("run");
    let report = phys.physical.clone().expect("physical block");
    // The same scene in dimensionless form.
    let twin = solve(
        &scene(
            json!({"drive": drive, "sp": report.sp, "drag_ratio": report.drag_ratio,
                      "beads": 40, "steps_per_cycle": 100}),
        ),
        &|_| true,
        Parallel::Yes,
    )
    .expect("run");
    let (a, b) = (&phys.run.cycle_averages, &twin.run.cycle_averages);
    assert_eq!(a.velocity, b.velocity, "same scene, same answer");
    eprintln!(
        "Sp {:.4}, drag ratio {:.4}: {:.4} um/s, {:.3e} pW",
        report.sp, report.drag_ratio, report.velocity_um_s, report.power_pw
    );
    assert!(
        (report.velocity_um_s - a.velocity * 10.0 * 2.0).abs() < 1e-12,
        "{report:?}"
    );
    assert!(report.power_pw > 0.0 && report.drag_ratio > 1.0 && report.drag_ratio < 2.0);
    // The spec is echoed in lab units, without the derived sp.
    assert!(phys.run.spec.sp.is_none() && phys.run.spec.physical.is_some());
}

#[test]
fn physical_spec_rejects_conflicts_by_name() {
    let drive = json!({"kind": "heave", "amplitude": 0.1});
    let cases = [
        (json!({"drive": drive, "physical": lab(), "sp": 4.0}), "sp"),
        (
            json!({"drive": drive, "physical": lab(), "drag_ratio": 1.5}),
            "drag_ratio",
        ),
        (json!({"drive": drive}), "sp"),
        (
            json!({"drive": drive, "physical": {"length_um": 10.0, "bending_rigidity_pn_um2": 0.066, "frequency_hz": 2.0}}),
            "physical",
        ),
        (
            json!({"drive": drive, "physical": {"length_um": -1.0, "bending_rigidity_pn_um2": 0.066, "frequency_hz": 2.0, "viscosity_mpa_s": 1.0, "radius_nm": 5.0}}),
            "physical.length_um",
        ),
        (
            json!({"drive": drive, "physical": {"length_um": 10.0, "bending_rigidity_pn_um2": 0.066, "frequency_hz": 2.0, "viscosity_mpa_s": 1.0, "radius_nm": 5.0, "color": 1}}),
            "physical.color",
        ),
    ];
    for (spec, field) in cases {
        let e = Scene::from_json(&spec.to_string()).expect_err("invalid");
        assert_eq!(e.field, field, "{spec}: {e}");
    }
}
