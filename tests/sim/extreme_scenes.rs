//! Stiff and extreme scenes through the library, with the default implicit
//! integrator.
//!
//! Expectation checked: every scene either gives a result whose every
//! serialised number is finite (no NaN, no infinity, no null), with
//! `numerics.max_link_error < 1e-9`, every link of the last cycle's
//! snapshots within 1e-9 (relative) of dl and a positive mean drive power,
//! or fails with a clean error whose code is one of the numerical causes
//! (non_finite, constraint_drift, step_above_bound, no_convergence,
//! singular) and whose message is not empty. Never a panic. And, as the
//! issue requires, at 20 steps per cycle the implicit integrator stays
//! bounded (centroid within 10 L of the origin) and finite with every link
//! within 1e-9 of dl, for every n <= 400 and Sp <= 100 on the grid
//! n in {3, 10, 50, 400} x Sp in {0.5, 5, 30, 100}.
//!
//! Run with `--nocapture` to see each scene's outcome and run time.

use filament::sim::{run, RunResult, Scene, SimError};
use serde_json::{json, Value};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

/// Error codes that are a clean answer for a scene that cannot be integrated.
const NUMERICAL_CODES: [&str; 5] = [
    "non_finite",
    "constraint_drift",
    "step_above_bound",
    "no_convergence",
    "singular",
];

/// Snapshots of the last cycle used to check link lengths independently.
const SNAPSHOTS: usize = 10;

/// Paths of every non-finite number (null in JSON) in a serialised result.
fn non_finite(v: &Value, path: &str, found: &mut Vec<String>) {
    match v {
        Value::Null => found.push(format!("{path} = null")),
        Value::Number(n) => match n.as_f64() {
            Some(x) if x.is_finite() => {}
            other => found.push(format!("{path} = {other:?}")),
        },
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                non_finite(x, &format!("{path}[{i}]"), found);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                non_finite(x, &format!("{path}.{k}"), found);
            }
        }
        Value::Bool(_) | Value::String(_) => {}
    }
}

/// `x < limit`, false for NaN.
fn below(x: f64, limit: f64) -> bool {
    x < limit
}

/// Maximum that propagates NaN (`f64::max` would drop it).
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Largest relative link-length error over the waveform snapshots.
fn snapshot_link_error(result: &RunResult, dl: f64) -> f64 {
    let w = result.waveform.as_ref().expect("a waveform was asked for");
    let mut worst: f64 = 0.0;
    for (x, y) in w.x.iter().zip(&w.y) {
        for i in 1..x.len() {
            let len = (x[i] - x[i - 1]).hypot(y[i] - y[i - 1]);
            worst = nan_max(worst, ((len - dl) / dl).abs());
        }
    }
    worst
}

/// Runs a spec (JSON object) and checks the contract; returns the result
/// when the run succeeded.
fn check(name: &str, mut spec: Value) -> Option<RunResult> {
    let spc = spec["steps_per_cycle"].as_u64().unwrap_or(200) as usize;
    spec["outputs"] = json!({"waveform": {"snapshots": SNAPSHOTS.min(spc)}});
    let scene = Scene::from_json(&spec.to_string())
        .unwrap_or_else(|e| panic!("{name}: the scene should be valid, got: {e}"));
    let started = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| run(&scene)));
    let secs = started.elapsed().as_secs_f64();
    let outcome = outcome.unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        panic!("{name}: run panicked ({msg}), expected Ok or a clean Err")
    });
    match outcome {
        Ok(result) => {
            check_ok(name, &scene, &result);
            println!(
                "scene {name}: ok in {secs:.3} s; cycles {}, velocity {:.6e}, power {:.6e}, max_link_error {:.2e}",
                result.cycle_averages.cycles_run,
                result.cycle_averages.velocity,
                result.cycle_averages.power,
                result.numerics.max_link_error
            );
            Some(result)
        }
        Err(e) => {
            check_err(name, &e);
            println!("scene {name}: error {} in {secs:.3} s: {e}", e.code());
            None
        }
    }
}

