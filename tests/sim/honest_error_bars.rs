//! The error estimate is the size of the error: tolerance-driven runs, with
//! only a tolerance given, report an estimated error of the reported
//! velocity, power and efficiency that is at least their true error and at
//! most ten times it, held to independent values, never to the estimate's
//! own companions: runs with 4x the links and 4x the steps, the exact
//! linear theory at small amplitude, and the zero of equal drags. A torque
//! given by angle counts what is left of the angle's mismatch.

use crate::common::{heave_theory, scene};
use filament::sim::estimate::{Observables, Parallel};
use filament::sim::{solve, Estimated};
use serde_json::{json, Value};

fn solved(spec: &Value) -> Estimated {
    solve(&scene(spec.clone()), &|_| true, Parallel::Yes).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

/// The estimated errors of the reported values.
fn estimated(e: &Estimated) -> Observables {
    e.error_estimate.as_ref().expect("an estimate").total()
}

fn reported(e: &Estimated) -> Observables {
    let c = &e.run.cycle_averages;
    Observables {
        velocity: c.velocity,
        power: c.power,
        efficiency: c.efficiency,
    }
}

/// The three quantities' (name, estimated, true) errors.
fn errors(est: Observables, truth: Observables) -> [(&'static str, f64, f64); 3] {
    [
        ("velocity", est.velocity, truth.velocity),
        ("power", est.power, truth.power),
        ("efficiency", est.efficiency, truth.efficiency),
    ]
}

/// Checks 1 <= estimated / true <= 10 for each quantity, collecting the
/// failures with both errors in the message.
fn check(label: &str, est: Observables, truth: Observables, failures: &mut Vec<String>) {
    for (q, e, t) in errors(est, truth) {
        let ratio = e / t;
        eprintln!("{label} {q}: estimated {e:.3e}, true {t:.3e}, ratio {ratio:.2}");
        if !(1.0..=10.0).contains(&ratio) {
            failures.push(format!(
                "{label} {q}: estimated {e:.3e}, true {t:.3e} (ratio {ratio:.2})"
            ));
        }
    }
}

/// The reference for a solved run: the same scene at 4x its links and 4x
/// its steps, its own extrapolated values, whose estimated error is added
/// to the true error of the solved run (it is 1 % of it or less here).
fn refined(spec: &Value, e: &Estimated) -> (Observables, Observables) {
    let res = e.resolution.as_ref().expect("a solver's resolution");
    let mut fine = spec.clone();
    fine["beads"] = json!(4 * (res.beads - 1) + 1);
    fine["steps_per_cycle"] = json!(4 * res.steps_per_cycle);
    fine["tolerance"] = json!(1e-8);
    fine["cycles"] = json!(4000);
    let r = solved(&fine);
    (reported(&r), estimated(&r))
}

#[test]
fn tolerance_runs_are_bounded_within_10x_by_4x_refined_runs() {
    let scenes = [
        json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0}),
        json!({"drive": {"kind": "heave", "amplitude": 0.5}, "sp": 4.0}),
        json!({"drive": {"kind": "heave", "amplitude": 0.25}, "sp": 12.0}),
        json!({"drive": {"kind": "torque", "max_angle_deg": 60.0}, "sp": 3.0}),
        json!({"drive": {"kind": "torque", "amplitude": 2.0}, "sp": 6.0, "drag_ratio": 2.0}),
    ];
    let mut failures = Vec::new();
    for base in scenes {
        for tol in [1e-2, 1e-3] {
            let mut spec = base.clone();
            spec["tolerance"] = json!(tol);
            let e = solved(&spec);
            let (reference, ref_error) = refined(&spec, &e);
            let truth = reported(&e).zip(reference, |a, b| (a - b).abs());
            let truth = truth.zip(ref_error, |t, r| t + r);
            check(&format!("{spec}"), estimated(&e), truth, &mut failures);
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn small_amplitude_runs_are_bounded_within_10x_by_the_linear_theory() {
    // The swimming departs from the linear theory as h0^2 (heave at Sp 12:
    // by 1.4e-4 in velocity and 3.7e-4 in power at h0 = 0.005, 1.5e-5 in
    // power at 0.001): at h0 = 5e-4 that is far below the numerical errors
    // of the tolerances tried.
    let h0 = 5e-4;
    let mut failures = Vec::new();
    for sp in [2.0, 4.0, 8.0] {
        for tol in [1e-2, 1e-3] {
            let spec =
                json!({"drive": {"kind": "heave", "amplitude": h0}, "sp": sp, "tolerance": tol});
            let e = solved(&spec);
            let th = heave_theory(sp, h0, 1.5);
            let theory = Observables {
                velocity: th.velocity,
                power: th.power,
                efficiency: th.efficiency,
            };
            let truth = reported(&e).zip(theory, |a, b| (a - b).abs());
            check(
                &format!("Sp {sp}, tolerance {tol}"),
                estimated(&e),
                truth,
                &mut failures,
            );
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn the_zero_of_equal_drags_is_within_the_estimate() {
    for drive in [
        json!({"kind": "heave", "amplitude": 0.1}),
        json!({"kind": "torque", "amplitude": 2.0}),
    ] {
        let spec = json!({"drive": drive, "sp": 4.0, "drag_ratio": 1.0, "tolerance": 1e-2});
        let e = solved(&spec);
        let (v, est) = (e.run.cycle_averages.velocity, estimated(&e).velocity);
        eprintln!("{spec}: velocity {v:.3e}, estimated error {est:.3e}");
        assert!(
            v.abs() <= est,
            "{spec}: the true velocity is 0; reported {v:.3e}, estimated error {est:.3e}"
        );
    }
}

#[test]
fn a_torque_search_that_stops_short_counts_its_miss() {
    // At tolerance 2e-2 the angle search stops once the end angle is within
    // 2e-3 of the one asked for: here 0.11 % short. The same runs matched to
    // 1e-10 give the values at the angle asked for; the difference is what
    // the miss moved, and the estimate's drive part must carry it.
    let spec = |tol: f64| {
        json!({"drive": {"kind": "torque", "max_angle_deg": 60.0}, "sp": 3.5, "beads": 21,
               "steps_per_cycle": 60, "tolerance": tol, "cycles": 2000})
    };
    let (loose, tight) = (solved(&spec(2e-2)), solved(&spec(1e-9)));
    let miss = (loose.run.drive.max_angle_deg - 60.0).abs() / 60.0;
    assert!(
        miss > 5e-4,
        "the search should stop short here: miss {miss:.2e}"
    );
    let est = loose.error_estimate.as_ref().expect("an estimate");
    let drive = est.drive.expect("a drive part for a torque by angle");
    let moved = reported(&loose).zip(reported(&tight), |a, b| (a - b).abs());
    for (q, d, m) in errors(drive, moved) {
        eprintln!("miss {miss:.2e}: {q} moved {m:.3e}, drive part {d:.3e}");
        assert!(
            d >= 0.5 * m && d <= 10.0 * m,
            "{q}: the miss moved it by {m:.3e}, the drive part is {d:.3e}"
        );
    }
    for (q, e, m) in errors(est.total(), moved) {
        assert!(
            e >= m,
            "{q}: the miss moved it by {m:.3e}, estimated error {e:.3e}"
        );
    }
    // The angle's own error: at least the main run's miss at its weight in
    // the extrapolation (5/3 with both fine companions).
    let angle = est.max_angle_deg.expect("the angle's estimated error");
    let main_miss = (loose.run.drive.max_angle_deg - 60.0).abs();
    assert!(
        angle >= 5.0 / 3.0 * main_miss * (1.0 - 1e-9),
        "angle error {angle:.3e} deg, main run's miss {main_miss:.3e} deg"
    );
}
