//! Behaviour checked: a sweep over sp x drag_ratio (8 points) answers 202,
//! ends "succeeded" with progress {done: 8, total: 8}, and its CSV (by
//! `?format=csv` and by `Accept: text/csv`) has the documented header and
//! one 23-cell row per point in expansion order (drag_ratio fastest); each
//! row's averages are exactly (as f64 parsed from the text) those of its job
//! at `GET /v1/jobs/{job_id}`, and agree to 1e-12 relative with a separate
//! single job of the same point's spec. A sweep with an invalid point is 422
//! naming `vary.amplitude`; one over `--max-sweep-points` is 422
//! `too_many_points`; neither creates any job. The error-estimate cells
//! are bit-identical to the job's `error_estimate`; a failed point's
//! `error_code` and `error_message` (quoted as RFC 4180 says) are its
//! job's error.

use crate::helpers::*;
use serde_json::{json, Value};

const HEADER: &str = "index,job_id,status,sp,amplitude,max_angle_deg,drag_ratio,velocity,velocity_x,velocity_y,axis_angle,power,efficiency,cycles_run,converged,error_code,error_message,velocity_error,power_error,efficiency_error,reported,model,radius";

/// The cells of one CSV line, RFC 4180 quotes removed (an error message
/// may hold commas and quotes).
fn cells(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        let cur = out.last_mut().expect("one cell at least");
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            _ => cur.push(c),
        }
    }
    out
}

fn base() -> serde_json::Value {
    json!({"drive": {"kind": "heave", "amplitude": 0.05}, "beads": 30, "steps_per_cycle": 100, "cycles": 30, "sp": 4.0})
}

/// Parses the CSV into rows of cells, checking the header and cell counts.
#[track_caller]
fn csv_rows(text: &str, how: &str, count: usize) -> Vec<Vec<String>> {
    let mut lines = text.lines();
    check_eq(&format!("CSV header ({how})"), lines.next(), Some(HEADER));
    let rows: Vec<Vec<String>> = lines.filter(|l| !l.is_empty()).map(cells).collect();
    check_eq(&format!("CSV data rows ({how})"), rows.len(), count);
    for (i, r) in rows.iter().enumerate() {
        check_eq(&format!("cells in CSV row {i} ({how}): {r:?}"), r.len(), 23);
    }
    rows
}

#[track_caller]
fn num(cell: &str, what: &str) -> f64 {
    cell.parse()
        .unwrap_or_else(|_| panic!("{what}: measured {cell:?}, expected a number"))
}