fn check_ok(name: &str, scene: &Scene, result: &RunResult) {
    let value = serde_json::to_value(result)
        .unwrap_or_else(|e| panic!("{name}: the result does not serialise: {e}"));
    let mut bad = Vec::new();
    non_finite(&value, "$", &mut bad);
    assert!(
        bad.is_empty(),
        "{name}: {} non-finite numbers in the result, expected none; first: {:?}",
        bad.len(),
        &bad[..bad.len().min(5)]
    );
    let link = result.numerics.max_link_error;
    assert!(
        link.is_finite() && link < 1e-9,
        "{name}: numerics.max_link_error measured {link:e}, expected < 1e-9"
    );
    let snap = snapshot_link_error(result, scene.link_length());
    assert!(
        snap < 1e-9,
        "{name}: link-length error over the last cycle's snapshots measured {snap:e}, expected < 1e-9"
    );
    let power = result.cycle_averages.power;
    assert!(
        power > 0.0,
        "{name}: cycle_averages.power measured {power:e}, expected > 0"
    );
    assert!(
        result.cycle_averages.cycles_run >= 1 && result.cycle_averages.cycles_run <= scene.cycles(),
        "{name}: cycles_run measured {}, expected 1..={}",
        result.cycle_averages.cycles_run,
        scene.cycles()
    );
}

fn check_err(name: &str, e: &SimError) {
    let code = e.code();
    assert!(
        NUMERICAL_CODES.contains(&code),
        "{name}: error code measured {code:?} ({e}), expected one of {NUMERICAL_CODES:?}"
    );
    let msg = e.to_string();
    assert!(
        !msg.trim().is_empty(),
        "{name}: error {code} has an empty message"
    );
}

/// A heave spec with the file's defaults: amplitude 0.1, drag ratio 1.5,
/// 40 beads, 200 steps per cycle, 4 cycles.
fn heave(sp: f64) -> Value {
    json!({
        "drive": {"kind": "heave", "amplitude": 0.1},
        "sp": sp,
        "drag_ratio": 1.5,
        "beads": 40,
        "steps_per_cycle": 200,
        "cycles": 4,
    })
}

fn with(mut spec: Value, key: &str, value: Value) -> Value {
    spec[key] = value;
    spec
}

#[test]
fn low_sperm_number() {
    check("Sp 0.3", heave(0.3));
}

#[test]
fn high_sperm_number() {
    check("Sp 100, 200 beads", with(heave(100.0), "beads", json!(200)));
}

#[test]
fn tiny_amplitude() {
    check(
        "amplitude 0.001",
        with(
            heave(4.0),
            "drive",
            json!({"kind": "heave", "amplitude": 0.001}),
        ),
    );
}

#[test]
fn huge_amplitude() {
    check(
        "amplitude 0.9",
        with(
            heave(4.0),
            "drive",
            json!({"kind": "heave", "amplitude": 0.9}),
        ),
    );
}

#[test]
fn low_drag_ratio() {
    check("drag_ratio 0.1", with(heave(4.0), "drag_ratio", json!(0.1)));
}

#[test]
fn high_drag_ratio() {
    check("drag_ratio 10", with(heave(4.0), "drag_ratio", json!(10.0)));
}

#[test]
fn three_beads() {
    check("beads 3", with(heave(4.0), "beads", json!(3)));
}

#[test]
fn four_hundred_beads() {
    check("beads 400", with(heave(4.0), "beads", json!(400)));
}

#[test]
fn twenty_steps_per_cycle_at_sp_4() {
    check(
        "20 steps/cycle, Sp 4",
        with(heave(4.0), "steps_per_cycle", json!(20)),
    );
}

#[test]
fn twenty_steps_per_cycle_at_sp_100_with_400_beads() {
    let spec = with(heave(100.0), "steps_per_cycle", json!(20));
    check(
        "20 steps/cycle, Sp 100, 400 beads",
        with(spec, "beads", json!(400)),
    );
}

#[test]
fn twenty_steps_per_cycle_at_sp_30_amplitude_half() {
    let spec = with(heave(30.0), "steps_per_cycle", json!(20));
    check(
        "20 steps/cycle, Sp 30, amplitude 0.5",
        with(spec, "drive", json!({"kind": "heave", "amplitude": 0.5})),
    );
}

