//! What the command-line subcommands do, apart from parsing arguments
//! (the grammar is in [`args`]).
//!
//! Each returns the text to print on stdout, or a [`CliError`] whose
//! message (folded onto one line by [`one_line`]) names the field or the
//! cause for stderr.

pub mod args;
pub mod logging;
pub mod progress;

use crate::bench::BenchError;
use crate::reproduce::ReproduceError;
use crate::service::ServiceError;
use crate::sim::model::spec_theory;
use crate::sim::theory::TheoryError;
use crate::sim::{solve, Scene, SimError, SpecError};
use args::{BenchStudy, Cli, Command, FlagError, TheoryFlags};
use std::io::Read;

/// Why a subcommand failed; its message is what the binary prints.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Flag(#[from] FlagError),
    #[error("spec: cannot read {path}: {source}")]
    ReadSpec {
        path: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    Spec(#[from] SpecError),
    #[error("{code}: {0}", code = .0.code())]
    Run(#[from] SimError),
    #[error(transparent)]
    Theory(#[from] TheoryError),
    #[error("output: {0}")]
    Output(#[from] serde_json::Error),
    #[error(transparent)]
    Service(#[from] ServiceError),
    #[error(transparent)]
    Bench(#[from] BenchError),
    #[error(transparent)]
    Reproduce(#[from] ReproduceError),
}

/// Runs the parsed command line: sets up logging, then the subcommand.
pub fn execute(cli: &Cli) -> Result<String, CliError> {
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
        Command::Theory(t) => theory(t),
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

fn read_spec(path: &str) -> Result<String, CliError> {
    let failed = |name: &str| {
        let path = name.to_string();
        move |source| CliError::ReadSpec { path, source }
    };
    if path == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(failed("stdin"))?;
        Ok(s)
    } else {
        std::fs::read_to_string(path).map_err(failed(path))
    }
}

fn to_json<T: serde::Serialize>(v: &T) -> Result<String, CliError> {
    Ok(serde_json::to_string_pretty(v)?)
}

/// `filament run SPEC`.
pub fn run_spec(path: &str) -> Result<String, CliError> {
    let scene = Scene::from_json(&read_spec(path)?)?;
    let bar = progress::Bar::for_stderr(&scene);
    // This thread joins the pool instead of waiting for it, so a lone
    // solve starts one thread, not two (with the companions' pairing in
    // `estimate`, 0.2-0.3 ms of a 5-6 ms run here).
    // The pool exists already when a caller built it: that one is used.
    let _ = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global();
    let result = solve(
        &scene,
        &|p| bar.monitor(p),
        crate::sim::estimate::Parallel::Yes,
    );
    bar.finish();
    to_json(&result?)
}

/// `filament theory ...`: the linear theory's JSON, with B for a torque
/// given by its end angle.
pub fn theory(a: &TheoryFlags) -> Result<String, CliError> {
    a.check_local()?;
    let result = spec_theory(&a.drive_input()?, a.sp, a.drag_ratio).map_err(|e| match e {
        SimError::Spec(e) => CliError::Spec(e),
        SimError::Theory(e) => CliError::Theory(e),
        other => CliError::Run(other),
    })?;
    to_json(&result)
}

/// `filament bench`.
pub fn bench(quick: bool) -> Result<String, CliError> {
    Ok(crate::bench::table(quick)?)
}

/// `filament bench precision`: the work-precision study; CSV and SVGs go to `out`.
pub fn bench_precision(out: &str, quick: bool) -> Result<String, CliError> {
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
pub fn reproduce(opts: &crate::reproduce::Options) -> Result<String, CliError> {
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
