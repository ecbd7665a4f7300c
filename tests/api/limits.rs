//! Behaviour checked: the service's limits. A job whose estimated cost
//! beads x steps_per_cycle x cycles is above `--max-cost` is 422
//! `too_costly` naming `beads`, with the estimate and the cap in the
//! message, and one exactly at the cap is accepted; a sweep with one point
//! above it is 422 `too_costly` naming `base.beads` and creates no job; the
//! default cap (1e11) refuses the largest spec the model allows. A time
//! series whose samples_per_cycle x cycles is above `--max-samples` is 422
//! naming `outputs.time_series.samples_per_cycle` (`base.` for a sweep).
//! `filament --help` lists every serve flag with its default, and a bad
//! flag value stops `filament serve` with a message naming the flag.
//! (Body size, queue length and sweep points are in `errors.rs` and
//! `sweep.rs`.)

use crate::helpers::*;
use serde_json::json;
use std::process::Command;

fn spec(beads: u64, steps: u64, cycles: u64) -> serde_json::Value {
    json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": beads,
           "steps_per_cycle": steps, "cycles": cycles, "error_estimate": false})
}

#[track_caller]
fn no_jobs(server: &Server, what: &str) {
    check_eq(
        &format!("jobs after {what}"),
        &server.get("/v1/jobs").json()["jobs"],
        &json!([]),
    );
}

#[test]
fn cost_above_max_cost_is_too_costly() {
    let dir = TempDir::new("max-cost");
    let server = spawn_server(dir.path(), &["--max-cost", "1e6"]);
    // 100 x 100 x 101 = 1.01e6 > 1e6.
    let r = server.post("/v1/jobs", &spec(100, 100, 101).to_string());
    let e = check_error(&r, 422, "too_costly", Some("beads"));
    let msg = e["message"].as_str().unwrap_or_default();
    check(
        msg.contains("1.01e6") && msg.contains("1e6") && msg.contains("--max-cost"),
        "message of the too_costly job",
        msg,
        "the estimate 1.01e6, the cap 1e6 and the flag --max-cost",
    );
    no_jobs(&server, "a too costly job");
    // Exactly at the cap is allowed.
    let id = submit_job(&server, &spec(100, 100, 100).to_string());
    let j = wait_for_job(&server, &id, DEADLINE);
    check_eq(
        "status of the job at the cap",
        j["status"].as_str(),
        Some("succeeded"),
    );

    // A sweep is checked point by point: with beads left to the default
    // (120 (1 + 0.3 sp)), sp 30 gives 1000 beads x 100 x 20 = 2e6.
    let sweep = json!({"base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0,
                                "steps_per_cycle": 100, "cycles": 20},
                       "vary": {"sp": [1.0, 30.0]}});
    let dir2 = TempDir::new("max-cost-sweep");
    let server2 = spawn_server(dir2.path(), &["--max-cost", "1e6"]);
    let e = check_error(
        &server2.post("/v1/sweeps", &sweep.to_string()),
        422,
        "too_costly",
        Some("base.beads"),
    );
    let msg = e["message"].as_str().unwrap_or_default();
    check(
        msg.contains("1000 x 100 x 20") && msg.contains("2e6"),
        "message of the too_costly sweep",
        msg,
        "the point's factors 1000 x 100 x 20 and the estimate 2e6",
    );
    no_jobs(&server2, "a too costly sweep");
}

#[test]
fn default_max_cost_refuses_the_largest_spec() {
    let dir = TempDir::new("max-cost-default");
    let server = spawn_server(dir.path(), &[]);
    let e = check_error(
        &server.post("/v1/jobs", &spec(2000, 1_000_000, 100_000).to_string()),
        422,
        "too_costly",
        Some("beads"),
    );
    let msg = e["message"].as_str().unwrap_or_default();
    check(
        msg.contains("2e14") && msg.contains("1e11"),
        "message of the too_costly job under the default cap",
        msg,
        "the estimate 2e14 and the default cap 1e11",
    );
    no_jobs(&server, "a too costly job");
}

