//! Conservation: with equal drags (drag ratio 1) the filament cannot swim
//! (the paper's appendix), so the simulated velocity is zero to round-off;
//! with the drags swapped (drag ratio 1 / 1.5) it swims the other way, with
//! the (gamma - 1) scaling of the linear theory at small amplitude. A
//! tolerance-driven run of equal drags is done at once.

use crate::common::{run_ok, scene};
use filament::sim::estimate::{solve, Parallel};
use filament::sim::observe::{unit_efficiency_velocity, STILL_VELOCITY};
use serde_json::{json, Value};

fn spec(drive: Value, gamma: f64) -> Value {
    json!({"drive": drive, "sp": 4.0, "drag_ratio": gamma, "beads": 40,
           "steps_per_cycle": 200, "tolerance": 1e-6, "cycles": 40})
}

#[test]
fn equal_drags_give_no_swimming_for_both_drives() {
    for drive in [
        json!({"kind": "heave", "amplitude": 0.1}),
        json!({"kind": "heave", "amplitude": 0.01}),
        json!({"kind": "torque", "amplitude": 2.0}),
    ] {
        let base = run_ok(spec(drive.clone(), 1.5)).cycle_averages.velocity;
        let eq = run_ok(spec(drive.clone(), 1.0)).cycle_averages;
        let ratio = eq.velocity.abs() / base.abs();
        eprintln!(
            "{drive}: velocity at drag ratio 1: {:.3e} (x {ratio:.2e} of the 1.5 value {base:.3e})",
            eq.velocity
        );
        assert!(
            ratio < 1e-4,
            "{drive}: |v(1)| = {:.3e} is not below 1e-4 |v(1.5)| = {:.3e}",
            eq.velocity.abs(),
            base.abs()
        );
        assert!(eq.power > 0.0);
    }
}

#[test]
fn swapped_drags_reverse_the_swimming_direction() {
    let drive = json!({"kind": "heave", "amplitude": 0.01});
    let fwd = run_ok(spec(drive.clone(), 1.5)).cycle_averages.velocity;
    let rev = run_ok(spec(drive, 1.0 / 1.5)).cycle_averages.velocity;
    // Linear theory: v proportional to (gamma - 1): 0.5 against -1/3.
    let expected = -1.0 / 3.0 / 0.5;
    eprintln!(
        "v(1.5) = {fwd:.4e}, v(1/1.5) = {rev:.4e}, ratio {:.4} (theory {expected:.4})",
        rev / fwd
    );
    assert!(fwd < 0.0 && rev > 0.0, "no reversal: {fwd} then {rev}");
    assert!(
        (rev / fwd / expected - 1.0).abs() < 0.05,
        "ratio {} vs {expected}",
        rev / fwd
    );
}

#[test]
fn equal_drags_meet_a_tolerance_at_once() {
    // Zero by symmetry, the velocity has no relative error to refine for:
    // the solver measures it against 1e-6 of the velocity scale
    // T sqrt(gamma <P>) instead (docs/numerics.md), and settles at once;
    // its ladder is round-off, which the estimate sets aside, so the power
    // is extrapolated and both drives meet the tolerance at their first
    // resolution (13 beads, 50 steps per cycle). Before, each resolution
    // ran all 400 cycles and the solver refined towards its limits.
    for drive in [
        json!({"kind": "heave", "amplitude": 0.1}),
        json!({"kind": "torque", "amplitude": 2.0}),
    ] {
        let spec = json!({"drive": drive, "sp": 4.0, "drag_ratio": 1.0, "tolerance": 1e-2});
        let e = solve(&scene(spec.clone()), &|_| true, Parallel::Yes).expect("run");
        let res = e.resolution.as_ref().expect("a tolerance-driven run");
        let c = &e.run.cycle_averages;
        eprintln!(
            "{drive}: velocity {:.2e}, {} iterations, {} cycles, {:.2} s",
            c.velocity, res.iterations, c.cycles_run, res.total_run_time_s
        );
        assert!(
            res.met && res.iterations == 1,
            "{spec}: met {} after {} iterations ({:?})",
            res.met,
            res.iterations,
            res.reason
        );
        assert!(c.converged && c.cycles_run < 40, "{spec}: {c:?}");
        let scale = STILL_VELOCITY
            * unit_efficiency_velocity(c.power, 1.0, 2.0 * std::f64::consts::PI / 4f64.powi(4));
        assert!(
            c.velocity.abs() < scale,
            "{spec}: |v| = {:.2e} above the no-swimming floor {scale:.2e}",
            c.velocity.abs()
        );
    }
}
