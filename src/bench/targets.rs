//! The speed targets: whole `filament run` processes and sweeps through a
//! real `filament serve`, each on the scene a target names, measured side
//! by side in one run (docs/numerics.md, "Speed").
//!
//! Every row is a child process of this binary, so process start-up,
//! parsing and output count, as they do for a user. Wall times are medians;
//! the rows that take minutes run once.

use super::{median, table_head, Align, BenchError};
use crate::service::model::JobStatus;
use crate::sim::Estimated;
use std::fmt::Write;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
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
/// A torque given by the end angle, whose solve finds B in every run.
const TORQUE_60_SP4: &str =
    r#"{"drive": {"kind": "torque", "max_angle_deg": 60}, "sp": 4, "tolerance": 1e-2}"#;

/// The RPY scene of the targets: heave h0 0.1 at Sp 4, radius 0.03.
const RPY_SP4: &str = r#""drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "hydrodynamics": {"model": "rpy", "radius": 0.03}"#;

/// The RPY scene at `tolerance`, as a spec.
fn rpy_spec(tolerance: f64) -> String {
    format!(r#"{{{RPY_SP4}, "tolerance": {tolerance:e}}}"#)
}

/// What a `filament run` process answered, and how long it took.
struct Answer {
    seconds: f64,
    velocity: f64,
    /// The reported velocity's estimated relative error, when estimated.
    relative_error: Option<f64>,
    beads: u64,
    steps_per_cycle: u64,
}

/// This program's executable, to start `child` (`filament run` or `filament serve`).
fn exe(child: &'static str) -> Result<PathBuf, BenchError> {
    std::env::current_exe().map_err(|source| BenchError::CurrentExe { child, source })
}

/// Median wall time of `repeats` `filament run` processes on `spec`.
fn run_process(spec: &str, repeats: usize) -> Result<Answer, BenchError> {
    let child = format!("filament run on {spec}");
    let exe = exe("filament run")?;
    let path = std::env::temp_dir().join(format!("filament-target-{}.json", std::process::id()));
    std::fs::write(&path, spec).map_err(|source| BenchError::Write {
        path: path.clone(),
        source,
    })?;
    let runs = time_runs(&exe, &path, repeats, &child);
    let _ = std::fs::remove_file(&path);
    let (times, out) = runs?;
    let e: Estimated = serde_json::from_slice(&out).map_err(|source| BenchError::Json {
        from: child.clone(),
        source,
    })?;
    let velocity = e.run.cycle_averages.velocity;
    Ok(Answer {
        seconds: median(times),
        velocity,
        relative_error: e.error_estimate.map(|x| x.velocity / velocity.abs()),
        beads: e.run.numerics.beads as u64,
        steps_per_cycle: e.run.numerics.steps_per_cycle as u64,
    })
}

/// The wall times of `repeats` `filament run SPEC_FILE` processes, and
/// the last one's stdout; `child` names them in errors.
fn time_runs(
    exe: &Path,
    spec_file: &Path,
    repeats: usize,
    child: &str,
) -> Result<(Vec<f64>, Vec<u8>), BenchError> {
    let mut times = Vec::new();
    let mut out = Vec::new();
    for _ in 0..repeats {
        let t0 = Instant::now();
        let o = Command::new(exe)
            .arg("run")
            .arg(spec_file)
            .output()
            .map_err(|source| BenchError::Child {
                child: child.to_string(),
                source,
            })?;
        times.push(t0.elapsed().as_secs_f64());
        if !o.status.success() {
            return Err(BenchError::ChildFailed {
                child: child.to_string(),
                status: o.status,
                stderr: String::from_utf8_lossy(&o.stderr).trim().to_string(),
            });
        }
        out = o.stdout;
    }
    Ok((times, out))
}

/// A `filament serve` child on an ephemeral port with its own data folder.
struct Server {
    child: Child,
    base: String,
    data: PathBuf,
}

impl Server {
    fn start(workers: usize) -> Result<Server, BenchError> {
        const SERVE: &str = "filament serve";
        let failed = |source| BenchError::Child {
            child: SERVE.to_string(),
            source,
        };
        let data =
            std::env::temp_dir().join(format!("filament-bench-serve-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&data);
        let child = Command::new(exe(SERVE)?)
            .args(["serve", "--addr", "127.0.0.1:0", "--workers"])
            .arg(workers.to_string())
            .arg("--data")
            .arg(&data)
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .map_err(failed)?;
        // Kills the child on every return below.
        let mut server = Server {
            child,
            base: String::new(),
            data,
        };
        let stderr = server.child.stderr.take();
        let stderr = stderr.ok_or_else(|| failed(std::io::Error::other("no stderr pipe")))?;
        let mut reader = BufReader::new(stderr);
        let mut line = String::new();
        reader.read_line(&mut line).map_err(failed)?;
        // Keep reading its logs: a closed pipe would fail the server's writes.
        std::thread::spawn(move || std::io::copy(&mut reader, &mut std::io::sink()));
        server.base = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .ok_or_else(|| BenchError::NoAddress {
                line: line.trim_end().to_string(),
            })?
            .to_string();
        Ok(server)
    }

    /// Posts a sweep and waits until it has finished; the wall time from
    /// the request to the last point, and how many points succeeded.
    fn sweep(&self, body: &str) -> Result<(f64, usize), BenchError> {
        let t0 = Instant::now();
        let url = format!("{}/v1/sweeps", self.base);
        let created = ureq::post(&url)
            .header("Content-Type", "application/json")
            .send(body);
        let created: Created = read_json("POST", &url, created)?;
        let url = format!("{}/v1/sweeps/{}", self.base, created.id);
        loop {
            let s: SweepState = read_json("GET", &url, ureq::get(&url).call())?;
            if s.status.is_final() {
                let ok = s.rows.iter().filter(|r| r.status == JobStatus::Succeeded);
                return Ok((t0.elapsed().as_secs_f64(), ok.count()));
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

/// What the bench reads of `POST /v1/sweeps`.
#[derive(serde::Deserialize)]
struct Created {
    id: String,
}

/// What the bench reads of `GET /v1/sweeps/{id}`: its status and each
/// point's.
#[derive(serde::Deserialize)]
struct SweepState {
    status: JobStatus,
    rows: Vec<PointState>,
}

#[derive(serde::Deserialize)]
struct PointState {
    status: JobStatus,
}

/// The JSON body of the answer to `method url`, as `T`.
fn read_json<T: serde::de::DeserializeOwned>(
    method: &'static str,
    url: &str,
    response: Result<ureq::http::Response<ureq::Body>, ureq::Error>,
) -> Result<T, BenchError> {
    let http = |source| BenchError::Http {
        method,
        url: url.to_string(),
        source,
    };
    let text = response
        .map_err(http)?
        .body_mut()
        .read_to_string()
        .map_err(http)?;
    serde_json::from_str(&text).map_err(|source| BenchError::Json {
        from: format!("{method} {url}"),
        source,
    })
}

/// The 100-point sweep of the targets: Sp 1 to 16 (log), heave h0 0.1,
/// `hydrodynamics` (empty, or the member with its leading comma) added.
fn sweep_body(tolerance: f64, hydrodynamics: &str) -> String {
    format!(
        r#"{{"base": {{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": 4, "tolerance": {tolerance:e}{hydrodynamics}}},
            "vary": {{"sp": {{"from": 1, "to": 16, "steps": 100, "scale": "log"}}}}}}"#
    )
}

/// A wall time: in ms to two decimals below 0.1 s (the 5 ms target would
/// otherwise print as 0.004 or 0.006 s), else in s to three.
fn wall_time(seconds: f64) -> String {
    if seconds < 0.1 {
        format!("{:.2} ms", 1e3 * seconds)
    } else {
        format!("{seconds:.3} s")
    }
}

fn answer_row(out: &mut String, label: &str, a: &Answer, target: &str) {
    let err = a
        .relative_error
        .map_or("not estimated".into(), |e| format!("{:.2} %", 100.0 * e));
    writeln!(
        out,
        "| {label} | {} | {:.6e} | {err} | {} beads, {} steps/cycle | {target} |",
        wall_time(a.seconds),
        a.velocity,
        a.beads,
        a.steps_per_cycle
    )
    .ok();
}

/// The table of targets; `quick` leaves out the rows that take minutes.
pub fn table(out: &mut String, quick: bool) -> Result<(), BenchError> {
    use Align::{Left, Right};
    writeln!(out, "\n## Targets: whole processes, median wall time\n").ok();
    writeln!(
        out,
        "`target` is the speed goal the project set for the row; the bench measures, it does not judge.\n"
    )
    .ok();
    table_head(
        out,
        &[
            ("scene", Left),
            ("wall time", Right),
            ("velocity", Right),
            ("its estimated error", Right),
            ("resolution", Left),
            ("target", Left),
        ],
    );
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
            "<= 1.5 s",
        );
    }
    let torque = run_process(TORQUE_60_SP4, if quick { 1 } else { 5 })?;
    answer_row(
        out,
        "torque 60 degrees, Sp 4, tolerance 1e-2",
        &torque,
        "<= 11 ms",
    );
    let sp20 = run_process(SP20_TOL3, if quick { 1 } else { 3 })?;
    answer_row(
        out,
        "heave h0 0.25, Sp 20, tolerance 1e-3",
        &sp20,
        "<= 0.2 s",
    );
    let rpy = run_process(&rpy_spec(1e-2), if quick { 1 } else { 5 })?;
    answer_row(
        out,
        "RPY radius 0.03, heave h0 0.1, Sp 4, tolerance 1e-2",
        &rpy,
        "<= 0.3 s",
    );
    if !quick {
        let rpy3 = run_process(&rpy_spec(1e-3), 3)?;
        answer_row(
            out,
            "RPY radius 0.03, heave h0 0.1, Sp 4, tolerance 1e-3",
            &rpy3,
            "<= 3 s",
        );
    }
    writeln!(
        out,
        "\nPaper's integrator / ours: {:.0}x.",
        paper.seconds / ours.seconds
    )
    .ok();
    sweep_rows(out, quick)
}

fn sweep_rows(out: &mut String, quick: bool) -> Result<(), BenchError> {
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
    use Align::{Left, Right};
    table_head(
        out,
        &[
            ("drag law", Left),
            ("tolerance", Right),
            ("wall time", Right),
            ("points succeeded", Right),
            ("target", Left),
        ],
    );
    let server = Server::start(2)?;
    let mut rows: Vec<(&str, f64, &str)> = vec![("local", 1e-2, "<= 1 s")];
    if !quick {
        rows.extend([
            ("local", 1e-3, "<= 2 s"),
            ("RPY radius 0.03", 1e-2, "<= 15 s"),
        ]);
    }
    for (model, tol, target) in rows {
        let hydrodynamics = if model == "local" {
            ""
        } else {
            r#", "hydrodynamics": {"model": "rpy", "radius": 0.03}"#
        };
        let (wall, ok) = server.sweep(&sweep_body(tol, hydrodynamics))?;
        writeln!(
            out,
            "| {model} | {tol:e} | {wall:.2} s | {ok} / 100 | {target} |"
        )
        .ok();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::wall_time;

    #[test]
    fn short_wall_times_print_in_milliseconds() {
        assert_eq!(wall_time(0.003_754), "3.75 ms");
        assert_eq!(wall_time(0.0996), "99.60 ms");
        assert_eq!(wall_time(0.157), "0.157 s");
        assert_eq!(wall_time(2.5704), "2.570 s");
    }
}
