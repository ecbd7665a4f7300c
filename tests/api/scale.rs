//! Behaviour checked: many processes on one PostgreSQL (skipped with a
//! printed line when PostgreSQL is not installed, unless
//! FILAMENT_REQUIRE_PG is set).
//!
//! - Two API-only `serve --workers 0` processes and three `worker`
//!   processes share one database; the 40-point sweep of `crash.rs` is
//!   posted to one API and read from the other while a busy worker is
//!   SIGKILLed (and started again) three times: every point ends succeeded
//!   exactly once (40 distinct jobs listed, as in the sweep's rows), with
//!   `cycle_averages` and `cycles` identical as JSON text to a one-process
//!   run.
//! - PostgreSQL stopped (fast shutdown) mid-sweep: meanwhile the API
//!   answers 503 `unavailable` to reads and submissions, each within
//!   10 s (never a 500, never a hang); once it is started again the sweep
//!   completes, nothing lost or duplicated, results as above.

use crate::cancel::LONG;
use crate::crash::{check_same_results, listed, results, row_ids, sweep, POINTS};
use crate::helpers::*;
use crate::pg;
use serde_json::{json, Value};
use std::collections::BTreeSet;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The sweep's exact results from one `filament serve` process, computed once.
fn reference() -> &'static Vec<(Value, Value)> {
    static REF: OnceLock<Vec<(Value, Value)>> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = TempDir::new("scale-reference");
        let server = spawn_server(dir.path(), &[]);
        let id = submit_sweep(&server, &sweep().to_string());
        let end = wait_for_sweep(&server, &id, Duration::from_secs(60));
        check_eq("reference sweep", end["status"].as_str(), Some("succeeded"));
        results(&server, &end)
    })
}

pub(crate) fn serve_api_only(url: &str) -> Server {
    spawn_process(
        "serve",
        &[
            "--addr".into(),
            "127.0.0.1:0".into(),
            "--store".into(),
            url.into(),
            "--workers".into(),
            "0".into(),
        ],
        &[],
    )
}

fn worker(url: &str, lease: &str) -> Server {
    spawn_process(
        "worker",
        &[
            "--store".into(),
            url.into(),
            "--workers".into(),
            "1".into(),
            "--lease-seconds".into(),
            lease.into(),
        ],
        &[],
    )
}

/// The sweep ended with every point succeeded exactly once, with the
/// reference's results.
#[track_caller]
fn check_complete(server: &Server, id: &str) {
    let end = wait_for_sweep(server, id, Duration::from_secs(120));
    check_eq("sweep status", end["status"].as_str(), Some("succeeded"));
    check_eq(
        "sweep progress",
        &end["progress"],
        &json!({"done": POINTS, "total": POINTS}),
    );
    let jobs = listed(server, id);
    let ids: BTreeSet<&String> = jobs.iter().map(|(j, _, _)| j).collect();
    check_eq("jobs listed with this sweep_id", jobs.len(), POINTS);
    check_eq(
        "listed job ids vs the sweep's rows",
        ids,
        row_ids(&end).iter().collect::<BTreeSet<_>>(),
    );
    for (jid, status, _) in &jobs {
        check_eq(&format!("status of {jid}"), status.as_str(), "succeeded");
    }
    check_same_results(&results(server, &end), reference(), "a one-process run");
}

fn running_jobs(server: &Server) -> usize {
    let r = server.get("/v1/jobs?status=running&page_size=1000");
    check_eq("GET /v1/jobs?status=running", r.status, 200);
    r.json()["jobs"].as_array().map_or(0, Vec::len)
}

#[test]
fn two_apis_three_workers_and_three_worker_sigkills() {
    let Some(cluster) = pg::cluster("two_apis_three_workers_and_three_worker_sigkills") else {
        return;
    };
    let _cpu = cpu_heavy();
    reference();
    let url = cluster.new_database("scale");
    let post_to = serve_api_only(&url);
    let read_from = serve_api_only(&url);
    let mut workers: Vec<Server> = (0..3).map(|_| worker(&url, "1")).collect();
    let id = submit_sweep(&post_to, &sweep().to_string());
    for (k, w) in workers.iter_mut().enumerate() {
        let target = 5 + 10 * k as u64;
        poll_until(
            &read_from,
            &format!("/v1/sweeps/{id}"),
            Duration::from_secs(60),
            &format!("{target} points done"),
            |s| s["progress"]["done"].as_u64().unwrap_or(0) >= target,
        );
        // Kill a worker while all three hold a job (each holds at most one).
        // A precondition, not a claim: a worker restarted a moment ago may
        // take seconds to claim on a loaded machine (CI once saw two busy
        // for all of 10 s), so wait up to 30 s. Judge the reading that
        // ended the wait: a second one may catch a worker between finishing
        // a job and claiming the next (CI saw two busy that way).
        let start = Instant::now();
        let mut busy = running_jobs(&read_from);
        while busy < 3 && start.elapsed() < Duration::from_secs(30) {
            std::thread::sleep(Duration::from_millis(20));
            busy = running_jobs(&read_from);
        }
        check(
            busy >= 3,
            "jobs running when a worker is killed",
            format!("{busy} after {:?}", start.elapsed()),
            ">= 3 (every worker busy)",
        );
        w.kill();
        *w = worker(&url, "1");
    }
    check_complete(&read_from, &id);
    check_complete(&post_to, &id);
}

