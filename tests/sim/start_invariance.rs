//! The swimming velocity and the efficiency do not depend on how a run
//! started. A torque drive is a couple with no net force, so nothing pins
//! the filament's orientation: the start-up transient leaves the mean axis
//! wherever it leaves it (`axis_angle` differs between starts), yet the
//! velocity along that axis and the efficiency agree to 1e-4 relative
//! between a straight start, the linear theory's shape and a straight start
//! rotated by 30 degrees about the driven end (torque at 60 degrees, Sp 2
//! and 3). Under heave the drive's direction is fixed in the lab: a
//! rotated start is turned back towards the x axis as it swims, and the
//! periodic state, and so the velocity, is the same as from a straight
//! start.

use crate::common::scene;
use filament::sim::run::{rotated_start, run_from};
use filament::sim::{run, RunResult, Scene};
use serde_json::{json, Value};

fn spec(drive: Value, sp: f64, start: &str) -> Scene {
    scene(
        json!({"drive": drive, "sp": sp, "beads": 40, "steps_per_cycle": 200,
                 "tolerance": 1e-7, "cycles": 4000, "start": start}),
    )
}

/// (velocity, efficiency, axis_angle) from a straight, a linear and a
/// rotated straight start.
fn three_starts(drive: Value, sp: f64) -> [RunResult; 3] {
    let straight = spec(drive.clone(), sp, "straight");
    let rotated = rotated_start(&straight, 30f64.to_radians()).expect("rotated start");
    [
        run(&straight).expect("straight start"),
        run(&spec(drive, sp, "linear")).expect("linear start"),
        run_from(&straight, rotated, &|_| true)
            .expect("rotated start")
            .report,
    ]
}

fn report(label: &str, runs: &[RunResult; 3]) {
    for (name, r) in ["straight", "linear", "rotated 30 deg"].iter().zip(runs) {
        let c = &r.cycle_averages;
        eprintln!(
            "{label} {name}: velocity {:.8e}, efficiency {:.8e}, axis_angle {:.5} rad, velocity_x {:.6e}, cycles {}",
            c.velocity, c.efficiency, c.axis_angle, c.velocity_x, c.cycles_run
        );
        assert!(c.converged, "{label} {name}: did not settle: {c:?}");
    }
}

fn assert_agree(label: &str, runs: &[RunResult; 3]) {
    let base = &runs[0].cycle_averages;
    for r in &runs[1..] {
        let c = &r.cycle_averages;
        for (q, a, b) in [
            ("velocity", c.velocity, base.velocity),
            ("efficiency", c.efficiency, base.efficiency),
        ] {
            let d = (a / b - 1.0).abs();
            assert!(
                d < 1e-4,
                "{label}: {q} {a:.8e} vs {b:.8e} from a straight start: {d:.2e} apart (expected < 1e-4)"
            );
        }
    }
}

#[test]
fn torque_swimming_velocity_is_independent_of_the_start() {
    for sp in [2.0, 3.0] {
        let label = format!("torque 60 deg, Sp {sp}");
        let runs = three_starts(json!({"kind": "torque", "max_angle_deg": 60}), sp);
        report(&label, &runs);
        assert_agree(&label, &runs);
        let angles: Vec<f64> = runs.iter().map(|r| r.cycle_averages.axis_angle).collect();
        let spread = angles.iter().cloned().fold(f64::MIN, f64::max)
            - angles.iter().cloned().fold(f64::MAX, f64::min);
        assert!(
            spread > 0.05,
            "{label}: the axis angles {angles:?} should differ between starts (the test would prove nothing)"
        );
        // The lab-frame x velocity does depend on the start.
        let vx: Vec<f64> = runs.iter().map(|r| r.cycle_averages.velocity_x).collect();
        assert!(
            (vx[2] / vx[0] - 1.0).abs() > 1e-3,
            "{label}: velocity_x {vx:?} should differ between starts"
        );
    }
}

#[test]
fn heave_rotated_start_reaches_the_same_swimming_velocity() {
    let label = "heave 0.1, Sp 4";
    let runs = three_starts(json!({"kind": "heave", "amplitude": 0.1}), 4.0);
    report(label, &runs);
    assert_agree(label, &runs);
    let axis = runs[2].cycle_averages.axis_angle;
    assert!(
        axis.abs() < 0.01,
        "{label}: the rotated start's axis should turn back to x under heave: axis_angle {axis} rad"
    );
}
