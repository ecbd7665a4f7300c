//! Behaviour checked: the simulation threads run below everything else of
//! the process. In `filament serve` and in `filament worker`, every
//! `filament-sim-N` thread is SCHED_BATCH at niceness 19 (read from
//! /proc/PID/task/TID/stat, fields 19 and 41), and every other thread (the
//! HTTP runtime, the store's committer, the heartbeat) keeps the main
//! thread's, SCHED_OTHER at the niceness the process was started with (0,
//! or 10 under `nice -n 10`), so that a request or a commit preempts a
//! cycle of integration. That the results are the same
//! bits whatever the priority is checked by `job_lifecycle` (a job served
//! by these threads against `filament run` on the main thread).

use crate::helpers::*;
use std::time::{Duration, Instant};

/// SCHED_BATCH's number in `sched.h`.
const SCHED_BATCH: i64 = 3;

/// One thread of a process: its id, name, niceness and scheduling policy.
#[derive(Debug)]
struct Thread {
    tid: u32,
    name: String,
    nice: i64,
    policy: i64,
}

/// Every thread of `pid`, from /proc.
fn threads(pid: u32) -> Vec<Thread> {
    let dir = format!("/proc/{pid}/task");
    let tasks = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("read {dir}: {e}"));
    let mut out = Vec::new();
    for t in tasks.flatten() {
        let path = t.path();
        let (Ok(name), Ok(stat)) = (
            std::fs::read_to_string(path.join("comm")),
            std::fs::read_to_string(path.join("stat")),
        ) else {
            continue; // the thread ended meanwhile
        };
        // The fields after the name, which may hold spaces and parentheses:
        // state is field 3, nice field 19, policy field 41.
        let rest = &stat[stat.rfind(')').map_or(0, |i| i + 2)..];
        let fields: Vec<&str> = rest.split_whitespace().collect();
        let field = |n: usize| -> i64 {
            fields
                .get(n - 3)
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("field {n} of {}: {stat:?}", path.display()))
        };
        out.push(Thread {
            tid: t.file_name().to_string_lossy().parse().unwrap_or(0),
            name: name.trim().to_string(),
            nice: field(19),
            policy: field(41),
        });
    }
    out
}

/// Waits (at most 20 s) until `pid` has `n` simulation threads that have
/// set their priority, then checks every thread's.
fn check_priorities(pid: u32, n: usize) {
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut seen = threads(pid);
    while Instant::now() < deadline {
        let lowered = seen
            .iter()
            .filter(|t| t.name.starts_with("filament-sim-") && t.nice == 19)
            .count();
        if lowered == n {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
        seen = threads(pid);
    }
    let sims: Vec<&Thread> = seen
        .iter()
        .filter(|t| t.name.starts_with("filament-sim-"))
        .collect();
    check_eq("simulation threads", sims.len(), n);
    for t in &sims {
        check(
            t.policy == SCHED_BATCH && t.nice == 19,
            &format!("thread {} (policy, niceness)", t.name),
            (t.policy, t.nice),
            "(3 = SCHED_BATCH, 19)",
        );
    }
    let main = seen
        .iter()
        .find(|t| t.tid == pid)
        .unwrap_or_else(|| panic!("the main thread of {pid} in {seen:?}"));
    check(
        main.policy == 0 && main.nice < 19,
        "the main thread (policy, niceness)",
        (main.policy, main.nice),
        "(0 = SCHED_OTHER, below 19): as the process was started",
    );
    let others: Vec<&Thread> = seen
        .iter()
        .filter(|t| !t.name.starts_with("filament-sim-"))
        .collect();
    check(
        others.len() > 1,
        "threads other than the simulation's",
        &others,
        "the main thread and more (runtime, committer or heartbeat)",
    );
    for t in others {
        check(
            t.policy == main.policy && t.nice == main.nice,
            &format!("thread {} (policy, niceness)", t.name),
            (t.policy, t.nice),
            &format!("the main thread's ({}, {})", main.policy, main.nice),
        );
    }
}

#[test]
fn serve_runs_its_simulation_threads_below_the_http_runtime() {
    let dir = TempDir::new("priority-serve");
    let server = spawn_server(dir.path(), &[]);
    // A request first, so that the HTTP runtime's threads exist.
    check_eq("GET /healthz", server.get("/healthz").status, 200);
    check_priorities(server.pid(), 2);
}

#[test]
fn worker_runs_its_simulation_threads_below_the_rest() {
    let dir = TempDir::new("priority-worker");
    let mut args = vec![
        "--data".to_string(),
        dir.path().display().to_string(),
        "--workers".into(),
        "2".into(),
    ];
    args.extend(store_args(dir.path()));
    let worker = spawn_process("worker", &args, &[]);
    check_priorities(worker.pid(), 2);
}