#[test]
fn sweep_csv_matches_its_jobs_and_single_runs() {
    let dir = TempDir::new("sweep");
    let server = spawn_server(dir.path(), &[]);
    let sweep = json!({"base": base(), "vary": {"sp": [1.5, 2, 3, 4], "drag_ratio": [1.5, 2.0]}});
    let id = submit_sweep(&server, &sweep.to_string());
    let done = wait_for_sweep(&server, &id, DEADLINE);
    check_eq("sweep status", done["status"].as_str(), Some("succeeded"));
    check_eq(
        "sweep progress",
        &done["progress"],
        &json!({"done": 8, "total": 8}),
    );

    let by_query = server.get(&format!("/v1/sweeps/{id}?format=csv"));
    let by_accept = server.request(
        "GET",
        &format!("/v1/sweeps/{id}"),
        &[("Accept", "text/csv")],
        None,
    );
    for (r, how) in [(&by_query, "?format=csv"), (&by_accept, "Accept: text/csv")] {
        check_eq(&format!("status of the CSV GET ({how})"), r.status, 200);
        let ct = r.header("content-type").unwrap_or_default();
        check(
            ct.starts_with("text/csv"),
            &format!("content-type ({how})"),
            ct,
            "text/csv",
        );
    }
    check_eq(
        "CSV by Accept vs by ?format=csv",
        by_accept.text(),
        by_query.text(),
    );
    csv_rows(&by_accept.text(), "Accept: text/csv", 8);
    let rows = csv_rows(&by_query.text(), "?format=csv", 8);

    let expected_points: Vec<(f64, f64)> = [1.5, 2.0, 3.0, 4.0]
        .iter()
        .flat_map(|&sp| [(sp, 1.5), (sp, 2.0)])
        .collect();
    let mut singles = Vec::new();
    for (i, (row, &(sp, ratio))) in rows.iter().zip(&expected_points).enumerate() {
        check_eq(
            &format!("row {i} index"),
            row[0].as_str(),
            i.to_string().as_str(),
        );
        check_eq(&format!("row {i} status"), row[2].as_str(), "succeeded");
        check_eq(&format!("row {i} sp"), num(&row[3], "sp"), sp);
        check_eq(
            &format!("row {i} amplitude"),
            num(&row[4], "amplitude"),
            0.05,
        );
        check_eq(
            &format!("row {i} max_angle_deg (heave)"),
            row[5].as_str(),
            "",
        );
        check_eq(
            &format!("row {i} drag_ratio"),
            num(&row[6], "drag_ratio"),
            ratio,
        );

        // The row's job, with numbers compared from their text.
        let job_id = &row[1];
        let r = server.get(&format!("/v1/jobs/{job_id}"));
        check_eq(&format!("GET /v1/jobs/{job_id} status"), r.status, 200);
        let job = r.json();
        check_eq(
            &format!("row {i} job status"),
            job.at(&["status"]).as_str(),
            Some("succeeded"),
        );
        check_eq(
            &format!("row {i} job sweep_id"),
            job.at(&["sweep_id"]).as_str(),
            Some(id.as_str()),
        );
        check_eq(
            &format!("row {i} job spec.sp"),
            job.at(&["spec", "sp"]).f64(),
            sp,
        );
        check_eq(
            &format!("row {i} job spec.drag_ratio"),
            job.at(&["spec", "drag_ratio"]).f64(),
            ratio,
        );
        let avg = job.at(&["result", "cycle_averages"]);
        for (col, key) in [
            (7, "velocity"),
            (8, "velocity_x"),
            (9, "velocity_y"),
            (10, "axis_angle"),
            (11, "power"),
            (12, "efficiency"),
        ] {
            let (m, e) = (num(&row[col], key), avg.at(&[key]).f64());
            check(
                m.to_bits() == e.to_bits(),
                &format!("row {i} {key}: CSV vs its job's cycle_averages"),
                m,
                &format!("{e:e} (bit-identical)"),
            );
        }
        check_eq(
            &format!("row {i} cycles_run: CSV vs job"),
            row[13].as_str(),
            match avg.at(&["cycles_run"]) {
                Value::Number(n) => n.to_string(),
                other => panic!("cycles_run: measured {other:?}, expected a number"),
            }
            .as_str(),
        );
        check_eq(
            &format!("row {i} converged: CSV vs job"),
            row[14].as_str(),
            match avg.at(&["converged"]) {
                Value::Bool(true) => "true",
                Value::Bool(false) => "false",
                other => panic!("converged: measured {other:?}, expected a boolean"),
            },
        );
        check_eq(
            &format!("row {i} error_code, error_message (succeeded)"),
            (row[15].as_str(), row[16].as_str()),
            ("", ""),
        );
        let est = job.at(&["result", "error_estimate"]);
        for (col, key) in [(17, "velocity"), (18, "power"), (19, "efficiency")] {
            let (m, e) = (num(&row[col], key), est.at(&[key]).f64());
            check(
                m.to_bits() == e.to_bits() && m > 0.0,
                &format!("row {i} {key}_error: CSV vs its job's error_estimate"),
                m,
                &format!("{e:e} (bit-identical, > 0)"),
            );
        }
        check_eq(
            &format!("row {i} reported: CSV vs job"),
            Some(row[20].as_str()),
            est.at(&["reported"]).as_str(),
        );

        let mut spec = base();
        spec["sp"] = json!(sp);
        spec["drag_ratio"] = json!(ratio);
        singles.push(submit_job(&server, &spec.to_string()));
    }

    for (i, (row, single)) in rows.iter().zip(&singles).enumerate() {
        let j = wait_for_job(&server, single, DEADLINE);
        check_eq(
            &format!("single job {i} status"),
            j["status"].as_str(),
            Some("succeeded"),
        );
        let job = server.get(&format!("/v1/jobs/{single}")).json();
        let avg = job.at(&["result", "cycle_averages"]);
        for (col, key) in [(7, "velocity"), (11, "power")] {
            let (m, e) = (num(&row[col], key), avg.at(&[key]).f64());
            let rel = (m - e).abs() / e.abs();
            check(
                rel <= 1e-12,
                &format!("row {i} {key}: sweep point vs single job (relative difference {rel:e})"),
                m,
                &format!("{e:e} within 1e-12 relative"),
            );
        }
    }
}

