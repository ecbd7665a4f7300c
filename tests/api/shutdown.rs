//! Behaviour checked: SIGTERM drains. With a long job (never converges)
//! and a short one (about 0.3 s alone) running on 2 workers, SIGTERM makes the
//! server log that it drains, answer a new submission 503 `unavailable`
//! with `Retry-After` while still serving reads, let the short job finish,
//! and exit with status 0 once `--drain-seconds` (6) have passed, well
//! within 6 + 5 s. After a restart on the same data directory the short
//! job is the same succeeded record (it ran exactly once: same started_at,
//! finished_at and result), listed once; the long job runs again (started
//! after the restart); the refused submission left no job. When every
//! running job ends before the bound, the server exits as soon as they do.

use crate::helpers::*;
// The service's own clock format, so that timestamps compare as text.
use filament::provenance::now_rfc3339;
use std::time::{Duration, Instant};

const LONG: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 400, "steps_per_cycle": 2000, "cycles": 100000, "tolerance": 1e-12}"#;
const SHORT: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 60, "steps_per_cycle": 400, "cycles": 30, "tolerance": 1e-12, "error_estimate": false}"#;
const SMALL: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "steps_per_cycle": 100, "cycles": 10}"#;

fn status(server: &Server, id: &str) -> String {
    server.get(&format!("/v1/jobs/{id}")).json()["status"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

/// Waits (at most 10 s) for a server log line containing `needle`.
#[track_caller]
fn wait_for_log(server: &Server, needle: &str) -> String {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(10) {
        if let Some(l) = server.log().into_iter().find(|l| l.contains(needle)) {
            return l;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!(
        "server log: measured {:?}, expected a line containing {needle:?} within 10 s",
        server.log()
    );
}

#[test]
fn sigterm_drains_and_exits_zero() {
    let _cpu = cpu_heavy();
    let dir = TempDir::new("sigterm");
    let drain = 6;
    let mut server = spawn_server(dir.path(), &["--drain-seconds", &drain.to_string()]);
    let long = submit_job(&server, LONG);
    let short = submit_job(&server, SHORT);
    for id in [&long, &short] {
        poll_until(
            &server,
            &format!("/v1/jobs/{id}"),
            DEADLINE,
            "the job started",
            |j| j["status"] != "queued",
        );
    }
    let short_at_signal = status(&server, &short);
    check(
        short_at_signal == "running" || short_at_signal == "succeeded",
        "short job when SIGTERM is sent",
        &short_at_signal,
        "running or succeeded",
    );

    let signalled = Instant::now();
    server.terminate();
    let line = wait_for_log(&server, "draining");
    println!("short job was {short_at_signal} at SIGTERM; server: {line}");

    let r = server.post("/v1/jobs", SMALL);
    check_error(&r, 503, "unavailable", None);
    check(
        r.header("retry-after").is_some(),
        "Retry-After of the 503 while draining",
        &r.headers,
        "present",
    );
    let short_rec = poll_until(
        &server,
        &format!("/v1/jobs/{short}"),
        Duration::from_secs(drain),
        "the short job succeeded during the drain",
        |j| j["status"] == "succeeded",
    );
    let short_raw = server.get(&format!("/v1/jobs/{short}")).json();
    check_eq(
        "long job while draining",
        status(&server, &long),
        "running".to_string(),
    );

    let bound = Duration::from_secs(drain + 5);
    let exit = server.wait_exit(bound);
    let took = signalled.elapsed();
    let st = exit.unwrap_or_else(|| {
        panic!(
            "exit after SIGTERM: measured still running after {took:?}, expected an exit within \
             {bound:?} (log {:?})",
            server.log()
        )
    });
    check(st.success(), "exit status after SIGTERM", st, "0");
    check(
        took >= Duration::from_secs(drain) - Duration::from_millis(500),
        "time from SIGTERM to exit with the long job running",
        took,
        &format!("about --drain-seconds {drain} (it waits for the long job)"),
    );
    let log = server.log();
    check(
        log.iter().any(|l| l.contains("1 unfinished jobs")),
        "server log at exit",
        &log,
        "a line saying 1 unfinished job will run again",
    );
    println!("exited {st} {took:?} after SIGTERM");

    let restarted_at = now_rfc3339();
    let server = spawn_server(dir.path(), &[]);
    let again = server.get(&format!("/v1/jobs/{short}")).json();
    check(
        again.same(&short_raw),
        &format!(
            "short job after the restart vs during the drain (first difference {:?})",
            again.first_difference(&short_raw)
        ),
        &again,
        "the same record",
    );
    check_eq(
        "short job status",
        short_rec["status"].as_str(),
        Some("succeeded"),
    );
    let long_rec = poll_until(
        &server,
        &format!("/v1/jobs/{long}"),
        DEADLINE,
        "the long job running again",
        |j| j["status"] == "running",
    );
    let started = long_rec["started_at"].as_str().unwrap_or_default();
    check(
        started >= restarted_at.as_str(),
        "long job's started_at after the restart",
        started,
        &format!(">= the restart at {restarted_at}"),
    );
    let list = server.get("/v1/jobs").json();
    let ids: Vec<&str> = list["jobs"]
        .as_array()
        .map(|a| a.iter().filter_map(|j| j["id"].as_str()).collect())
        .unwrap_or_default();
    check_eq(
        "jobs listed after the restart (the 503 left none)",
        ids.len(),
        2,
    );
    check_eq(
        "times the short job is listed",
        ids.iter().filter(|i| **i == short).count(),
        1,
    );
    let c = server.post(&format!("/v1/jobs/{long}/cancel"), "");
    check_eq("cancel of the long job", c.status, 200);
}

#[test]
fn drain_ends_when_the_running_jobs_do() {
    let _cpu = cpu_heavy();
    let dir = TempDir::new("sigterm-early");
    let mut server = spawn_server(dir.path(), &["--drain-seconds", "60"]);
    let id = submit_job(&server, SHORT);
    poll_until(
        &server,
        &format!("/v1/jobs/{id}"),
        DEADLINE,
        "the short job started",
        |j| j["status"] != "queued",
    );
    let signalled = Instant::now();
    server.terminate();
    let bound = Duration::from_secs(20);
    let st = server.wait_exit(bound);
    let took = signalled.elapsed();
    check(
        st.is_some_and(|s| s.success()),
        "exit after SIGTERM with only a short job running",
        (st, took, server.log()),
        &format!("status 0 within {bound:?}, long before --drain-seconds 60"),
    );
    let server = spawn_server(dir.path(), &[]);
    check_eq(
        "the short job after the restart",
        status(&server, &id),
        "succeeded".to_string(),
    );
}
