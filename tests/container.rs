//! The built image (`filament:latest`, from `deploy/build-image.sh` or
//! `docker build -t filament .`), run with `docker run` as a user runs it:
//!
//! - it runs as a non-root user;
//! - without `FILAMENT_TOKEN` it exits non-zero at once, saying how to give
//!   one;
//! - with a token its `HEALTHCHECK` turns `healthy`, and a job and a
//!   4-point sweep go through the published port (401 without the token);
//! - their results survive `docker restart` on the `/data` volume, identical
//!   as JSON text;
//! - `docker stop` drains: the process exits 0 within the drain time, and
//!   the job it was running goes back to the queue (the log says so) and
//!   succeeds once the container starts again;
//! - `filament --version` names the repository's commit (`git rev-parse
//!   --short HEAD`: build the image from the commit under test).
//!
//! Without a Docker engine or the image each test passes with a printed
//! note, unless `FILAMENT_REQUIRE_DOCKER` is set (CI), when it fails.

#[path = "support/docker.rs"]
mod docker;

use docker::*;
use std::time::{Duration, Instant};

const TOKEN: &str = "container-test-token";

/// About 0.1 s in the image on one core.
const SHORT_JOB: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 20, "steps_per_cycle": 100, "cycles": 6}"#;

/// About 6 s on one core (a tolerance no run meets: every one of its 60
/// cycles runs), so still running when the 2 s drain ends.
const LONG_JOB: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 60, "steps_per_cycle": 1000, "cycles": 60, "tolerance": 1e-14}"#;

const SWEEP: &str = r#"{"base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 20, "steps_per_cycle": 100, "cycles": 6}, "vary": {"sp": [2, 3, 4, 5]}}"#;

#[test]
fn runs_as_a_non_root_user() {
    if !engine("runs_as_a_non_root_user", &[IMAGE]) {
        return;
    }
    let user = docker(&["image", "inspect", "-f", "{{.Config.User}}", IMAGE]);
    assert!(
        !user.is_empty() && user != "root" && user != "0",
        "the image's USER: measured {user:?}, expected a non-root user"
    );
    let uid = docker(&["run", "--rm", "--entrypoint", "id", IMAGE, "-u"]);
    assert!(
        uid.parse::<u32>().is_ok_and(|u| u != 0),
        "id -u in the container: measured {uid:?}, expected a uid other than 0"
    );
}

#[test]
fn refuses_to_start_without_a_token_and_says_how() {
    if !engine("refuses_to_start_without_a_token_and_says_how", &[IMAGE]) {
        return;
    }
    let start = Instant::now();
    let out = docker_output(&["run", "--rm", IMAGE]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && start.elapsed() < Duration::from_secs(20),
        "docker run without FILAMENT_TOKEN: measured {} after {:?}, expected a failure at once",
        out.status,
        start.elapsed()
    );
    assert!(
        stderr.contains("FILAMENT_TOKEN") && stderr.contains("--allow-anonymous"),
        "its message: measured {stderr:?}, expected it to name FILAMENT_TOKEN and --allow-anonymous"
    );
}

#[test]
fn version_names_the_commit() {
    if !engine("version_names_the_commit", &[IMAGE]) {
        return;
    }
    let v = docker(&["run", "--rm", IMAGE, "--version"]);
    let commit = head_commit();
    assert!(
        !commit.is_empty() && v.contains(&commit),
        "filament --version in the image: measured {v:?}, expected it to name commit {commit} \
         (an image built from another commit: run deploy/build-image.sh)"
    );
}

/// Waits for a job to end; its JSON.
#[track_caller]
fn wait_job(addr: &str, id: &str, deadline: Duration) -> serde_json::Value {
    poll(
        addr,
        &format!("/v1/jobs/{id}"),
        Some(TOKEN),
        deadline,
        &format!("job {id} final"),
        |j| is_final(status(j)),
    )
}

