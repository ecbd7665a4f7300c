//! Behaviour checked: validation at the boundary, one test per rule. Each
//! test posts a spec (or sweep) that breaks exactly one rule of
//! `src/sim/model.rs` (or of the JSON shape) to a fresh server and expects
//! 422 with code `invalid_field` (`unknown_field` for a field the spec does
//! not have) and the exact dotted `field`, or 400 `invalid_json` for a
//! number JSON cannot hold (1e400); no rejected request creates a job.

use crate::helpers::*;
use serde_json::{json, Value};

/// A valid, cheap spec that each rule breaks in one place.
fn base() -> Value {
    json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30,
           "steps_per_cycle": 100, "cycles": 10})
}

/// `base()` with the member at dotted `path` set to `v`.
fn with(path: &str, v: Value) -> String {
    let mut s = base();
    let mut node = &mut s;
    let keys: Vec<&str> = path.split('.').collect();
    for k in &keys[..keys.len() - 1] {
        node = node
            .as_object_mut()
            .expect("object")
            .entry(k.to_string())
            .or_insert_with(|| json!({}));
    }
    node[keys[keys.len() - 1]] = v;
    s.to_string()
}

/// Posts `body` to `path` on a fresh server and checks the rejection, and
/// that no job was created.
#[track_caller]
fn reject(path: &str, body: &str, status: u16, code: &str, field: Option<&str>) {
    let dir = TempDir::new("validation");
    let server = spawn_server(dir.path(), &[]);
    let r = server.post(path, body);
    check_error(&r, status, code, field);
    let jobs = server.get("/v1/jobs").json();
    check_eq(
        &format!("jobs after the rejected POST {path} {body}"),
        &jobs["jobs"],
        &json!([]),
    );
}

macro_rules! rule {
    ($name:ident, $body:expr, $code:expr, $field:expr) => {
        #[test]
        fn $name() {
            reject("/v1/jobs", &$body, 422, $code, Some($field));
        }
    };
}

rule!(sp_zero, with("sp", json!(0.0)), "invalid_field", "sp");
rule!(sp_negative, with("sp", json!(-1.0)), "invalid_field", "sp");
rule!(
    sp_above_1000,
    with("sp", json!(1000.5)),
    "invalid_field",
    "sp"
);
rule!(
    sp_not_a_number,
    with("sp", json!("4")),
    "invalid_field",
    "sp"
);

#[test]
fn sp_too_large_for_json_is_malformed() {
    // 1e400 overflows f64: the body is not JSON a parser can hold.
    let body = base().to_string().replace("4.0", "1e400");
    check(
        body.contains("1e400"),
        "body with sp 1e400",
        &body,
        "contains 1e400",
    );
    reject("/v1/jobs", &body, 400, "invalid_json", None);
}

rule!(
    heave_amplitude_zero,
    with("drive.amplitude", json!(0.0)),
    "invalid_field",
    "drive.amplitude"
);
rule!(
    heave_amplitude_negative,
    with("drive.amplitude", json!(-0.1)),
    "invalid_field",
    "drive.amplitude"
);
rule!(
    heave_amplitude_above_one,
    with("drive.amplitude", json!(1.5)),
    "invalid_field",
    "drive.amplitude"
);
rule!(
    torque_amplitude_above_1e4,
    with("drive", json!({"kind": "torque", "amplitude": 10001.0})),
    "invalid_field",
    "drive.amplitude"
);
rule!(
    max_angle_deg_zero,
    with("drive", json!({"kind": "torque", "max_angle_deg": 0.0})),
    "invalid_field",
    "drive.max_angle_deg"
);
rule!(
    max_angle_deg_above_120,
    with("drive", json!({"kind": "torque", "max_angle_deg": 121.0})),
    "invalid_field",
    "drive.max_angle_deg"
);
rule!(
    torque_amplitude_and_angle_together,
    with(
        "drive",
        json!({"kind": "torque", "amplitude": 1.0, "max_angle_deg": 30.0})
    ),
    "invalid_field",
    "drive"
);
rule!(
    drive_kind_unknown,
    with("drive", json!({"kind": "wiggle", "amplitude": 0.1})),
    "invalid_field",
    "drive.kind"
);
rule!(
    drag_ratio_zero,
    with("drag_ratio", json!(0.0)),
    "invalid_field",
    "drag_ratio"
);
rule!(
    drag_ratio_above_100,
    with("drag_ratio", json!(101.0)),
    "invalid_field",
    "drag_ratio"
);
rule!(beads_2, with("beads", json!(2)), "invalid_field", "beads");
rule!(
    beads_2001,
    with("beads", json!(2001)),
    "invalid_field",
    "beads"
);
rule!(
    cycles_0,
    with("cycles", json!(0)),
    "invalid_field",
    "cycles"
);
rule!(
    cycles_above_1e5,
    with("cycles", json!(100_001)),
    "invalid_field",
    "cycles"
);
rule!(
    steps_per_cycle_3,
    with("steps_per_cycle", json!(3)),
    "invalid_field",
    "steps_per_cycle"
);
rule!(
    tolerance_0,
    with("tolerance", json!(0.0)),
    "invalid_field",
    "tolerance"
);
rule!(
    tolerance_2,
    with("tolerance", json!(2.0)),
    "invalid_field",
    "tolerance"
);
rule!(mass_zero, with("mass", json!(0.0)), "invalid_field", "mass");
rule!(
    snapshots_0,
    with("outputs.waveform.snapshots", json!(0)),
    "invalid_field",
    "outputs.waveform.snapshots"
);
rule!(
    snapshots_above_steps_per_cycle,
    with("outputs.waveform.snapshots", json!(101)),
    "invalid_field",
    "outputs.waveform.snapshots"
);
rule!(
    samples_per_cycle_0,
    with("outputs.time_series.samples_per_cycle", json!(0)),
    "invalid_field",
    "outputs.time_series.samples_per_cycle"
);
rule!(
    samples_per_cycle_above_steps_per_cycle,
    with("outputs.time_series.samples_per_cycle", json!(101)),
    "invalid_field",
    "outputs.time_series.samples_per_cycle"
);