#[test]
fn invalid_and_oversized_sweeps_are_rejected() {
    let dir = TempDir::new("sweep-invalid");
    let server = spawn_server(dir.path(), &["--max-sweep-points", "5"]);

    let bad_point = json!({"base": base(), "vary": {"amplitude": [0.1, -0.2]}});
    let r = server.post("/v1/sweeps", &bad_point.to_string());
    check_error(&r, 422, "invalid_field", Some("vary.amplitude"));

    let too_many =
        json!({"base": base(), "vary": {"sp": [1.5, 2, 3, 4], "drag_ratio": [1.5, 2.0]}});
    let r = server.post("/v1/sweeps", &too_many.to_string());
    check_error(&r, 422, "too_many_points", None);

    let jobs = server.get("/v1/jobs").json();
    check_eq("jobs created by rejected sweeps", &jobs["jobs"], &json!([]));
}

#[test]
fn failed_points_say_why_in_the_csv() {
    let dir = TempDir::new("sweep-failed");
    let server = spawn_server(dir.path(), &[]);
    // Fails in each run's first steps: a torque of 1e4 k/L at 4 steps per
    // cycle does not converge.
    let base = json!({"drive": {"kind": "torque", "amplitude": 10000}, "sp": 4.0, "beads": 100,
                      "steps_per_cycle": 4, "cycles": 3, "error_estimate": false});
    let sweep = json!({"base": base, "vary": {"sp": [3, 4]}});
    let id = submit_sweep(&server, &sweep.to_string());
    let done = wait_for_sweep(&server, &id, DEADLINE);
    check_eq("sweep status", done["status"].as_str(), Some("failed"));
    let r = server.get(&format!("/v1/sweeps/{id}?format=csv"));
    check_eq("status of the CSV GET", r.status, 200);
    let rows = csv_rows(&r.text(), "failed points", 2);
    for (i, row) in rows.iter().enumerate() {
        let job = server.get(&format!("/v1/jobs/{}", row[1])).json();
        check_eq(&format!("row {i} status"), row[2].as_str(), "failed");
        check_eq(
            &format!("row {i} error_code"),
            Some(row[15].as_str()),
            job["error"]["code"].as_str(),
        );
        check_eq(
            &format!("row {i} error_code is the cause"),
            row[15].as_str(),
            "no_convergence",
        );
        check_eq(
            &format!("row {i} error_message"),
            Some(row[16].as_str()),
            job["error"]["message"].as_str(),
        );
        check(
            row[16].contains("did not converge at t = "),
            &format!("row {i} error_message says what failed and when"),
            &row[16],
            "the solve that did not converge and its time",
        );
        check_eq(
            &format!("row {i} averages and estimates of a failed point"),
            row[7..15].iter().chain(&row[17..21]).all(String::is_empty),
            true,
        );
        check_eq(&format!("row {i} model"), row[21].as_str(), "local");
    }
}

/// A sweep over the RPY radius: the CSV's `model` and `radius` columns
/// say what each point ran, its `drag_ratio` is the local counterpart's
/// gamma(a) that the job's `hydrodynamics` block gives, and the radius
/// changes the swimming (a thicker filament, a different velocity).
#[test]
fn an_rpy_sweep_over_the_radius_says_so_in_its_rows() {
    let dir = TempDir::new("sweep-rpy");
    let server = spawn_server(dir.path(), &[]);
    let base = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 21,
        "steps_per_cycle": 40, "cycles": 3, "error_estimate": false,
        "hydrodynamics": {"model": "rpy", "radius": 0.03}});
    let sweep = json!({"base": base, "vary": {"radius": [0.02, 0.05]}});
    let id = submit_sweep(&server, &sweep.to_string());
    let done = wait_for_sweep(&server, &id, DEADLINE);
    check_eq(
        "RPY sweep status",
        done["status"].as_str(),
        Some("succeeded"),
    );
    let rows = csv_rows(
        &server.get(&format!("/v1/sweeps/{id}?format=csv")).text(),
        "RPY sweep",
        2,
    );
    let mut velocities = Vec::new();
    for (row, radius) in rows.iter().zip([0.02, 0.05]) {
        check_eq("the model column", row[21].as_str(), "rpy");
        check_eq("the radius column", num(&row[22], "radius"), radius);
        let job = server.get(&format!("/v1/jobs/{}", row[1])).json();
        let h = job.at(&["result", "hydrodynamics"]);
        check_eq("the job's model", h["model"].as_str(), Some("rpy"));
        check_eq("the job's radius", h["radius"].as_f64(), Some(radius));
        check_eq(
            "drag_ratio is the job's local_drag_ratio",
            Some(num(&row[6], "drag_ratio")),
            h["local_drag_ratio"].as_f64(),
        );
        velocities.push(num(&row[7], "velocity"));
    }
    check(
        velocities.iter().all(|v| *v < 0.0) && (velocities[0] - velocities[1]).abs() > 1e-5,
        "velocities at a = 0.02 and 0.05",
        &velocities,
        "both negative (towards the driven end) and different",
    );
}
