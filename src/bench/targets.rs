//! The speed targets: whole `filament run` processes and sweeps through a
//! real `filament serve`, each on the scene a target names, measured side
//! by side in one run (docs/numerics.md, "Speed").
//!
//! Every row is a child process of this binary, so process start-up,
//! parsing and output count, as they do for a user. Wall times are medians;
//! the rows that take minutes run once.

use super::median;
use serde_json::Value;
use std::fmt::Write;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The issue's first scene: heave h0 0.1 at Sp 4 to 1 %.
const SP4_TOL2: &str =
    r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "tolerance": 1e-2}"#;
/// The paper's integrator at 40 beads on the same scene (its own model).
const PAPER_40: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 40, "integrator": "paper", "error_estimate": false}"#;
/// The hard corner of the paper's experiments.
const HARD_CORNER: &str =
    r#"{"drive": {"kind": "heave", "amplitude": 0.5}, "sp": 30, "tolerance": 1e-2}"#;
const SP20_TOL3: &str =
    r#"{"drive": {"kind": "heave", "amplitude": 0.25}, "sp": 20, "tolerance": 1e-3}"#;

/// What a `filament run` process answered, and how long it took.
struct Answer {
    seconds: f64,
    velocity: f64,
    /// The reported velocity's estimated relative error, when estimated.
    relative_error: Option<f64>,
    beads: u64,
    steps_per_cycle: u64,
}

fn field(v: &Value, path: &[&str]) -> Option<f64> {
    path.iter().try_fold(v, |v, k| v.get(k))?.as_f64()
}

/// Median wall time of `repeats` `filament run` processes on `spec`.
fn run_process(spec: &str, repeats: usize) -> Result<Answer, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let path = std::env::temp_dir().join(format!("filament-target-{}.json", std::process::id()));
    std::fs::write(&path, spec).map_err(|e| e.to_string())?;
    let mut times = Vec::new();
    let mut out = Vec::new();
    for _ in 0..repeats {
        let t0 = Instant::now();
        let o = Command::new(&exe)
            .arg("run")
            .arg(&path)
            .output()
            .map_err(|e| e.to_string())?;
        times.push(t0.elapsed().as_secs_f64());
        if !o.status.success() {
            return Err(String::from_utf8_lossy(&o.stderr).into_owned());
        }
        out = o.stdout;
    }
    let _ = std::fs::remove_file(&path);
    let v: Value = serde_json::from_slice(&out).map_err(|e| e.to_string())?;
    let velocity = field(&v, &["cycle_averages", "velocity"]).ok_or("no velocity")?;
    let count = |k: &str| v["numerics"][k].as_u64().unwrap_or(0);
    Ok(Answer {
        seconds: median(times),
        velocity,
        relative_error: field(&v, &["error_estimate", "velocity"]).map(|e| e / velocity.abs()),
        beads: count("beads"),
        steps_per_cycle: count("steps_per_cycle"),
    })
}

/// A `filament serve` child on an ephemeral port with its own data folder.
struct Server {
    child: Child,
    base: String,
    data: std::path::PathBuf,
}