#[test]
fn strong_torque() {
    check(
        "torque amplitude 5, Sp 10",
        with(
            heave(10.0),
            "drive",
            json!({"kind": "torque", "amplitude": 5.0}),
        ),
    );
}

#[test]
fn torque_by_angle_of_ninety_degrees() {
    let spec = json!({
        "drive": {"kind": "torque", "max_angle_deg": 90.0},
        "sp": 6.0,
        "beads": 40,
        "steps_per_cycle": 100,
        "cycles": 30,
    });
    if let Some(r) = check("torque max_angle_deg 90, Sp 6", spec) {
        let b = r.drive.amplitude;
        assert!(
            b.is_finite() && b > 0.0,
            "torque max_angle_deg 90: drive.amplitude measured {b}, expected finite > 0"
        );
        let angle = r.drive.max_angle_deg;
        assert!(
            angle.is_finite() && angle > 0.0 && angle < 180.0,
            "torque max_angle_deg 90: drive.max_angle_deg measured {angle}, expected in (0, 180)"
        );
        if r.drive.angle_matched == Some(true) {
            assert!(
                (angle - 90.0).abs() <= r.spec.tolerance.unwrap_or(1e-4) * 90.0,
                "torque max_angle_deg 90: reported matched, but the angle measured {angle} vs expected 90"
            );
        }
    }
}

#[test]
fn twenty_steps_per_cycle_stay_bounded_for_every_n_and_sp() {
    let mut failures = Vec::new();
    for n in [3usize, 10, 50, 400] {
        for sp in [0.5, 5.0, 30.0, 100.0] {
            let name = format!("grid n {n}, Sp {sp}");
            let spec = json!({
                "drive": {"kind": "heave", "amplitude": 0.1},
                "sp": sp,
                "beads": n,
                "steps_per_cycle": 20,
                "cycles": 3,
                "outputs": {
                    "waveform": {"snapshots": 20},
                    "time_series": {"samples_per_cycle": 20},
                },
            });
            let scene = Scene::from_json(&spec.to_string())
                .unwrap_or_else(|e| panic!("{name}: the scene should be valid, got: {e}"));
            let started = Instant::now();
            let outcome = catch_unwind(AssertUnwindSafe(|| run(&scene)));
            let secs = started.elapsed().as_secs_f64();
            let result = match outcome {
                Err(_) => {
                    failures.push(format!("{name}: panicked, expected Ok"));
                    continue;
                }
                Ok(Err(e)) => {
                    failures.push(format!("{name}: error {} ({e}), expected Ok", e.code()));
                    continue;
                }
                Ok(Ok(r)) => r,
            };
            let value = serde_json::to_value(&result).expect("result serialises");
            let mut bad = Vec::new();
            non_finite(&value, "$", &mut bad);
            if !bad.is_empty() {
                failures.push(format!(
                    "{name}: {} non-finite numbers, first {:?}",
                    bad.len(),
                    bad.first()
                ));
            }
            let link = result.numerics.max_link_error;
            if !below(link, 1e-9) {
                failures.push(format!(
                    "{name}: max_link_error measured {link:e}, expected < 1e-9"
                ));
            }
            let snap = snapshot_link_error(&result, scene.link_length());
            if !below(snap, 1e-9) {
                failures.push(format!(
                    "{name}: link error over the last cycle's 20 steps measured {snap:e}, expected < 1e-9"
                ));
            }
            let ts = result
                .time_series
                .as_ref()
                .expect("a time series was asked for");
            let reach = ts
                .centroid_x
                .iter()
                .zip(&ts.centroid_y)
                .map(|(x, y)| x.hypot(*y))
                .fold(0.0, nan_max);
            if !below(reach, 10.0) {
                failures.push(format!(
                    "{name}: centroid reached {reach} L from the origin, expected < 10 L"
                ));
            }
            println!(
                "{name}: ok in {secs:.3} s; max |centroid| {reach:.4}, max_link_error {link:.2e}, snapshot link error {snap:.2e}, power {:.4e}",
                result.cycle_averages.power
            );
        }
    }
    assert!(
        failures.is_empty(),
        "{} of 16 grid scenes failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
