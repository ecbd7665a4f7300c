//! Behaviour checked: a sweep survives repeated crashes. A 40-point sweep
//! (cheap points, 2 workers) is submitted and the server is SIGKILLed three
//! times at pseudo-random moments from a fixed seed (once a drawn number of
//! points has succeeded, 2-11, 14-23 and 26-35, after a drawn 0-150 ms
//! more, so that every kill falls while the sweep runs whatever the
//! machine's speed), and restarted on the same data directory. Then every point has succeeded exactly once:
//! GET /v1/jobs lists 40 distinct job ids with this sweep_id, the same as
//! the sweep's rows, each succeeded; a point seen succeeded before a kill
//! keeps its finished_at (it did not run again); and each point's
//! `cycle_averages` and `cycles` are the exact JSON text of the same point
//! of an uninterrupted run of the sweep on a fresh data directory. The
//! whole test stays under 60 s.

use crate::helpers::*;
use serde_json::{json, Value};
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

pub(crate) const POINTS: usize = 40;

pub(crate) fn sweep() -> Value {
    json!({
        "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30,
                 "steps_per_cycle": 150, "tolerance": 1e-6},
        "vary": {"sp": {"from": 2, "to": 6, "steps": POINTS}},
    })
}

/// xorshift64*: the same delays on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in [lo, hi) milliseconds.
    fn millis(&mut self, lo: u64, hi: u64) -> Duration {
        Duration::from_millis(lo + self.next() % (hi - lo))
    }
}

/// The jobs of sweep `id` as listed by GET /v1/jobs: (id, status, finished_at).
pub(crate) fn listed(server: &Server, id: &str) -> Vec<(String, String, String)> {
    let r = server.get("/v1/jobs?page_size=1000");
    check_eq("GET /v1/jobs status", r.status, 200);
    let list = r.json();
    check(
        list.get("next_page_token").is_none(),
        "next_page_token of a 1000-job page",
        &list["next_page_token"],
        "absent",
    );
    list["jobs"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .filter(|j| j["sweep_id"] == id)
        .map(|j| {
            let s = |k: &str| j[k].as_str().unwrap_or_default().to_string();
            (s("id"), s("status"), s("finished_at"))
        })
        .collect()
}

/// The exact cycle_averages and cycles of each row's job, in row order.
pub(crate) fn results(server: &Server, sweep: &Value) -> Vec<(Value, Value)> {
    row_ids(sweep)
        .iter()
        .map(|jid| {
            let j = server.get(&format!("/v1/jobs/{jid}")).json();
            let r = j.at(&["result"]);
            (r.at(&["cycle_averages"]).clone(), r.at(&["cycles"]).clone())
        })
        .collect()
}

/// Each point's cycle_averages and cycles are the exact JSON text of the
/// same point of `reference` (`what` names it in the message).
#[track_caller]
pub(crate) fn check_same_results(got: &[(Value, Value)], reference: &[(Value, Value)], what: &str) {
    check_eq("points with results", got.len(), reference.len());
    for (i, (g, e)) in got.iter().zip(reference).enumerate() {
        check(
            g.0.same(&e.0) && g.1.same(&e.1),
            &format!(
                "point {i}: cycle_averages and cycles vs {what} (first difference {:?})",
                g.0.first_difference(&e.0)
                    .or_else(|| g.1.first_difference(&e.1))
            ),
            g,
            "identical JSON",
        );
    }
}

pub(crate) fn row_ids(sweep: &Value) -> Vec<String> {
    sweep["rows"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|r| r["job_id"].as_str().unwrap_or_default().to_string())
        .collect()
}

#[test]
fn sweep_survives_three_sigkills() {
    let _cpu = cpu_heavy();
    let began = Instant::now();
    let body = sweep().to_string();

    // The uninterrupted reference.
    let ref_dir = TempDir::new("crash-reference");
    let reference = spawn_server(ref_dir.path(), &[]);
    let ref_id = submit_sweep(&reference, &body);
    let ref_end = wait_for_sweep(&reference, &ref_id, Duration::from_secs(50));
    check_eq(
        "reference sweep status",
        ref_end["status"].as_str(),
        Some("succeeded"),
    );
    let expected = results(&reference, &ref_end);
    drop(reference);
    let ref_time = began.elapsed();

    // The same sweep, killed three times.
    let dir = TempDir::new("crash");
    let mut server = spawn_server(dir.path(), &[]);
    let id = submit_sweep(&server, &body);
    let mut rng = Rng(0x5eed_f11a_3e47);
    let mut seen_done: BTreeMap<String, String> = BTreeMap::new();
    let mut progress = Vec::new();
    for k in 0..3u64 {
        let target = 2 + 12 * k + rng.next() % 10;
        poll_until(
            &server,
            &format!("/v1/sweeps/{id}"),
            Duration::from_secs(50),
            &format!("{target} points done"),
            |s| s["progress"]["done"].as_u64().unwrap_or(0) >= target,
        );
        std::thread::sleep(rng.millis(0, 150));
        for (jid, status, finished) in listed(&server, &id) {
            if status == "succeeded" {
                seen_done.insert(jid, finished);
            }
        }
        progress.push(seen_done.len());
        server.kill();
        server = spawn_server(dir.path(), &[]);
    }
    println!("points seen succeeded before each kill: {progress:?}");
    check(
        progress.last().is_some_and(|n| *n < POINTS),
        "points succeeded before the last kill",
        &progress,
        &format!("< {POINTS} (the kills fall while the sweep runs)"),
    );

    let end = wait_for_sweep(&server, &id, Duration::from_secs(50));
    check_eq(
        "sweep status after three kills",
        end["status"].as_str(),
        Some("succeeded"),
    );
    check_eq(
        "sweep progress",
        &end["progress"],
        &json!({"done": POINTS, "total": POINTS}),
    );
    let rows = row_ids(&end);
    let jobs = listed(&server, &id);
    let ids: BTreeSet<&String> = jobs.iter().map(|(j, _, _)| j).collect();
    check_eq("jobs listed with this sweep_id", jobs.len(), POINTS);
    check_eq("distinct job ids listed", ids.len(), POINTS);
    check_eq(
        "listed job ids vs the sweep's rows",
        ids,
        rows.iter().collect::<BTreeSet<_>>(),
    );
    for (jid, status, finished) in &jobs {
        check_eq(&format!("status of {jid}"), status.as_str(), "succeeded");
        if let Some(before) = seen_done.get(jid) {
            check_eq(
                &format!("finished_at of {jid}, succeeded before a kill"),
                finished,
                before,
            );
        }
    }
    check_same_results(&results(&server, &end), &expected, "the uninterrupted run");
    let took = began.elapsed();
    println!("reference run {ref_time:?}, whole test {took:?}");
    check(
        took < Duration::from_secs(60),
        "time of the crash test",
        took,
        "< 60 s",
    );
}