#[test]
fn samples_times_cycles_above_1e6() {
    // 100 x 10001 = 1.0001e6 samples: each factor is within its own range.
    let mut s = base();
    s["cycles"] = json!(10_001);
    s["outputs"] = json!({"time_series": {"samples_per_cycle": 100}});
    reject(
        "/v1/jobs",
        &s.to_string(),
        422,
        "invalid_field",
        Some("outputs.time_series.samples_per_cycle"),
    );
}

rule!(
    integrator_unknown,
    with("integrator", json!("rk4")),
    "invalid_field",
    "integrator"
);
rule!(
    start_unknown,
    with("start", json!("bent")),
    "invalid_field",
    "start"
);
rule!(
    unknown_top_level_field,
    with("color", json!("red")),
    "unknown_field",
    "color"
);
rule!(
    unknown_drive_field,
    with("drive.color", json!("red")),
    "unknown_field",
    "drive.color"
);
rule!(
    unknown_outputs_field,
    with("outputs.waveform.frames", json!(3)),
    "unknown_field",
    "outputs.waveform.frames"
);

#[test]
fn missing_drive() {
    reject(
        "/v1/jobs",
        r#"{"sp": 4.0}"#,
        422,
        "invalid_field",
        Some("drive"),
    );
}

#[test]
fn sweep_rules_name_the_sweep_field() {
    let cases = [
        (
            json!({"base": base(), "vary": {"sp": [2.0, 0.0]}}),
            "invalid_field",
            "vary.sp",
        ),
        (
            json!({"base": serde_json::from_str::<Value>(&with("beads", json!(2001))).expect("json"),
                   "vary": {"sp": [2.0]}}),
            "invalid_field",
            "base.beads",
        ),
        (
            json!({"base": serde_json::from_str::<Value>(&with("drive.color", json!(1))).expect("json"),
                   "vary": {"sp": [2.0]}}),
            "unknown_field",
            "base.drive.color",
        ),
        (
            json!({"base": base(), "vary": {"beads": [20, 30]}}),
            "unknown_field",
            "vary.beads",
        ),
    ];
    for (body, code, field) in cases {
        reject("/v1/sweeps", &body.to_string(), 422, code, Some(field));
    }
}

/// `base()` made an RPY spec of radius 0.03, then `path` set to `v`.
fn rpy_with(path: &str, v: Value) -> String {
    let mut s: Value = serde_json::from_str(&with(
        "hydrodynamics",
        json!({"model": "rpy", "radius": 0.03}),
    ))
    .expect("json");
    if let Some(o) = s.as_object_mut() {
        o.insert(path.to_string(), v);
    }
    s.to_string()
}

rule!(
    rpy_with_a_drag_ratio,
    rpy_with("drag_ratio", json!(1.5)),
    "invalid_field",
    "drag_ratio"
);
rule!(
    rpy_with_the_paper_integrator,
    rpy_with("integrator", json!("paper")),
    "invalid_field",
    "integrator"
);
rule!(
    rpy_radius_above_0_1,
    with("hydrodynamics", json!({"model": "rpy", "radius": 0.2})),
    "invalid_field",
    "hydrodynamics.radius"
);
rule!(
    rpy_without_a_radius,
    with("hydrodynamics", json!({"model": "rpy"})),
    "invalid_field",
    "hydrodynamics.radius"
);
rule!(
    unknown_hydrodynamics_model,
    with("hydrodynamics", json!({"model": "sbt"})),
    "invalid_field",
    "hydrodynamics.model"
);