#[test]
fn postgres_stopped_mid_sweep_gives_503_then_completes() {
    let Some(cluster) = pg::own_cluster("postgres_stopped_mid_sweep_gives_503_then_completes")
    else {
        return;
    };
    let _cpu = cpu_heavy();
    reference();
    let url = cluster.new_database("outage");
    let server = spawn_process(
        "serve",
        &[
            "--addr".into(),
            "127.0.0.1:0".into(),
            "--store".into(),
            url,
            "--workers".into(),
            "2".into(),
            "--lease-seconds".into(),
            "2".into(),
        ],
        &[],
    );
    let id = submit_sweep(&server, &sweep().to_string());
    poll_until(
        &server,
        &format!("/v1/sweeps/{id}"),
        Duration::from_secs(60),
        "5 points done",
        |s| s["progress"]["done"].as_u64().unwrap_or(0) >= 5,
    );
    cluster.stop_fast();
    let outage = Instant::now();
    let small = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 20, "steps_per_cycle": 50, "cycles": 5}"#;
    let mut answers = 0;
    while outage.elapsed() < Duration::from_secs(4) {
        for (method, path, body) in [
            ("GET", format!("/v1/sweeps/{id}"), None),
            ("GET", "/v1/jobs".to_string(), None),
            ("POST", "/v1/jobs".to_string(), Some(small.as_bytes())),
        ] {
            let asked = Instant::now();
            let r = server.request(method, &path, &[], body);
            let took = asked.elapsed();
            check(
                took < Duration::from_secs(10),
                &format!("time of {method} {path} with PostgreSQL down"),
                took,
                "< 10 s",
            );
            check_error(&r, 503, "unavailable", None);
            answers += 1;
        }
    }
    println!("{answers} answers, all 503, while PostgreSQL was down");
    cluster.start();
    check_complete(&server, &id);
    let total = server.get("/v1/jobs?page_size=1000").json()["jobs"]
        .as_array()
        .map_or(0, Vec::len);
    check_eq(
        "jobs stored (the refused submissions left none)",
        total,
        POINTS,
    );
}

#[test]
fn sigterm_gives_a_workers_running_job_back_to_the_queue() {
    let Some(cluster) = pg::cluster("sigterm_gives_a_workers_running_job_back_to_the_queue") else {
        return;
    };
    let _cpu = cpu_heavy();
    let url = cluster.new_database("drain");
    let api = serve_api_only(&url);
    let mut first = spawn_process(
        "worker",
        &[
            "--store".into(),
            url.clone(),
            "--workers".into(),
            "1".into(),
            "--drain-seconds".into(),
            "1".into(),
        ],
        &[],
    );
    let id = submit_job(&api, LONG);
    let path = format!("/v1/jobs/{id}");
    poll_until(&api, &path, DEADLINE, "the job running", |j| {
        j["status"] == "running"
    });
    first.terminate();
    let exit = first.wait_exit(Duration::from_secs(10));
    check(
        exit.is_some_and(|s| s.success()),
        "worker exit after SIGTERM with --drain-seconds 1",
        (exit, first.log()),
        "exit 0 within 10 s",
    );
    let back = api.get(&path).json();
    check_eq(
        "status once the worker is gone",
        back["status"].as_str(),
        Some("queued"),
    );
    check(
        back.get("started_at").is_none(),
        "started_at of the job given back",
        &back,
        "absent",
    );
    let _second = worker(&url, "5");
    poll_until(
        &api,
        &path,
        DEADLINE,
        "the job running on another worker",
        |j| j["status"] == "running",
    );
    let c = api.post(&format!("{path}/cancel"), "");
    check_eq("cancel of the long job", c.status, 200);
    let end = wait_for_job(&api, &id, DEADLINE);
    check_eq(
        "status after the cancel",
        end["status"].as_str(),
        Some("cancelled"),
    );
}
