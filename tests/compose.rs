//! The scale-out of `deploy/compose.yaml` across containers, with faults:
//! PostgreSQL (`filament-postgres:15`), two API-only `filament serve
//! --workers 0` and three `filament worker` (`--cpus 1` each, lease 2 s),
//! on the file's private network, brought up by `docker-compose` from
//! nothing (a fresh project and volume).
//!
//! - Throughput: a 40-point sweep with 1, 2 and 3 worker containers, in
//!   points per second, beside one `filament serve --workers 1` container
//!   on redb (`--cpus 1`), which is also the reference of the results.
//! - Faults, on a fourth run of the sweep with three workers: `docker kill`
//!   of a worker mid-job; `docker network disconnect` of a second worker
//!   mid-job for longer than its lease, then reconnect; `docker restart` of
//!   the PostgreSQL container; `docker stop` of one API container, while a
//!   client polls through the other all along.
//!
//! Checked afterwards: every point of every run succeeded, and each of the
//! fault run's 40 jobs was finished by exactly one worker (one "job
//! finished" line across the logs of all workers); every result is the
//! reference's, as JSON text, but for the measured wall-clock times
//! (`run_time_s`); the killed worker's job and the disconnected worker's
//! job were reclaimed by another worker ("job reclaimed", attempt 2), and
//! the disconnected worker's own outcome was fenced off ("outcome
//! dropped"), never stored; the polling client got only 200 or 503 (503
//! only while PostgreSQL was down), never a 500 and never no answer; the
//! API turned ready again by itself. Heal times and throughput are printed
//! (`cargo test --test compose -- --nocapture`).
//!
//! Skipped with a printed note without a Docker engine or the images, unless
//! `FILAMENT_REQUIRE_DOCKER` is set (CI), when it fails.

#[path = "support/docker.rs"]
mod docker;

use docker::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

const TOKEN: &str = "compose-test-token";
const PASSWORD: &str = "compose-test-password";
const POINTS: usize = 40;
/// The workers' lease, seconds.
const LEASE: f64 = 2.0;

/// About 1 s a point on one core: long enough to be caught mid-run.
fn sweep() -> String {
    format!(
        r#"{{"base": {{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": 4.0, "beads": 40,
            "steps_per_cycle": 400, "cycles": 24, "tolerance": 1e-14}},
           "vary": {{"sp": {{"from": 2, "to": 6, "steps": {POINTS}}}}}}}"#
    )
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Seconds since the epoch of an RFC 3339 UTC time as Docker writes it
/// (`2026-10-27T12:34:56.123456789Z`); None for anything else.
fn rfc3339(s: &str) -> Option<f64> {
    let s = s.strip_suffix('Z')?;
    let (date, time) = s.split_once('T')?;
    let mut d = date.split('-').map(|x| x.parse::<i64>().ok());
    let (y, m, day) = (d.next()??, d.next()??, d.next()??);
    let mut t = time.split(':');
    let (hh, mm) = (
        t.next()?.parse::<i64>().ok()?,
        t.next()?.parse::<i64>().ok()?,
    );
    let ss: f64 = t.next()?.parse().ok()?;
    // Days from the civil date (Howard Hinnant's algorithm).
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    Some((days * 86_400 + hh * 3600 + mm * 60) as f64 + ss)
}

/// One line of a worker's log: Docker's timestamp and the text.
#[derive(Debug, Clone)]
struct Line {
    at: f64,
    text: String,
}

impl Line {
    fn field(&self, name: &str) -> Option<&str> {
        let key = format!("{name}=");
        self.text
            .split_whitespace()
            .find_map(|w| w.strip_prefix(key.as_str()))
    }
    fn job(&self) -> Option<&str> {
        self.field("job")
    }
}

/// A compose project of this test, taken down with its volumes on drop.
struct Stack {
    project: String,
}

