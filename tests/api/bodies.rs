//! Behaviour checked: what a body may be, and what the API says when it is
//! not. Every body the API takes (`POST /v1/jobs`, `POST /v1/sweeps` and
//! its dry run, with or without an `Idempotency-Key`) is exactly one JSON
//! object: anything after the first value is 400 `invalid_json` saying
//! where (line and column), and a spec, a sweep or a sweep's `base` that
//! is not an object is 422 "must be a JSON object" (a range may still be a
//! list). A range's own error names its field, never an internal type. A
//! torque sweep that varies `amplitude` over a base giving
//! `max_angle_deg` (or the reverse) is 422 naming both fields. A paper
//! integrator's step above its stability bound is 422 at submission, on
//! `steps_per_cycle`, naming the bound (a sweep's point by its Sp, in the
//! dry run too). `GET /v1/theory` takes the job spec's ranges, naming the
//! parameter once. A body above `--max-body-bytes` is 413 stating the
//! limit in bytes. No refused body creates a job or a sweep.

use crate::helpers::*;
use serde_json::{json, Value};

const SPEC: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4}"#;

fn sweep_of(base: &str) -> String {
    format!(r#"{{"base": {base}, "vary": {{"sp": [2, 3]}}}}"#)
}

/// POSTs `body` to `path`, with and without an `Idempotency-Key`, and
/// checks the refusal; a dry run answers it with a 200 and the same error.
#[track_caller]
fn refused(server: &Server, path: &str, body: &str, status: u16, code: &str, says: &str) {
    let mut errors = Vec::new();
    for headers in [&[][..], &[("Idempotency-Key", "same-key")][..]] {
        let r = server.request("POST", path, headers, Some(body.as_bytes()));
        errors.push(check_error(&r, status, code, None));
    }
    if path == "/v1/sweeps" {
        let r = server.post("/v1/sweeps?dry_run=true", body);
        check_eq(&format!("dry run of {body}: status"), r.status, 200);
        let v = r.json();
        check_eq(
            &format!("dry run of {body}: valid"),
            &v["valid"],
            &json!(false),
        );
        errors.push(v["error"].clone());
    }
    for e in errors {
        check_eq(&format!("code for {body}"), e["code"].as_str(), Some(code));
        let message = e["message"].as_str().unwrap_or_default();
        check(
            message.contains(says),
            &format!("message for {body} at {path}"),
            message,
            says,
        );
    }
}

#[test]
fn a_body_is_exactly_one_json_object() {
    let dir = TempDir::new("bodies");
    let server = spawn_server(dir.path(), &[]);
    let sweep = sweep_of(SPEC);
    for (path, ok) in [
        ("/v1/jobs", SPEC.to_string()),
        ("/v1/sweeps", sweep.clone()),
    ] {
        let column = ok.len() + 2;
        for trailing in [format!("{ok} xyz"), format!("{ok} {SPEC}")] {
            refused(
                &server,
                path,
                &trailing,
                400,
                "invalid_json",
                &format!("trailing characters at line 1 column {column}"),
            );
        }
        refused(
            &server,
            path,
            &format!("{ok}\n\n  ]"),
            400,
            "invalid_json",
            "trailing characters at line 3 column 3",
        );
        for not_object in [
            r#"[{"kind": "heave", "amplitude": 0.1}, 4]"#,
            "[1, 2]",
            "4",
            "null",
        ] {
            refused(
                &server,
                path,
                not_object,
                422,
                "invalid_field",
                "must be a JSON object",
            );
        }
    }
    let positional = r#"{"base": [{"kind": "heave", "amplitude": 0.1}, 4], "vary": {"sp": [2]}}"#;
    let r = server.post("/v1/sweeps", positional);
    let e = check_error(&r, 422, "invalid_field", Some("base"));
    check(
        e["message"]
            .as_str()
            .is_some_and(|m| m.starts_with("must be a JSON object; got an array")),
        "message for a base that is an array",
        &e,
        "must be a JSON object; got an array",
    );
    let r = server.post("/v1/jobs", r#"{"drive": ["heave", 0.1], "sp": 4}"#);
    check_error(&r, 422, "invalid_field", Some("drive"));
    // A range may be a list; an object with whitespace after it is one body.
    let r = server.post("/v1/sweeps?dry_run=true", &format!("{sweep}\n\t "));
    check_eq(
        "a sweep with trailing whitespace",
        &r.json(),
        &json!({"valid": true, "points": 2}),
    );
    nothing_created(&server);
}

#[test]
fn a_range_is_said_in_the_sweep_terms() {
    let dir = TempDir::new("ranges");
    let server = spawn_server(dir.path(), &[]);
    let cases = [
        (
            r#"{"sp": {"from": 1, "to": 4, "steps": 2.5}}"#,
            "vary.sp.steps",
            "expected a whole number >= 0",
        ),
        (
            r#"{"sp": "1 to 4"}"#,
            "vary.sp",
            "expected a range: a list of numbers, or an object",
        ),
        (
            r#"{"drag_ratio": [1, "two"]}"#,
            "vary.drag_ratio[1]",
            "expected a number",
        ),
    ];
    for (vary, field, words) in cases {
        let body = format!(r#"{{"base": {SPEC}, "vary": {vary}}}"#);
        let e = check_error(
            &server.post("/v1/sweeps", &body),
            422,
            "invalid_field",
            Some(field),
        );
        let message = e["message"].as_str().unwrap_or_default();
        check(
            message.contains(words)
                && ["RangeInput", "untagged", "usize", "f64", "struct"]
                    .iter()
                    .all(|t| !message.contains(t)),
            &format!("message for vary {vary}"),
            message,
            &format!("{words:?}, and no internal type name"),
        );
    }
    nothing_created(&server);
}

#[test]
fn a_torque_sweep_varies_the_field_its_base_gives() {
    let dir = TempDir::new("torque-vary");
    let server = spawn_server(dir.path(), &[]);
    let cases = [
        (
            json!({"kind": "torque", "max_angle_deg": 60}),
            json!({"amplitude": [1, 2]}),
            "vary.amplitude",
            "base.drive.max_angle_deg",
        ),
        (
            json!({"kind": "torque", "amplitude": 1}),
            json!({"max_angle_deg": [30, 60]}),
            "vary.max_angle_deg",
            "base.drive.amplitude",
        ),
    ];
    for (drive, vary, field, given) in cases {
        let body = json!({"base": {"drive": drive, "sp": 4}, "vary": vary}).to_string();
        let e = check_error(
            &server.post("/v1/sweeps", &body),
            422,
            "invalid_field",
            Some(field),
        );
        check(
            e["message"].as_str().is_some_and(|m| m.contains(given)),
            &format!("message for {body}"),
            &e,
            &format!("names {given} beside {field}"),
        );
        let dry = server.post("/v1/sweeps?dry_run=true", &body).json();
        check_eq(&format!("dry run of {body}"), &dry["error"], &e);
    }
    nothing_created(&server);
}

#[test]
fn a_paper_step_above_its_bound_is_refused_at_submission() {
    let dir = TempDir::new("paper-bound");
    let server = spawn_server(dir.path(), &[]);
    let paper = |sp: f64, steps: usize| {
        json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": sp, "beads": 10,
               "integrator": "paper", "steps_per_cycle": steps, "cycles": 2,
               "error_estimate": false})
    };
    let e = check_error(
        &server.post("/v1/jobs", &paper(4.0, 1000).to_string()),
        422,
        "invalid_field",
        Some("steps_per_cycle"),
    );
    let message = e["message"].as_str().unwrap_or_default();
    check(
        message.contains("stability bound") && message.contains("use at least"),
        "message of a step above the bound",
        message,
        "the bound and the steps per cycle that run",
    );
    // Sp 4 runs at 3000 steps per cycle with 10 beads; Sp 2 needs more.
    let sweep = json!({"base": paper(4.0, 3000), "vary": {"sp": [4, 2]}}).to_string();
    let e = check_error(
        &server.post("/v1/sweeps", &sweep),
        422,
        "invalid_field",
        Some("base.steps_per_cycle"),
    );
    check(
        e["message"]
            .as_str()
            .is_some_and(|m| m.contains("stability bound") && m.contains("Sp 2")),
        "message of the sweep's point above the bound",
        &e,
        "the bound at Sp 2",
    );
    let dry = server.post("/v1/sweeps?dry_run=true", &sweep).json();
    check_eq("dry run of the sweep", &dry["error"], &e);
    nothing_created(&server);
    let ok = json!({"base": paper(4.0, 3000), "vary": {"sp": [4, 8]}}).to_string();
    let dry = server.post("/v1/sweeps?dry_run=true", &ok).json();
    check_eq(
        "dry run within the bound",
        &dry,
        &json!({"valid": true, "points": 2}),
    );
}

#[test]
fn the_theory_takes_the_job_spec_ranges() {
    let dir = TempDir::new("theory-ranges");
    let server = spawn_server(dir.path(), &[]);
    let cases = [
        (
            "drive=heave&sp=4&amplitude=100",
            "amplitude",
            "must be > 0 and <= 1 (lengths of the filament); got 100",
        ),
        (
            "drive=torque&sp=4&amplitude=20000",
            "amplitude",
            "must be > 0 and <= 10000 (units of k / L); got 20000",
        ),
        (
            "drive=torque&sp=4&max_angle_deg=150",
            "max_angle_deg",
            "must be > 0 and <= 120 degrees; got 150",
        ),
        (
            "drive=heave&sp=2000&amplitude=0.1",
            "sp",
            "must be > 0 and <= 1000; got 2000",
        ),
        (
            "drive=heave&sp=4&amplitude=0.1&drag_ratio=1000",
            "drag_ratio",
            "must be > 0 and <= 100; got 1000",
        ),
    ];
    for (query, field, message) in cases {
        let e = check_error(
            &server.get(&format!("/v1/theory?{query}")),
            422,
            "invalid_field",
            Some(field),
        );
        check_eq(
            &format!("message for {query}"),
            e["message"].as_str(),
            Some(message),
        );
    }
    let e = check_error(
        &server.get("/v1/theory?drive=heave&sp=1e-13&amplitude=0.1"),
        422,
        "invalid_field",
        Some("sp"),
    );
    check(
        e["message"].as_str().is_some_and(|m| !m.contains("sp")),
        "message below the theory's Sp",
        &e,
        "the field named once, in `field`",
    );
    let ok = server.get("/v1/theory?drive=torque&sp=4&amplitude=100");
    check_eq(
        "a torque of 100 k/L, within the spec's range",
        ok.status,
        200,
    );
}

/// The linear theory is local drag's: `model=rpy` (or a radius) is 422 on
/// `model`, naming the local counterpart's drag ratio for a radius.
#[test]
fn the_theory_refuses_rpy() {
    let dir = TempDir::new("theory-rpy");
    let server = spawn_server(dir.path(), &[]);
    let e = check_error(
        &server.get("/v1/theory?drive=heave&sp=4&amplitude=0.1&model=rpy&radius=0.03"),
        422,
        "invalid_field",
        Some("model"),
    );
    let message = e["message"].as_str().unwrap_or_default();
    check(
        message.contains("local drag's only") && message.contains("drag_ratio 1.5008"),
        "the refusal of model=rpy",
        message,
        "says the theory is local drag's and names gamma(0.03) = 1.5008",
    );
    let local = server.get("/v1/theory?drive=heave&sp=4&amplitude=0.1&model=local");
    check_eq("model=local", local.status, 200);
}

#[test]
fn a_body_above_the_limit_states_it() {
    let dir = TempDir::new("body-limit");
    let server = spawn_server(dir.path(), &["--max-body-bytes", "2000"]);
    let padded = format!(
        r#"{{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": 4{}}}"#,
        " ".repeat(3000)
    );
    for path in ["/v1/jobs", "/v1/sweeps"] {
        let e = check_error(&server.post(path, &padded), 413, "payload_too_large", None);
        check(
            e["message"]
                .as_str()
                .is_some_and(|m| m.contains("2000 bytes")),
            &format!("413 message at {path}"),
            &e,
            "the limit, 2000 bytes",
        );
    }
}

fn nothing_created(server: &Server) {
    let jobs: Value = server.get("/v1/jobs").json();
    check_eq("jobs after the refused bodies", &jobs["jobs"], &json!([]));
    let sweeps: Value = server.get("/v1/sweeps").json();
    check_eq(
        "sweeps after the refused bodies",
        &sweeps["sweeps"],
        &json!([]),
    );
}
