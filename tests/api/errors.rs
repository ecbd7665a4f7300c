//! Behaviour checked: every error is JSON `{"error": {"code", "message"}}`
//! with a fitting status: malformed JSON 400 `invalid_json`; an unknown
//! field 422 `unknown_field` naming it; an out-of-range field 422
//! `invalid_field` naming it; an unknown route 404; a wrong method 405; a
//! body over `--max-body-bytes` 413 `payload_too_large` (and one under it
//! accepted); a full queue 429 `queue_full` with `Retry-After`;
//! `/v1/theory` without sp 400 naming `sp`. Also the non-error routes:
//! `/v1/theory` for heave at Sp 4, h0 0.01 gives Y = 1.1728 and a negative
//! velocity, `/healthz` is `{"status": "ok", "version": ...}`, and `/metrics` exposes
//! `filament_jobs{status="succeeded"}` and `filament_queue_length`.

use crate::helpers::*;

const SMALL: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "steps_per_cycle": 100, "cycles": 30}"#;
const LONG: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 400, "steps_per_cycle": 2000, "cycles": 100000, "tolerance": 1e-12}"#;

#[test]
fn bad_requests_get_json_errors() {
    let dir = TempDir::new("errors");
    let server = spawn_server(dir.path(), &[]);

    check_error(
        &server.post("/v1/jobs", r#"{"sp":"#),
        400,
        "invalid_json",
        None,
    );
    check_error(
        &server.post("/v1/jobs", "not json"),
        400,
        "invalid_json",
        None,
    );
    check_error(
        &server.post(
            "/v1/jobs",
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "color": "red"}"#,
        ),
        422,
        "unknown_field",
        Some("color"),
    );
    let e = check_error(
        &server.post(
            "/v1/jobs",
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": -1.0}"#,
        ),
        422,
        "invalid_field",
        Some("sp"),
    );
    let msg = e["message"].as_str().unwrap_or_default();
    check(
        msg.contains("-1"),
        "message of the out-of-range sp",
        msg,
        "a message quoting the value -1",
    );

    check_error(&server.get("/v1/nope"), 404, "not_found", None);
    check_error(&server.get("/nope"), 404, "not_found", None);
    check_error(
        &server.request("DELETE", "/v1/jobs", &[], None),
        405,
        "method_not_allowed",
        None,
    );
    check_error(
        &server.request("PUT", "/v1/theory", &[], Some(b"{}")),
        405,
        "method_not_allowed",
        None,
    );

    check_error(
        &server.get("/v1/theory?drive=heave&amplitude=0.01"),
        400,
        "invalid_parameter",
        Some("sp"),
    );
    let t = server.get("/v1/theory?drive=heave&sp=4&amplitude=0.01");
    check_eq(&format!("theory status (body {})", t.text()), t.status, 200);
    let t = t.json();
    let y = t["y"].as_f64().unwrap_or(f64::NAN);
    check(
        (y - 1.1728).abs() <= 1e-3,
        "theory y at Sp 4",
        y,
        "1.1728 within 1e-3",
    );
    let v = t["velocity"].as_f64().unwrap_or(f64::NAN);
    check(
        v < 0.0,
        "theory velocity at Sp 4",
        v,
        "< 0 (toward the driven end)",
    );

    let h = server.get("/healthz");
    check_health(&h, "healthz");

    // A job that succeeded shows in the metrics.
    let id = submit_job(&server, SMALL);
    let j = wait_for_job(&server, &id, DEADLINE);
    check_eq("small job status", j["status"].as_str(), Some("succeeded"));
    let m = server.get("/metrics");
    check_eq("metrics status", m.status, 200);
    let text = m.text();
    let value = |name: &str| {
        text.lines().find_map(|l| {
            l.strip_prefix(name)
                .and_then(|rest| rest.trim().parse::<f64>().ok())
        })
    };
    let ok = value("filament_jobs{status=\"succeeded\"}");
    check(
        ok.is_some_and(|n| n >= 1.0),
        "metric filament_jobs{status=\"succeeded\"}",
        (ok, &text),
        ">= 1",
    );
    let q = value("filament_queue_length");
    check_eq(
        &format!("metric filament_queue_length (metrics {text:?})"),
        q,
        Some(0.0),
    );
}

#[test]
fn body_over_the_limit_is_413() {
    let dir = TempDir::new("body-limit");
    let server = spawn_server(dir.path(), &["--max-body-bytes", "1000"]);
    // A valid spec, padded with whitespace to 2000 bytes: only its size is wrong.
    let big = format!("{SMALL:<2000}");
    check_eq("padded body length", big.len(), 2000);
    check_error(
        &server.post("/v1/jobs", &big),
        413,
        "payload_too_large",
        None,
    );
    check_error(
        &server.post("/v1/sweeps", &big),
        413,
        "payload_too_large",
        None,
    );
    let fits = format!("{SMALL:<900}");
    let r = server.post("/v1/jobs", &fits);
    check_eq(
        &format!(
            "a 900-byte body under the 1000-byte limit (body {})",
            r.text()
        ),
        r.status,
        202,
    );
}

#[test]
fn full_queue_is_429_with_retry_after() {
    let dir = TempDir::new("queue-full");
    let server = spawn_server(dir.path(), &["--max-queue", "1", "--workers", "1"]);
    let mut accepted = Vec::new();
    let mut refused = None;
    for _ in 0..5 {
        let r = server.post("/v1/jobs", LONG);
        if r.status == 202 {
            accepted.push(r.json()["id"].as_str().unwrap_or_default().to_string());
        } else {
            refused = Some(r);
            break;
        }
    }
    let r = refused.unwrap_or_else(|| {
        panic!("5 long jobs with --max-queue 1 --workers 1: measured all accepted, expected a 429")
    });
    check_error(&r, 429, "queue_full", None);
    let retry = r.header("retry-after").map(str::to_string);
    check(
        retry
            .as_deref()
            .and_then(|s| s.parse::<u64>().ok())
            .is_some_and(|s| s >= 1),
        "Retry-After header of the 429",
        &retry,
        "an integer number of seconds >= 1",
    );
    check(
        (1..=2).contains(&accepted.len()),
        "jobs accepted before the 429 (one running, one queued)",
        accepted.len(),
        "1 or 2",
    );
    for id in &accepted {
        let c = server.post(&format!("/v1/jobs/{id}/cancel"), "");
        check_eq(&format!("cancel of {id}"), c.status, 200);
    }
}
