//! Behaviour checked: cancellation. `POST /v1/jobs/{id}/cancel` on a running
//! job answers 200 and the job ends "cancelled" within one cycle (its
//! cycles_done grows by at most 1 after the answer, and it ends within 3
//! measured cycle durations + 1 s); cancelling it again is 409 `conflict`.
//! A queued job (one worker, busy) is "cancelled" at once and never runs.
//! Cancelling a sweep of long points answers 200 and every point, and the
//! sweep, ends "cancelled". Unknown ids are 404 `not_found`.

use crate::helpers::*;
use serde_json::{json, Value};
use std::time::{Duration, Instant};

/// About 0.4 s per cycle in a release build, and it never converges.
pub(crate) const LONG: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 400, "steps_per_cycle": 2000, "cycles": 100000, "tolerance": 1e-12}"#;

fn job(server: &Server, id: &str) -> Value {
    let r = server.get(&format!("/v1/jobs/{id}"));
    check_eq(&format!("GET /v1/jobs/{id} status"), r.status, 200);
    r.json()
}

fn cycles_done(j: &Value) -> u64 {
    j["progress"]["cycles_done"]
        .as_u64()
        .unwrap_or_else(|| panic!("progress.cycles_done: measured {j}, expected an integer"))
}

#[test]
fn running_job_stops_within_a_cycle() {
    let _cpu = cpu_heavy();
    let dir = TempDir::new("cancel-running");
    let server = spawn_server(dir.path(), &[]);
    let id = submit_job(&server, LONG);

    // Watch cycles_done tick twice after it is running, to time one cycle.
    let start = Instant::now();
    let mut ticks: Vec<(u64, Instant)> = Vec::new();
    let mut last = Value::Null;
    for _ in 0..1500 {
        last = job(&server, &id);
        let status = last["status"].as_str().unwrap_or_default().to_string();
        check(
            status == "queued" || status == "running",
            "status of the long job before the cancel",
            &status,
            "queued or running",
        );
        let c = cycles_done(&last);
        if status == "running" && c >= 1 && ticks.last().is_none_or(|&(p, _)| c > p) {
            ticks.push((c, Instant::now()));
        }
        if ticks.len() >= 3 || start.elapsed() > DEADLINE {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    check(
        ticks.len() >= 3,
        "cycles_done changes observed while running",
        (&ticks.len(), &last),
        "3 within 30 s",
    );
    let cycle = (ticks[2].1 - ticks[1].1).max(ticks[1].1 - ticks[0].1);

    let r = server.post(&format!("/v1/jobs/{id}/cancel"), "");
    let answered = Instant::now();
    check_eq(&format!("cancel status (body {})", r.text()), r.status, 200);
    let at_cancel = r.json();
    let st = at_cancel["status"].as_str().unwrap_or_default().to_string();
    check(
        st == "running" || st == "cancelled",
        "status in the cancel answer",
        &st,
        "running or cancelled",
    );
    let c_cancel = cycles_done(&at_cancel);

    let end = poll_until(
        &server,
        &format!("/v1/jobs/{id}"),
        DEADLINE,
        "a final status",
        |j| is_final(j["status"].as_str().unwrap_or_default()),
    );
    let took = answered.elapsed();
    check_eq(
        "status after the cancel",
        end["status"].as_str(),
        Some("cancelled"),
    );
    let c_end = cycles_done(&end);
    check(
        c_end <= c_cancel + 1,
        &format!("cycles_done at the end vs at the cancel answer ({c_cancel})"),
        c_end,
        &format!("<= {}", c_cancel + 1),
    );
    let bound = cycle * 3 + Duration::from_secs(1);
    println!(
        "one cycle {cycle:?}; cancel answered at cycles_done {c_cancel}; ended cancelled at {c_end} after {took:?}"
    );
    check(
        took <= bound,
        &format!("time from the cancel answer to a cancelled job (one cycle {cycle:?})"),
        took,
        &format!("<= {bound:?}"),
    );
    check(
        end["finished_at"].is_string(),
        "finished_at of the cancelled job",
        &end["finished_at"],
        "an RFC 3339 string",
    );
    check(
        end.get("result").is_none(),
        "result of a cancelled job",
        &end["result"],
        "absent",
    );

    let again = server.post(&format!("/v1/jobs/{id}/cancel"), "");
    check_error(&again, 409, "conflict", None);
    check_eq(
        "status after a second cancel",
        job(&server, &id)["status"].as_str(),
        Some("cancelled"),
    );

    for path in [
        "/v1/jobs/job-does-not-exist/cancel",
        "/v1/sweeps/swp-does-not-exist/cancel",
    ] {
        check_error(&server.post(path, ""), 404, "not_found", None);
    }
    check_error(
        &server.get("/v1/jobs/job-does-not-exist"),
        404,
        "not_found",
        None,
    );
    check_error(
        &server.get("/v1/sweeps/swp-does-not-exist"),
        404,
        "not_found",
        None,
    );
}

#[test]
fn queued_job_is_cancelled_at_once_and_never_runs() {
    let dir = TempDir::new("cancel-queued");
    let server = spawn_server(dir.path(), &["--workers", "1"]);
    let first = submit_job(&server, LONG);
    let second = submit_job(&server, LONG);
    poll_until(
        &server,
        &format!("/v1/jobs/{first}"),
        DEADLINE,
        "status running",
        |j| j["status"] == "running",
    );
    check_eq(
        "second job's status while the only worker is busy",
        job(&server, &second)["status"].as_str(),
        Some("queued"),
    );

    let r = server.post(&format!("/v1/jobs/{second}/cancel"), "");
    check_eq(
        &format!("cancel of the queued job (body {})", r.text()),
        r.status,
        200,
    );
    check_eq(
        "status in the cancel answer of a queued job",
        r.json()["status"].as_str(),
        Some("cancelled"),
    );
    let j = job(&server, &second);
    check_eq(
        "queued job's status right after the cancel",
        j["status"].as_str(),
        Some("cancelled"),
    );

    let r = server.post(&format!("/v1/jobs/{first}/cancel"), "");
    check_eq(
        &format!("cancel of the running job (body {})", r.text()),
        r.status,
        200,
    );
    let end = wait_for_job(&server, &first, DEADLINE);
    check_eq(
        "first job's final status",
        end["status"].as_str(),
        Some("cancelled"),
    );

    // The worker is free now: the cancelled job must still not run.
    for _ in 0..10 {
        let j = job(&server, &second);
        check_eq(
            "cancelled queued job's status after the worker freed",
            j["status"].as_str(),
            Some("cancelled"),
        );
        check(
            j.get("started_at").is_none(),
            "started_at of a job cancelled while queued",
            &j["started_at"],
            "absent",
        );
        check_eq("its cycles_done", cycles_done(&j), 0);
        std::thread::sleep(POLL);
    }
    let running = server.get("/v1/jobs?status=running").json();
    check_eq(
        "jobs running after both were cancelled",
        &running["jobs"],
        &json!([]),
    );
}

#[test]
fn sweep_cancel_cancels_every_point() {
    let dir = TempDir::new("cancel-sweep");
    let server = spawn_server(dir.path(), &[]);
    let sweep = json!({
        "base": serde_json::from_str::<Value>(LONG).expect("spec json"),
        "vary": {"sp": [4.0, 4.5, 5.0, 5.5]},
    });
    let id = submit_sweep(&server, &sweep.to_string());
    poll_until(
        &server,
        &format!("/v1/sweeps/{id}"),
        DEADLINE,
        "status running",
        |s| s["status"] == "running",
    );
    let r = server.post(&format!("/v1/sweeps/{id}/cancel"), "");
    check_eq(
        &format!("sweep cancel status (body {})", r.text()),
        r.status,
        200,
    );
    let end = wait_for_sweep(&server, &id, DEADLINE);
    check_eq(
        "sweep status after the cancel",
        end["status"].as_str(),
        Some("cancelled"),
    );
    check_eq(
        "sweep progress after the cancel",
        &end["progress"],
        &json!({"done": 4, "total": 4}),
    );
    let rows = end["rows"].as_array().cloned().unwrap_or_default();
    check_eq("rows of the cancelled sweep", rows.len(), 4);
    for (i, row) in rows.iter().enumerate() {
        check_eq(
            &format!("row {i} status"),
            row["status"].as_str(),
            Some("cancelled"),
        );
        let j = job(&server, row["job_id"].as_str().unwrap_or_default());
        check_eq(
            &format!("point {i} job status"),
            j["status"].as_str(),
            Some("cancelled"),
        );
    }
    let again = server.post(&format!("/v1/sweeps/{id}/cancel"), "");
    check_error(&again, 409, "conflict", None);
}