#[test]
fn samples_above_max_samples_are_refused() {
    let dir = TempDir::new("max-samples");
    let server = spawn_server(dir.path(), &["--max-samples", "1000"]);
    let with_samples = |cycles: u64| {
        let mut s = spec(20, 50, cycles);
        s["outputs"] = json!({"time_series": {"samples_per_cycle": 10}});
        s
    };
    let e = check_error(
        &server.post("/v1/jobs", &with_samples(101).to_string()),
        422,
        "invalid_field",
        Some("outputs.time_series.samples_per_cycle"),
    );
    let msg = e["message"].as_str().unwrap_or_default();
    check(
        msg.contains("1.01e3") && msg.contains("--max-samples"),
        "message of the refused time series",
        msg,
        "the count 1.01e3 and the flag --max-samples",
    );
    let sweep = json!({"base": with_samples(101), "vary": {"sp": [2.0, 3.0]}});
    check_error(
        &server.post("/v1/sweeps", &sweep.to_string()),
        422,
        "invalid_field",
        Some("base.outputs.time_series.samples_per_cycle"),
    );
    no_jobs(&server, "refused time series");
    let id = submit_job(&server, &with_samples(100).to_string());
    let j = wait_for_job(&server, &id, DEADLINE);
    check_eq(
        "status of the job at the sample cap",
        j["status"].as_str(),
        Some("succeeded"),
    );
}

#[test]
fn help_lists_every_serve_flag_with_its_default() {
    let out = Command::new(BIN)
        .args(["serve", "--help"])
        .env_remove("FILAMENT_TOKEN")
        .output()
        .expect("run filament serve --help");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    // Each flag, then its default within the flag's own entry.
    for (flag, default) in [
        ("--max-queue", "[default: 10000]"),
        ("--max-sweep-points", "[default: 2000]"),
        ("--max-body-bytes", "[default: 1048576]"),
        ("--max-cost", "[default: 1e11]"),
        ("--max-samples", "[default: 1e6]"),
        ("--token", "[env: FILAMENT_TOKEN]"),
        ("--cors-origin", "no CORS"),
        ("--drain-seconds", "[default: 30]"),
    ] {
        let entry = text
            .split("\n      --")
            .find(|e| e.starts_with(flag.trim_start_matches('-')))
            .unwrap_or("");
        check(
            entry.contains(default),
            "filament serve --help",
            &text,
            &format!("{flag} with {default:?}"),
        );
    }
    for (args, flag) in [
        (&["--max-cost", "0"][..], "--max-cost"),
        (&["--max-samples", "lots"][..], "--max-samples"),
        (&["--max-cost", "inf"][..], "--max-cost"),
        (&["--token", ""][..], "--token"),
        (&["--cors-origin", "example.test/x"][..], "--cors-origin"),
        (&["--drain-seconds", "-1"][..], "--drain-seconds"),
    ] {
        let out = Command::new(BIN)
            .arg("serve")
            .args(args)
            .env_remove("FILAMENT_TOKEN")
            .output()
            .expect("run filament serve");
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        check(
            !out.status.success() && err.contains(flag),
            &format!("filament serve {args:?}"),
            (out.status, &err),
            &format!("a failure naming {flag}"),
        );
    }
}

/// An RPY bead-step costs more than a local one (a dense step, 833 local
/// bead-steps at 1000 beads): under a cap of 1e10 the thinnest filament's
/// default spec (radius 0.001, 1000 beads, about 40 s a cycle here) is
/// refused naming the RPY factor, and the same resolution with local drag
/// passes (sweep dry runs).
#[test]
fn an_rpy_job_counts_its_dense_step_against_the_cap() {
    let dir = TempDir::new("max-cost-rpy");
    let server = spawn_server(dir.path(), &["--max-cost", "1e10"]);
    let dry = |base: serde_json::Value| {
        let body = json!({"base": base, "vary": {"sp": [4]}});
        let r = server.post("/v1/sweeps?dry_run=true", &body.to_string());
        check_eq("status of the dry run", r.status, 200);
        r.json()
    };
    let rpy = dry(
        json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4,
                         "hydrodynamics": {"model": "rpy", "radius": 0.001}}),
    );
    check_eq(
        "the RPY dry run's code",
        rpy["error"]["code"].as_str(),
        Some("too_costly"),
    );
    let msg = rpy["error"]["message"].as_str().unwrap_or_default();
    check(
        msg.contains("RPY") && msg.contains("1000 x 200 x 400"),
        "message of the too costly RPY job",
        msg,
        "the RPY factor and 1000 beads x 200 steps x 400 cycles",
    );
    let local = dry(json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 1000}));
    check_eq(
        "the same beads with local drag",
        local["valid"].as_bool(),
        Some(true),
    );
    no_jobs(&server, "dry runs");
}