impl Stack {
    fn compose(&self, args: &[&str]) -> std::process::Output {
        Command::new("docker-compose")
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["-p", &self.project, "-f", "deploy/compose.yaml"])
            .args(args)
            .env("FILAMENT_TOKEN", TOKEN)
            .env("POSTGRES_PASSWORD", PASSWORD)
            .env("FILAMENT_API1_PORT", "")
            .env("FILAMENT_API2_PORT", "")
            .env("FILAMENT_LEASE_SECONDS", LEASE.to_string())
            .stdin(Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("run docker-compose: {e}"))
    }

    #[track_caller]
    fn up(&self, services: &[&str]) {
        let mut args = vec!["up", "-d", "--no-build"];
        args.extend_from_slice(services);
        let out = self.compose(&args);
        assert!(
            out.status.success(),
            "docker-compose up {services:?}: {} {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }

    /// The container of a service (compose v1 names it PROJECT_SERVICE_1).
    fn container(&self, service: &str) -> String {
        format!("{}_{service}_1", self.project)
    }

    fn network(&self) -> String {
        format!("{}_private", self.project)
    }

    fn api(&self, service: &str) -> String {
        let out = docker(&["port", &self.container(service), "8080/tcp"]);
        out.lines()
            .find(|l| l.starts_with("127.0.0.1:"))
            .unwrap_or_else(|| panic!("docker port {service}: {out}"))
            .to_string()
    }

    /// A worker's log lines with Docker's timestamps.
    fn log(&self, service: &str) -> Vec<Line> {
        let out = docker_output(&["logs", "-t", &self.container(service)]);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let mut lines: Vec<Line> = text
            .lines()
            .filter_map(|l| {
                let (ts, rest) = l.split_once(' ')?;
                Some(Line {
                    at: rfc3339(ts)?,
                    text: rest.to_string(),
                })
            })
            .collect();
        lines.sort_by(|a, b| a.at.total_cmp(&b.at));
        lines
    }
}

impl Drop for Stack {
    fn drop(&mut self) {
        let _ = self.compose(&["down", "-v", "--remove-orphans", "-t", "5"]);
    }
}

/// One poll of the client through the other API: when, and its status
/// or why there was none.
type Poll = (f64, Result<u16, String>);

const WORKERS: [&str; 3] = ["worker-1", "worker-2", "worker-3"];

/// Submits the sweep through `addr` and waits for it to end; its id, its
/// final JSON and the seconds from submission to its end.
fn run_sweep(addr: &str, what: &str) -> (String, Value, f64) {
    let start = Instant::now();
    let id = created(
        &call(addr, "POST", "/v1/sweeps", Some(TOKEN), Some(&sweep())),
        &format!("{what}: POST /v1/sweeps"),
    );
    let end = poll(
        addr,
        &format!("/v1/sweeps/{id}"),
        Some(TOKEN),
        Duration::from_secs(600),
        &format!("{what}: sweep final"),
        |s| is_final(status(s)),
    );
    let secs = start.elapsed().as_secs_f64();
    assert_eq!(status(&end), "succeeded", "{what}: {end}");
    (id, end, secs)
}

fn row_ids(sweep: &Value) -> Vec<String> {
    sweep["rows"]
        .as_array()
        .map(|rows| {
            rows.iter()
                .map(|r| r["job_id"].as_str().unwrap_or_default().to_string())
                .collect()
        })
        .unwrap_or_default()
}

/// `v` without its `run_time_s` fields (wall-clock times, which differ
/// between any two runs).
fn without_run_times(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| k.as_str() != "run_time_s")
                .map(|(k, v)| (k.clone(), without_run_times(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(without_run_times).collect()),
        other => other.clone(),
    }
}

/// Each point's result as JSON text (run times left out), in row order.
fn results(addr: &str, sweep: &Value) -> Vec<String> {
    row_ids(sweep)
        .iter()
        .map(|id| {
            let j = call(addr, "GET", &format!("/v1/jobs/{id}"), Some(TOKEN), None).json();
            assert_eq!(status(&j), "succeeded", "{j}");
            serde_json::to_string(&without_run_times(&j["result"])).unwrap_or_default()
        })
        .collect()
}

#[track_caller]
fn check_same(got: &[String], reference: &[String], what: &str) {
    assert_eq!(got.len(), POINTS, "{what}: points");
    for (i, (g, r)) in got.iter().zip(reference).enumerate() {
        assert!(
            g == r,
            "{what}: point {i}'s result differs from the one-process run:\n{g}\nvs\n{r}"
        );
    }
}

/// The job `service` is running now (its last "job started" not followed
/// by its end), if any.
fn running_on(stack: &Stack, service: &str) -> Option<(String, f64)> {
    let log = stack.log(service);
    let last = log.iter().rev().find(|l| l.text.contains("job started"))?;
    let id = last.job()?.to_string();
    let ended = log.iter().any(|l| {
        l.at >= last.at
            && l.job() == Some(id.as_str())
            && (l.text.contains("job finished") || l.text.contains("outcome dropped"))
    });
    (!ended).then_some((id, last.at))
}

/// Waits until `service` runs a job it started at most 0.3 s ago (so that
/// most of it is still to run), other than `not`; the job's id.
#[track_caller]
fn catch_mid_job(stack: &Stack, service: &str, not: &[&str]) -> String {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        if let Some((id, at)) = running_on(stack, service) {
            if now() - at < 0.3 && !not.contains(&id.as_str()) {
                return id;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("{service} was not seen starting a job within 60 s");
}

/// The first line at or after `after` in any worker's log that `pick` takes.
fn first_line(stack: &Stack, after: f64, pick: impl Fn(&Line) -> bool) -> Option<(String, Line)> {
    WORKERS
        .iter()
        .flat_map(|w| stack.log(w).into_iter().map(move |l| (w.to_string(), l)))
        .filter(|(_, l)| l.at >= after && pick(l))
        .min_by(|a, b| a.1.at.total_cmp(&b.1.at))
}

#[track_caller]
fn wait_line(
    stack: &Stack,
    after: f64,
    what: &str,
    pick: impl Fn(&Line) -> bool,
) -> (String, Line) {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        if let Some(found) = first_line(stack, after, &pick) {
            return found;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    panic!("{what}: no such line in the workers' logs within 60 s");
}

fn pg_ready(stack: &Stack) -> bool {
    docker_output(&[
        "exec",
        &stack.container("postgres"),
        "pg_isready",
        "-q",
        "-h",
        "127.0.0.1",
        "-U",
        "filament",
    ])
    .status
    .success()
}

#[test]
fn compose_scale_out_heals_every_fault_and_scales() {
    if !engine(
        "compose_scale_out_heals_every_fault_and_scales",
        &[IMAGE, "filament-postgres:15"],
    ) {
        return;
    }
    let began = Instant::now();

    // The reference: one process on redb, one core.
    let env = format!("FILAMENT_TOKEN={TOKEN}");
    let one = Container::serve(
        "one-process",
        &["--cpus", "1", "-e", &env],
        &["--workers", "1"],
    );
    let one_addr = one.published(8080);
    wait_ready(&one_addr, Duration::from_secs(30));
    let (_, one_end, one_secs) = run_sweep(&one_addr, "one process");
    let reference = results(&one_addr, &one_end);
    drop(one);
    let mut rates = vec![format!(
        "one process (redb, --workers 1, --cpus 1): {:.2} points/s ({POINTS} in {one_secs:.1} s)",
        POINTS as f64 / one_secs
    )];

    // The stack from nothing, the workers one by one.
    let stack = Stack {
        project: format!("filamenttest{}", std::process::id()),
    };
    let up = Instant::now();
    stack.up(&["api-1", "api-2"]);
    let api1 = stack.api("api-1");
    let api2 = stack.api("api-2");
    wait_ready(&api1, Duration::from_secs(60));
    wait_ready(&api2, Duration::from_secs(60));
    println!(
        "compose: PostgreSQL and two APIs ready {:.1} s after up",
        up.elapsed().as_secs_f64()
    );
    for n in 1..=3 {
        stack.up(&[WORKERS[n - 1]]);
        let (_, end, secs) = run_sweep(&api1, &format!("{n} worker containers"));
        check_same(&results(&api2, &end), &reference, &format!("{n} workers"));
        rates.push(format!(
            "{n} worker container(s) (--cpus 1 each) on PostgreSQL: {:.2} points/s ({POINTS} in {secs:.1} s)",
            POINTS as f64 / secs
        ));
    }

    // The fault run.
    let id = created(
        &call(&api1, "POST", "/v1/sweeps", Some(TOKEN), Some(&sweep())),
        "fault run: POST /v1/sweeps",
    );
    let polls: Arc<Mutex<Vec<Poll>>> = Arc::default();
    let stop = Arc::new(AtomicBool::new(false));
    let poller = {
        let (polls, stop, path) = (
            Arc::clone(&polls),
            Arc::clone(&stop),
            format!("/v1/sweeps/{id}"),
        );
        let addr = api2.clone();
        std::thread::spawn(move || {
            while !stop.load(Ordering::SeqCst) {
                let r = try_call(&addr, "GET", &path, Some(TOKEN), None).map(|a| a.status);
                polls
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push((now(), r));
                std::thread::sleep(Duration::from_millis(100));
            }
        })
    };
    let done = |addr: &str| -> u64 {
        try_call(addr, "GET", &format!("/v1/sweeps/{id}"), Some(TOKEN), None)
            .ok()
            .filter(|a| a.status == 200)
            .and_then(|a| a.json()["progress"]["done"].as_u64())
            .unwrap_or(0)
    };

    // 1. docker kill a worker mid-job.
    let killed_job = catch_mid_job(&stack, "worker-1", &[]);
    let t_kill = now();
    docker(&["kill", &stack.container("worker-1")]);
    let (by, reclaim) = wait_line(&stack, t_kill, "reclaim of the killed worker's job", |l| {
        l.job() == Some(killed_job.as_str()) && l.text.contains("job reclaimed")
    });
    assert!(
        by != "worker-1",
        "the killed worker's job was reclaimed by {by}"
    );
    let kill_heal = reclaim.at - (t_kill + LEASE);

    // 2. Disconnect a second worker mid-job for longer than its lease.
    let cut_job = catch_mid_job(&stack, "worker-2", &[&killed_job]);
    let t_cut = now();
    docker(&[
        "network",
        "disconnect",
        &stack.network(),
        &stack.container("worker-2"),
    ]);
    let (by, recut) = wait_line(
        &stack,
        t_cut,
        "reclaim of the disconnected worker's job",
        |l| l.job() == Some(cut_job.as_str()) && l.text.contains("job reclaimed"),
    );
    assert!(
        by != "worker-2",
        "the disconnected worker's job was reclaimed by {by}"
    );
    let cut_heal = recut.at - (t_cut + LEASE);
    std::thread::sleep(Duration::from_secs_f64(
        (t_cut + 2.0 * LEASE + 1.0 - now()).max(0.0),
    ));
    let cut_for = now() - t_cut;
    docker(&[
        "network",
        "connect",
        &stack.network(),
        &stack.container("worker-2"),
    ]);
    let (_, fenced) = wait_line(
        &stack,
        t_cut,
        "the disconnected worker's fenced write",
        |l| l.job() == Some(cut_job.as_str()) && l.text.contains("outcome dropped"),
    );

    // 3. docker restart PostgreSQL mid-sweep.
    let before = done(&api2);
    assert!(
        (before as usize) < POINTS,
        "points done before the database restart: {before} (make the points slower)"
    );
    let t_restart = now();
    docker(&["restart", "-t", "2", &stack.container("postgres")]);
    let mut down_answers = BTreeMap::<u16, usize>::new();
    while !pg_ready(&stack) {
        if let Ok(a) = try_call(
            &api2,
            "POST",
            "/v1/jobs",
            Some(TOKEN),
            Some(r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4}"#),
        ) {
            *down_answers.entry(a.status).or_default() += 1;
        }
        std::thread::sleep(Duration::from_millis(100));
        assert!(now() - t_restart < 60.0, "PostgreSQL not back within 60 s");
    }
    let t_db_back = now();
    let (_, first_claim) = wait_line(
        &stack,
        t_db_back,
        "first claim after the database is back",
        |l| l.text.contains("job started"),
    );
    let ready_again = wait_ready(&api2, Duration::from_secs(30));

    // 4. Stop one API while the client polls through the other.
    let t_api_stop = now();
    docker(&["stop", "-t", "10", &stack.container("api-1")]);
    let api_stop_secs = now() - t_api_stop;

    let end = poll(
        &api2,
        &format!("/v1/sweeps/{id}"),
        Some(TOKEN),
        Duration::from_secs(300),
        "fault run: sweep final",
        |s| is_final(status(s)),
    );
    stop.store(true, Ordering::SeqCst);
    let _ = poller.join();
    assert_eq!(status(&end), "succeeded", "fault run: {end}");
    check_same(&results(&api2, &end), &reference, "fault run");

    // Exactly once: one "job finished" per job across every worker's log.
    let ids = row_ids(&end);
    let logs: Vec<(String, Vec<Line>)> = WORKERS
        .iter()
        .map(|w| (w.to_string(), stack.log(w)))
        .collect();
    for jid in &ids {
        let finishes: Vec<&str> = logs
            .iter()
            .flat_map(|(w, ls)| {
                ls.iter()
                    .filter(|l| l.job() == Some(jid.as_str()) && l.text.contains("job finished"))
                    .map(move |_| w.as_str())
            })
            .collect();
        assert_eq!(
            finishes.len(),
            1,
            "job {jid} finished by {finishes:?}, expected exactly one worker"
        );
    }
    let cut_finished_by_w2 = logs.iter().any(|(w, ls)| {
        w == "worker-2"
            && ls
                .iter()
                .any(|l| l.job() == Some(cut_job.as_str()) && l.text.contains("job finished"))
    });
    assert!(
        !cut_finished_by_w2,
        "the disconnected worker stored its stale outcome of {cut_job}"
    );

    // The client through the other API: only 200 and 503, 503 only while
    // the database was down (or within 3 s of its return).
    let polls = polls.lock().unwrap_or_else(|p| p.into_inner()).clone();
    let mut seen = BTreeMap::<String, usize>::new();
    for (at, r) in &polls {
        let key = match r {
            Ok(s) => s.to_string(),
            Err(e) => format!("no answer: {e}"),
        };
        *seen.entry(key.clone()).or_default() += 1;
        match r {
            Ok(200) => {}
            Ok(503) => assert!(
                *at >= t_restart && *at <= t_db_back + ready_again.as_secs_f64() + 3.0,
                "a 503 at {:.1} s outside the database's restart ({:.1} to {:.1} s)",
                at - t_restart,
                0.0,
                t_db_back - t_restart
            ),
            _ => panic!(
                "the polling client got {key} at {:.1} s after the database restart",
                at - t_restart
            ),
        }
    }
    for s in down_answers.keys() {
        assert!(
            *s == 503 || *s == 202,
            "POST /v1/jobs while PostgreSQL restarted: {down_answers:?}"
        );
    }
    assert!(
        down_answers.contains_key(&503) || seen.contains_key("503"),
        "no 503 seen while PostgreSQL restarted (polls {seen:?}, posts {down_answers:?})"
    );

    println!(
        "--- compose scale-out: {:.0} s in all; load average at the end {}",
        began.elapsed().as_secs_f64(),
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    for r in &rates {
        println!("throughput: {r}");
    }
    println!(
        "kill: {killed_job} reclaimed by another worker {kill_heal:.2} s after its lease expired \
         (kill + {LEASE} s lease)"
    );
    println!(
        "partition: worker-2 cut off {cut_for:.1} s; {cut_job} reclaimed {cut_heal:.2} s after \
         the lease expired; its stale outcome fenced at +{:.1} s after the cut: {}",
        fenced.at - t_cut,
        fenced.text
    );
    println!(
        "database restart: PostgreSQL accepting again {:.2} s after docker restart; first claim \
         {:.2} s after that; /readyz 200 again within {:.2} s; POSTs while down: {down_answers:?}",
        t_db_back - t_restart,
        first_claim.at - t_db_back,
        ready_again.as_secs_f64()
    );
    println!(
        "api stop: docker stop api-1 took {api_stop_secs:.1} s; client through api-2: {seen:?}"
    );
}
