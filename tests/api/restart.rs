//! Behaviour checked: results survive a crash. A sweep of 8 points is
//! submitted to a server with `--workers 2` (never more than 2 points shown
//! running at once, 3 in a snapshot straddling a hand-over); once at least
//! 2 points have succeeded but not all, the server
//! is SIGKILLed and a new one started on the same data directory. The sweep
//! then ends "succeeded" with exactly 8 rows and 8 distinct job ids, each
//! job present once in `GET /v1/jobs` and succeeded; the job records fetched
//! before the kill are served unchanged (identical JSON, number texts
//! included); every point that had not succeeded before the kill either
//! (re)started after the restart or had finished before the kill.

use crate::helpers::*;
// The service's own clock format, so that timestamps compare as text.
use filament::provenance::now_rfc3339;
use serde_json::{json, Value};
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

#[test]
fn sweep_survives_sigkill_and_finishes_after_restart() {
    let _cpu = cpu_heavy();
    let dir = TempDir::new("restart");
    let mut server = spawn_server(dir.path(), &[]);
    // 0.1 to 0.7 s per point in a release build (slower at higher sp).
    let sweep = json!({
        "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 60,
                 "steps_per_cycle": 800, "tolerance": 1e-6},
        "vary": {"sp": [2, 3, 4, 5, 6, 7, 8, 9]},
    });
    let id = submit_sweep(&server, &sweep.to_string());
    let path = format!("/v1/sweeps/{id}");

    // Wait, polling quickly, for 2..=7 succeeded points. With 2 workers at
    // most 2 points run at once (3 in a snapshot that straddles a hand-over,
    // since rows are read one by one).
    let start = Instant::now();
    let mut snapshot = Value::Null;
    let mut history: Vec<String> = Vec::new();
    for _ in 0..3000 {
        let r = server.get(&path);
        check_eq("GET sweep status", r.status, 200);
        snapshot = r.json();
        let line = format!(
            "{:.2}s {}",
            start.elapsed().as_secs_f64(),
            letters(&snapshot)
        );
        if history
            .last()
            .is_none_or(|l| !l.ends_with(&letters(&snapshot)))
        {
            history.push(line);
        }
        let running = count(&snapshot, "running");
        check(
            running <= 3,
            &format!("points shown running at once with --workers 2 (row statuses over time, s/r/q = succeeded/running/queued: {history:?})"),
            running,
            "<= 2 (3 while a worker hands over)",
        );
        let done = count(&snapshot, "succeeded");
        check(
            done < 8,
            &format!("succeeded points when first seen with >= 2 (make the points slower; row statuses over time: {history:?})"),
            done,
            "< 8",
        );
        if done >= 2 || start.elapsed() > DEADLINE {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    check(
        count(&snapshot, "succeeded") >= 2,
        &format!("succeeded points before the kill (row statuses over time: {history:?})"),
        &snapshot,
        ">= 2 within 30 s",
    );
    let job_ids = row_ids(&snapshot);
    check_eq("rows before the kill", job_ids.len(), 8);

    // Record the finished results, then the statuses just before the kill.
    let mut before: BTreeMap<String, Value> = BTreeMap::new();
    for (row, jid) in rows(&snapshot).iter().zip(&job_ids) {
        if row["status"] == "succeeded" {
            before.insert(jid.clone(), server.get(&format!("/v1/jobs/{jid}")).json());
        }
    }
    let last = server.get(&path).json();
    let not_done: Vec<String> = rows(&last)
        .iter()
        .filter(|r| r["status"] != "succeeded")
        .map(|r| r["job_id"].as_str().unwrap_or_default().to_string())
        .collect();
    check(
        !not_done.is_empty(),
        "points not yet succeeded just before the kill (make the points slower)",
        &not_done,
        "at least one",
    );
    println!(
        "before the kill: {} succeeded, {} running, {} queued (recorded {} results)",
        count(&last, "succeeded"),
        count(&last, "running"),
        count(&last, "queued"),
        before.len()
    );
    server.kill();
    let killed_at = now_rfc3339();

    std::thread::sleep(Duration::from_millis(20));
    let restarted_at = now_rfc3339();
    let server = spawn_server(dir.path(), &[]);
    // Six points are left to run after the restart: on a loaded 2-core
    // machine that takes longer than one request's deadline (a wait, not a
    // speed claim).
    let end = wait_for_sweep(&server, &id, 3 * DEADLINE);
    check_eq(
        "sweep status after the restart",
        end["status"].as_str(),
        Some("succeeded"),
    );
    check_eq(
        "sweep progress after the restart",
        &end["progress"],
        &json!({"done": 8, "total": 8}),
    );
    let after_ids = row_ids(&end);
    check_eq(
        "row job ids after the restart vs before",
        &after_ids,
        &job_ids,
    );
    let distinct: BTreeSet<&String> = after_ids.iter().collect();
    check_eq("distinct job ids in the rows", distinct.len(), 8);
    for (i, r) in rows(&end).iter().enumerate() {
        check_eq(
            &format!("row {i} status after the restart"),
            r["status"].as_str(),
            Some("succeeded"),
        );
    }

    // Every job of the sweep appears exactly once in the listing, succeeded.
    let list = server.get("/v1/jobs?page_size=1000");
    check_eq("GET /v1/jobs status", list.status, 200);
    let list = list.json();
    let mut listed: Vec<String> = Vec::new();
    for j in list["jobs"].as_array().cloned().unwrap_or_default() {
        if j["sweep_id"] == id.as_str() {
            let jid = j["id"].as_str().unwrap_or_default().to_string();
            check_eq(
                &format!("listed status of {jid}"),
                j["status"].as_str(),
                Some("succeeded"),
            );
            listed.push(jid);
        }
    }
    check(
        list.get("next_page_token").is_none(),
        "next_page_token of a 1000-job page",
        &list["next_page_token"],
        "absent",
    );
    listed.sort();
    let mut expected = job_ids.clone();
    expected.sort();
    check_eq(
        "jobs listed with this sweep_id (each once)",
        listed,
        expected,
    );

    // Stored results are unchanged, to the last digit.
    for (jid, was) in &before {
        let now = server.get(&format!("/v1/jobs/{jid}")).json();
        check(
            now.same(was),
            &format!(
                "job {jid} after the restart vs before the kill (first difference {:?})",
                now.first_difference(was)
            ),
            &now,
            "the record fetched before the kill",
        );
    }

    // The points that had not succeeded ran again after the restart (or
    // had finished between the last look and the kill).
    for jid in &not_done {
        let j = server.get(&format!("/v1/jobs/{jid}")).json();
        let started = j["started_at"].as_str().unwrap_or_default().to_string();
        let finished = j["finished_at"].as_str().unwrap_or_default().to_string();
        check(
            started >= restarted_at || (!finished.is_empty() && finished <= killed_at),
            &format!(
                "job {jid} (not succeeded before the kill at {killed_at}): started_at, finished_at"
            ),
            (&started, &finished),
            &format!("started_at >= the restart {restarted_at}, or finished_at <= the kill"),
        );
        check_eq(
            &format!("job {jid} progress.fraction"),
            j["progress"]["fraction"].as_f64(),
            Some(1.0),
        );
    }
}

fn rows(sweep: &Value) -> Vec<Value> {
    sweep["rows"].as_array().cloned().unwrap_or_default()
}

fn row_ids(sweep: &Value) -> Vec<String> {
    rows(sweep)
        .iter()
        .map(|r| r["job_id"].as_str().unwrap_or_default().to_string())
        .collect()
}

/// The rows' statuses as one letter each, e.g. "ssrrqqqq".
fn letters(sweep: &Value) -> String {
    rows(sweep)
        .iter()
        .map(|r| {
            r["status"]
                .as_str()
                .and_then(|s| s.chars().next())
                .unwrap_or('?')
        })
        .collect()
}

fn count(sweep: &Value, status: &str) -> usize {
    rows(sweep).iter().filter(|r| r["status"] == status).count()
}
