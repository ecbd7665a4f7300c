//! Behaviour checked: numerical faults are job errors, not HTTP errors. A
//! spec the model accepts but the numerics cannot run is 202 at submission
//! and the job ends `failed` with `error.code` one of non_finite,
//! constraint_drift, step_above_bound, no_convergence, and `error.t` (the
//! simulated time) when the fault has one: a torque of 1e4 k/L at 4 steps
//! per cycle fails to converge at a time t within the first cycle. The
//! server keeps serving (healthz) and the failed job shows in the metrics.
//! (The paper integrator's step above its stability bound is known from
//! the spec: it is refused at submission, `bodies.rs`.)

use crate::helpers::*;
use serde_json::Value;

const CODES: [&str; 4] = [
    "non_finite",
    "constraint_drift",
    "step_above_bound",
    "no_convergence",
];

#[track_caller]
fn fails(server: &Server, spec: &str, code: &str) -> Value {
    let id = submit_job(server, spec);
    let j = wait_for_job(server, &id, DEADLINE);
    check_eq(
        &format!("status of {spec}"),
        j["status"].as_str(),
        Some("failed"),
    );
    let e = &j["error"];
    let got = e["code"].as_str().unwrap_or_default();
    check(
        CODES.contains(&got),
        &format!("error.code of {spec} ({j})"),
        got,
        &format!("one of {CODES:?}"),
    );
    check_eq(&format!("error.code of {spec}"), got, code);
    check(
        j.get("result").is_none(),
        "result of a failed job",
        &j["result"],
        "absent",
    );
    e.clone()
}

#[test]
fn numerical_faults_fail_the_job() {
    let dir = TempDir::new("numerical");
    let server = spawn_server(dir.path(), &[]);

    let torque = r#"{"drive": {"kind": "torque", "amplitude": 10000}, "sp": 1.0, "beads": 100, "steps_per_cycle": 4, "cycles": 3, "error_estimate": false}"#;
    let e = fails(&server, torque, "no_convergence");
    let t = e["t"].as_f64();
    let period = 2.0 * std::f64::consts::PI; // T = 2 pi / Sp^4 at Sp 1
    check(
        t.is_some_and(|t| t > 0.0 && t <= period),
        "error.t of no_convergence",
        &e,
        "a time in (0, T]",
    );

    check_eq(
        "healthz after the failure",
        server.get("/healthz").status,
        200,
    );
    let m = server.get("/metrics").text();
    check(
        m.contains("filament_jobs{status=\"failed\"} 1"),
        "metrics after a failed job",
        &m,
        "filament_jobs{status=\"failed\"} 1",
    );
}
