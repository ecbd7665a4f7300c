//! What the command-line subcommands do, apart from parsing arguments
//! (the grammar is in [`args`]).
//!
//! Each returns the text to print on stdout, or a one-line message naming
//! the field or the cause for stderr.

pub mod args;
pub mod logging;
pub mod progress;

use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind};
use crate::sim::{solve, Scene};
use args::{BenchStudy, Cli, Command};
use std::io::Read;

/// Runs the parsed command line: sets up logging, then the subcommand.
pub fn execute(cli: &Cli) -> Result<String, String> {
    let default_level = match cli.command {
        // The program's own events at info; libraries' (tokio_postgres
        // reports server NOTICEs at info) only from warn, so that the
        // "listening on" line stays the first on stderr.
        Command::Serve(_) | Command::Worker(_) => "warn,filament=info",
        _ => "warn",
    };
    logging::init(&cli.log, default_level)?;
    match &cli.command {
        Command::Serve(s) => {
            crate::service::serve(s.config()?)?;
            Ok(String::new())
        }
        Command::Worker(w) => {
            crate::service::run_workers(w.config())?;
            Ok(String::new())
        }
        Command::Run(r) => run_spec(&r.spec),
        Command::Theory(t) => theory(&t.into()),
        Command::Bench(b) => match &b.study {
            Some(BenchStudy::Precision { out, quick }) => {
                bench_precision(&out.to_string_lossy(), *quick || b.quick)
            }
            None => bench(b.quick),
        },
        Command::Reproduce(r) => reproduce(&crate::reproduce::Options {
            out: r.out.clone(),
            quick: r.quick,
        }),
    }
}

/// Arguments of `filament theory`.
#[derive(Debug, Clone, PartialEq)]
pub struct TheoryArgs {
    pub drive: String,
    pub sp: f64,
    pub amplitude: Option<f64>,
    pub max_angle_deg: Option<f64>,
    pub drag_ratio: Option<f64>,
}

/// A message folded onto one line: its non-blank lines, trimmed, joined
/// with "; " (or a space after a colon): clap's usage errors span several
/// lines.
pub fn one_line(msg: &str) -> String {
    msg.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .fold(String::new(), |mut acc, l| {
            if !acc.is_empty() {
                acc.push_str(if acc.ends_with(':') { " " } else { "; " });
            }
            acc.push_str(l);
            acc
        })
}

fn read_spec(path: &str) -> Result<String, String> {
    if path == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| format!("spec: cannot read stdin: {e}"))?;
        Ok(s)
    } else {
        std::fs::read_to_string(path).map_err(|e| format!("spec: cannot read {path}: {e}"))
    }
}

fn to_json<T: serde::Serialize>(v: &T) -> Result<String, String> {
    serde_json::to_string_pretty(v).map_err(|e| format!("output: {e}"))
}

/// `filament run SPEC`.
pub fn run_spec(path: &str) -> Result<String, String> {
    let scene = Scene::from_json(&read_spec(path)?).map_err(|e| e.to_string())?;
    let bar = progress::Bar::for_stderr(scene.tolerance);
    let result = solve(
        &scene,
        &|p| bar.monitor(p),
        crate::sim::estimate::Parallel::Yes,
    );
    bar.finish();
    to_json(&result.map_err(|e| format!("{}: {e}", e.code()))?)
}

/// `filament theory ...`: the linear theory's JSON, with B for a torque
/// given by its end angle.
pub fn theory(a: &TheoryArgs) -> Result<String, String> {
    let kind = match a.drive.as_str() {
        "heave" => DriveKind::Heave,
        "torque" => DriveKind::Torque,
        other => return Err(format!("--drive: must be heave or torque; got {other}")),
    };
    let amplitude = match (kind, a.amplitude, a.max_angle_deg) {
        (_, Some(_), Some(_)) => {
            return Err("--amplitude and --max-angle-deg: give one, not both".into())
        }
        (DriveKind::Torque, None, Some(deg)) => {
            torque_for_angle(a.sp, deg).map_err(|e| e.to_string())?
        }
        (DriveKind::Heave, None, Some(_)) => {
            return Err("--max-angle-deg: only for --drive torque".into())
        }
        (_, Some(amp), None) => amp,
        (_, None, None) => return Err("--amplitude: required".into()),
    };
    let result = linear_theory(kind, a.sp, amplitude, a.drag_ratio.unwrap_or(1.5))
        .map_err(|e| e.to_string())?;
    to_json(&result)
}

/// `filament bench`.
pub fn bench(quick: bool) -> Result<String, String> {
    crate::bench::table(quick)
}

/// `filament bench precision`: the work-precision study; CSV and SVGs go to `out`.
pub fn bench_precision(out: &str, quick: bool) -> Result<String, String> {
    let table =
        crate::bench::precision::run(std::path::Path::new(out), quick, &|m| eprintln!("{m}"))?;
    Ok(format!(
        "## Error against run time{}\n\n{}\n{table}",
        if quick { " (--quick)" } else { "" },
        crate::provenance::provenance()
    ))
}

/// `filament reproduce [--out DIR] [--quick]`: the paper's experiments;
/// CSVs, SVGs and `index.md` go to DIR (default `reproduce-out`), progress
/// to stderr, the summary table to stdout.
pub fn reproduce(opts: &crate::reproduce::Options) -> Result<String, String> {
    let s = crate::reproduce::run(opts, &|m| eprintln!("{m}"))?;
    Ok(format!(
        "{}\n{} runs ({} failed or did not converge) in {:.0} s; plots, CSVs and the index in {}",
        s.table,
        s.runs,
        s.unstable,
        s.wall_s,
        s.index.display()
    ))
}
