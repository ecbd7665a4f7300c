//! Torque drive (a couple on the first two beads, zero net force): at small
//! amplitude the velocity and power agree with the linear theory; given a
//! maximum end angle, the solver finds the torque amplitude B whose
//! periodic end-angle amplitude matches it.

use crate::common::{accurate_beads, rel, run_ok};
use filament::sim::theory::{linear_theory, DriveKind};
use serde_json::json;

#[test]
fn small_torque_matches_linear_theory() {
    for sp in [2.0, 4.0, 8.0] {
        // B chosen for a 1 degree end angle: well inside the linear regime.
        let b = filament::sim::theory::torque_for_angle(sp, 1.0).expect("theory");
        let th = linear_theory(DriveKind::Torque, sp, b, 1.5).expect("theory");
        let r = run_ok(
            json!({"drive": {"kind": "torque", "amplitude": b}, "sp": sp,
            "beads": accurate_beads(sp), "tolerance": 1e-5, "start": "linear"}),
        );
        let c = &r.cycle_averages;
        let (ev, ep) = (rel(c.velocity, th.velocity), rel(c.power, th.power));
        let ea = rel(r.drive.max_angle_deg, 1.0);
        eprintln!(
            "Sp {sp}: B {b:.4}: velocity {ev:+.4}, power {ep:+.4}, end angle {ea:+.4} vs theory"
        );
        assert!(
            ev.abs() < 0.02,
            "Sp {sp}: velocity {} vs theory {}",
            c.velocity,
            th.velocity
        );
        assert!(
            ep.abs() < 0.02,
            "Sp {sp}: power {} vs theory {}",
            c.power,
            th.power
        );
        assert!(
            ea.abs() < 0.02,
            "Sp {sp}: end angle {} vs 1 degree",
            r.drive.max_angle_deg
        );
    }
}

#[test]
fn max_angle_is_met_by_the_torque_found() {
    let r = run_ok(
        json!({"drive": {"kind": "torque", "max_angle_deg": 60.0}, "sp": 4.0,
        "beads": 60, "steps_per_cycle": 200, "tolerance": 1e-4}),
    );
    let d = &r.drive;
    eprintln!(
        "B = {:.5} after {:?} corrections: end angle {:.5} deg, velocity {:.5e}, efficiency {:.4e}",
        d.amplitude,
        d.angle_iterations,
        d.max_angle_deg,
        r.cycle_averages.velocity,
        r.cycle_averages.efficiency
    );
    assert_eq!(d.angle_matched, Some(true));
    assert!(r.cycle_averages.converged);
    assert!(
        (d.max_angle_deg - 60.0).abs() < 60.0 * 1e-4 * 1.01,
        "angle {} vs 60",
        d.max_angle_deg
    );
    assert!(r.cycle_averages.velocity < 0.0 && r.cycle_averages.efficiency > 0.0);
    // At 60 degrees the linear theory's B is off: the answer is not the first guess.
    let b0 = filament::sim::theory::torque_for_angle(4.0, 60.0).expect("theory");
    assert!(
        rel(d.amplitude, b0).abs() > 1e-3,
        "B {} equals the linear guess {b0}",
        d.amplitude
    );
}