impl Server {
    fn start(workers: usize) -> Result<Server, String> {
        let exe = std::env::current_exe().map_err(|e| e.to_string())?;
        let data =
            std::env::temp_dir().join(format!("filament-bench-serve-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&data);
        let mut child = Command::new(exe)
            .args(["serve", "--addr", "127.0.0.1:0", "--workers"])
            .arg(workers.to_string())
            .arg("--data")
            .arg(&data)
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .map_err(|e| e.to_string())?;
        let stderr = child.stderr.take().ok_or("no stderr")?;
        let mut reader = BufReader::new(stderr);
        let mut line = String::new();
        reader.read_line(&mut line).map_err(|e| e.to_string())?;
        // Keep reading its logs: a closed pipe would fail the server's writes.
        std::thread::spawn(move || std::io::copy(&mut reader, &mut std::io::sink()));
        let base = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .ok_or_else(|| format!("serve did not say where it listens: {line}"))?
            .to_string();
        Ok(Server { child, base, data })
    }

    /// Posts a sweep and waits until it has finished; the wall time from
    /// the request to the last point, and how many points succeeded.
    fn sweep(&self, body: &str) -> Result<(f64, usize), String> {
        let t0 = Instant::now();
        let mut created = ureq::post(&format!("{}/v1/sweeps", self.base))
            .header("Content-Type", "application/json")
            .send(body)
            .map_err(|e| e.to_string())?;
        let v: Value = read_json(created.body_mut())?;
        let id = v["id"].as_str().ok_or("no sweep id")?.to_string();
        loop {
            let mut r = ureq::get(&format!("{}/v1/sweeps/{id}", self.base))
                .call()
                .map_err(|e| e.to_string())?;
            let s: Value = read_json(r.body_mut())?;
            let status = s["status"].as_str().unwrap_or("");
            if matches!(status, "succeeded" | "failed" | "cancelled") {
                let ok = s["rows"].as_array().map_or(0, |rows| {
                    rows.iter().filter(|r| r["status"] == "succeeded").count()
                });
                return Ok((t0.elapsed().as_secs_f64(), ok));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.data);
    }
}

fn read_json(body: &mut ureq::Body) -> Result<Value, String> {
    let text = body.read_to_string().map_err(|e| e.to_string())?;
    serde_json::from_str(&text).map_err(|e| e.to_string())
}

/// The 100-point sweep of the targets: Sp 1 to 16 (log), heave h0 0.1.
fn sweep_body(tolerance: f64) -> String {
    format!(
        r#"{{"base": {{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": 4, "tolerance": {tolerance:e}}},
            "vary": {{"sp": {{"from": 1, "to": 16, "steps": 100, "scale": "log"}}}}}}"#
    )
}

fn answer_row(out: &mut String, label: &str, a: &Answer, target: &str) {
    let err = a
        .relative_error
        .map_or("not estimated".into(), |e| format!("{:.2} %", 100.0 * e));
    writeln!(
        out,
        "| {label} | {:.3} s | {:.6e} | {err} | {} beads, {} steps/cycle | {target} |",
        a.seconds, a.velocity, a.beads, a.steps_per_cycle
    )
    .ok();
}

/// The table of targets; `quick` leaves out the rows that take minutes.
pub fn table(out: &mut String, quick: bool) -> Result<(), String> {
    writeln!(out, "\n## Targets: whole processes, median wall time\n").ok();
    writeln!(
        out,
        "| scene | wall time | velocity | its estimated error | resolution | target |"
    )
    .ok();
    writeln!(out, "|---|---:|---:|---:|---|---|").ok();
    let ours = run_process(SP4_TOL2, 9)?;
    answer_row(
        out,
        "`filament run` heave h0 0.1, Sp 4, tolerance 1e-2",
        &ours,
        "<= 5 ms",
    );
    let paper = run_process(PAPER_40, if quick { 1 } else { 3 })?;
    answer_row(
        out,
        "paper's integrator, 40 beads, same scene",
        &paper,
        ">= 250x ours",
    );
    let corner = (!quick).then(|| run_process(HARD_CORNER, 1)).transpose()?;
    if let Some(c) = &corner {
        answer_row(
            out,
            "hard corner: heave h0 0.5, Sp 30, tolerance 1e-2",
            c,
            "<= 5 s",
        );
    }
    let sp20 = run_process(SP20_TOL3, if quick { 1 } else { 3 })?;
    answer_row(
        out,
        "heave h0 0.25, Sp 20, tolerance 1e-3",
        &sp20,
        "<= 0.2 s",
    );
    writeln!(
        out,
        "\nPaper's integrator / ours: {:.0}x.",
        paper.seconds / ours.seconds
    )
    .ok();
    sweep_rows(out, quick)
}

fn sweep_rows(out: &mut String, quick: bool) -> Result<(), String> {
    writeln!(
        out,
        "\n## Targets: a 100-point sweep through `filament serve --workers 2`\n"
    )
    .ok();
    writeln!(
        out,
        "Sp 1 to 16 (log), heave h0 0.1; wall time from the POST to the last point.\n"
    )
    .ok();
    writeln!(out, "| tolerance | wall time | points succeeded | target |").ok();
    writeln!(out, "|---:|---:|---:|---|").ok();
    let server = Server::start(2)?;
    let tolerances: &[(f64, &str)] = if quick {
        &[(1e-2, "<= 1 s")]
    } else {
        &[(1e-2, "<= 1 s"), (1e-3, "<= 4 s")]
    };
    for &(tol, target) in tolerances {
        let (wall, ok) = server.sweep(&sweep_body(tol))?;
        writeln!(out, "| {tol:e} | {wall:.2} s | {ok} / 100 | {target} |").ok();
    }
    Ok(())
}
