//! What the command-line subcommands do, apart from parsing arguments.
//!
//! Each returns the text to print on stdout, or a one-line message naming
//! the field or the cause for stderr.

use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind};
use crate::sim::{solve, Scene};
use std::io::Read;

/// Arguments of `filament theory`.
#[derive(Debug, Clone, PartialEq)]
pub struct TheoryArgs {
    pub drive: String,
    pub sp: f64,
    pub amplitude: Option<f64>,
    pub max_angle_deg: Option<f64>,
    pub drag_ratio: Option<f64>,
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
    let result = solve(&scene, &|_| true, crate::sim::estimate::Parallel::Yes)
        .map_err(|e| format!("{}: {e}", e.code()))?;
    to_json(&result)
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
        crate::bench::provenance()
    ))
}

/// `filament reproduce [--out DIR] [--quick]`: the paper's experiments;
/// CSVs, SVGs and `index.md` go to DIR (default `reproduce-out`), progress
/// to stderr, the summary table to stdout.
pub fn reproduce(args: &[String]) -> Result<String, String> {
    let mut out = "reproduce-out".to_string();
    let mut quick = false;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--quick" => quick = true,
            "--out" => {
                i += 1;
                out = args
                    .get(i)
                    .filter(|v| !v.is_empty())
                    .ok_or("--out: needs a directory")?
                    .clone();
            }
            other => {
                return Err(format!(
                    "reproduce: unknown argument {other} (usage: filament reproduce [--out DIR] [--quick])"
                ))
            }
        }
        i += 1;
    }
    let opts = crate::reproduce::Options {
        out: out.into(),
        quick,
    };
    let s = crate::reproduce::run(&opts, &|m| eprintln!("{m}"))?;
    Ok(format!(
        "{}\n{} runs ({} failed or did not converge) in {:.0} s; plots, CSVs and the index in {}",
        s.table,
        s.runs,
        s.unstable,
        s.wall_s,
        s.index.display()
    ))
}