#[test]
fn healthy_serves_a_job_and_a_sweep_and_keeps_them_over_a_restart() {
    if !engine(
        "healthy_serves_a_job_and_a_sweep_and_keeps_them_over_a_restart",
        &[IMAGE],
    ) {
        return;
    }
    let data = Volume::new("data");
    let mount = format!("{}:/data", data.name);
    let env = format!("FILAMENT_TOKEN={TOKEN}");
    let c = Container::run(
        "serve",
        &["-e", &env, "-v", &mount, "-p", "127.0.0.1::8080", IMAGE],
    );
    let took = c.wait_healthy(Duration::from_secs(60));
    println!("healthy {:.1} s after docker run", took.as_secs_f64());
    let addr = c.published(8080);

    let anon = call(&addr, "POST", "/v1/jobs", None, Some(SHORT_JOB));
    assert_eq!(
        anon.status, 401,
        "POST /v1/jobs without the token: {}",
        anon.body
    );
    let job = created(
        &call(&addr, "POST", "/v1/jobs", Some(TOKEN), Some(SHORT_JOB)),
        "POST /v1/jobs",
    );
    let sweep = created(
        &call(&addr, "POST", "/v1/sweeps", Some(TOKEN), Some(SWEEP)),
        "POST /v1/sweeps",
    );
    let job_end = wait_job(&addr, &job, Duration::from_secs(60));
    assert_eq!(status(&job_end), "succeeded", "{job_end}");
    let sweep_end = poll(
        &addr,
        &format!("/v1/sweeps/{sweep}"),
        Some(TOKEN),
        Duration::from_secs(60),
        "sweep final",
        |s| is_final(status(s)),
    );
    assert_eq!(status(&sweep_end), "succeeded", "{sweep_end}");
    let rows = sweep_end["rows"].as_array().cloned().unwrap_or_default();
    assert_eq!(rows.len(), 4, "rows of the 4-point sweep: {sweep_end}");
    // The records of the sweep's points and of the job, as text.
    let records = |addr: &str| -> Vec<String> {
        rows.iter()
            .map(|r| r["job_id"].as_str().unwrap_or_default().to_string())
            .chain([job.clone()])
            .map(|id| call(addr, "GET", &format!("/v1/jobs/{id}"), Some(TOKEN), None).body)
            .collect()
    };
    let before = records(&addr);

    docker(&["restart", &c.name]);
    c.wait_healthy(Duration::from_secs(60));
    let addr = c.published(8080);
    let after = records(&addr);
    assert_eq!(
        after, before,
        "the job records after docker restart (identical text)"
    );
    let again = call(
        &addr,
        "GET",
        &format!("/v1/sweeps/{sweep}"),
        Some(TOKEN),
        None,
    );
    assert_eq!(again.json(), sweep_end, "the sweep after docker restart");
}

#[test]
fn docker_stop_drains_and_the_job_runs_again() {
    if !engine("docker_stop_drains_and_the_job_runs_again", &[IMAGE]) {
        return;
    }
    let data = Volume::new("drain");
    let mount = format!("{}:/data", data.name);
    let env = format!("FILAMENT_TOKEN={TOKEN}");
    let drain = 2;
    let c = Container::serve(
        "drain",
        &["-e", &env, "-v", &mount],
        &["--workers", "1", "--drain-seconds", &drain.to_string()],
    );
    let addr = c.published(8080);
    wait_ready(&addr, Duration::from_secs(30));
    let job = created(
        &call(&addr, "POST", "/v1/jobs", Some(TOKEN), Some(LONG_JOB)),
        "POST /v1/jobs",
    );
    poll(
        &addr,
        &format!("/v1/jobs/{job}"),
        Some(TOKEN),
        Duration::from_secs(20),
        "job running",
        |j| status(j) == "running",
    );
    let start = Instant::now();
    // Docker's own grace (-t) is longer than the drain: the exit is the
    // process's own.
    docker(&["stop", "-t", "30", &c.name]);
    let took = start.elapsed();
    let code = c.inspect("{{.State.ExitCode}}");
    let logs = c.logs();
    assert_eq!(code, "0", "exit code after docker stop (logs: {logs})");
    assert!(
        took < Duration::from_secs(drain + 4),
        "docker stop took {took:?}, expected the drain time ({drain} s) and a little"
    );
    println!(
        "docker stop: exit 0 after {:.2} s (drain {drain} s)",
        took.as_secs_f64()
    );
    assert!(
        logs.contains("went back to the queue"),
        "the log after docker stop: measured {logs:?}, expected the running job back in the queue"
    );
    docker(&["start", &c.name]);
    let addr = c.published(8080);
    let end = wait_job(&addr, &job, Duration::from_secs(120));
    assert_eq!(
        status(&end),
        "succeeded",
        "the job after docker start: {end}"
    );
}
