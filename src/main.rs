//! The `filament` command line: parses arguments and calls the library.

use filament::cli;
use filament::service::store::StoreSpec;
use filament::service::worker::WorkerConfig;
use filament::service::ServeConfig;
use std::io::Write;
use std::process::ExitCode;

const USAGE: &str = "\
usage:
  filament serve [--addr 127.0.0.1:8080] [--data DIR | --store URL] [--workers N]
                 [--lease-seconds S] [--max-queue N] [--max-sweep-points N] [--max-body-bytes N]
                 [--max-cost X] [--max-samples X] [--token TOKEN]
                 [--cors-origin ORIGIN]... [--drain-seconds S]
                                 the HTTP service (defaults: loopback, ./filament-data, one worker per core,
                                 --store postgres://USER@HOST:PORT/DB (or env FILAMENT_STORE) shares one
                                 PostgreSQL among many serve and worker processes (sslmode=require: TLS);
                                 --workers 0 serves the API only; --lease-seconds 5 (a dead worker's job
                                 runs elsewhere after this long),
                                 --max-queue 10000, --max-sweep-points 2000, --max-body-bytes 1048576,
                                 --max-cost 1e11 (beads x steps_per_cycle x cycles of a job or sweep point),
                                 --max-samples 1e6 (time-series samples_per_cycle x cycles),
                                 no token (--token or env FILAMENT_TOKEN: Authorization: Bearer on all
                                 but /healthz), no CORS (--cors-origin, repeatable or a comma list, * for any),
                                 --drain-seconds 30 (SIGTERM: 503 to new jobs, wait for running ones))
  filament worker [--store URL | --data DIR] [--workers N] [--lease-seconds S] [--drain-seconds S]
                                 simulation workers with no HTTP, on a shared store (env FILAMENT_STORE;
                                 defaults: one worker per core, --lease-seconds 5, --drain-seconds 30;
                                 SIGTERM: claim nothing more, wait for running jobs, give the rest back)
  filament run SPEC              run a job spec (a JSON file, or - for stdin); result JSON on stdout
  filament theory --drive heave|torque --sp X (--amplitude A | --max-angle-deg D) [--drag-ratio G]
                                 small-amplitude linear theory as JSON
  filament bench [--quick]       benchmark table: cost per step and time to a converged answer
  filament bench precision [--out DIR] [--quick]
                                 error against run time for both integrators (table; CSV and SVG in DIR, default docs)
  filament reproduce [--out DIR] [--quick]
                                 the paper's experiments: CSV, SVG and index.md in DIR (default reproduce-out)";

fn flag_value<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn parse_theory(args: &[String]) -> Result<cli::TheoryArgs, String> {
    let known = [
        "--drive",
        "--sp",
        "--amplitude",
        "--max-angle-deg",
        "--drag-ratio",
    ];
    let mut i = 0;
    while i < args.len() {
        if !known.contains(&args[i].as_str()) {
            return Err(format!("unknown argument {}", args[i]));
        }
        i += 2;
    }
    let num = |name: &str| -> Result<Option<f64>, String> {
        flag_value(args, name)
            .map(|v| {
                v.parse::<f64>()
                    .map_err(|_| format!("{name}: not a number: {v}"))
            })
            .transpose()
    };
    Ok(cli::TheoryArgs {
        drive: flag_value(args, "--drive")
            .ok_or("--drive: required (heave or torque)")?
            .to_string(),
        sp: num("--sp")?.ok_or("--sp: required")?,
        amplitude: num("--amplitude")?,
        max_angle_deg: num("--max-angle-deg")?,
        drag_ratio: num("--drag-ratio")?,
    })
}

/// The store named by FILAMENT_STORE, if set.
fn env_store() -> Option<StoreSpec> {
    std::env::var("FILAMENT_STORE")
        .ok()
        .filter(|s| !s.is_empty())
        .map(|s| StoreSpec::parse(&s))
}

fn seconds(name: &str, value: &str) -> Result<std::time::Duration, String> {
    value
        .parse::<f64>()
        .ok()
        .filter(|s| s.is_finite() && *s > 0.0)
        .map(std::time::Duration::from_secs_f64)
        .ok_or_else(|| format!("{name}: must be a positive number of seconds; got {value}"))
}

fn parse_worker(args: &[String]) -> Result<WorkerConfig, String> {
    let mut cfg = WorkerConfig::default();
    if let Some(s) = env_store() {
        cfg.store = s;
    }
    let mut i = 0;
    while i < args.len() {
        let value = args
            .get(i + 1)
            .ok_or_else(|| format!("{}: needs a value", args[i]))?;
        match args[i].as_str() {
            "--store" => cfg.store = StoreSpec::parse(value),
            "--data" => cfg.store = StoreSpec::Redb(value.into()),
            "--workers" => {
                cfg.workers = value
                    .parse::<usize>()
                    .ok()
                    .filter(|n| *n > 0)
                    .ok_or_else(|| format!("--workers: must be a positive integer; got {value}"))?
            }
            "--lease-seconds" => cfg.lease = seconds("--lease-seconds", value)?,
            "--drain-seconds" => cfg.drain = seconds("--drain-seconds", value)?,
            other => return Err(format!("worker: unknown argument {other}")),
        }
        i += 2;
    }
    Ok(cfg)
}

fn parse_serve(args: &[String]) -> Result<ServeConfig, String> {
    let mut cfg = ServeConfig::default();
    if let Some(s) = env_store() {
        cfg.store = s;
    }
    cfg.access.token = std::env::var("FILAMENT_TOKEN")
        .ok()
        .filter(|t| !t.is_empty());
    let mut i = 0;
    while i < args.len() {
        let value = args
            .get(i + 1)
            .ok_or_else(|| format!("{}: needs a value", args[i]))?;
        let count = |name: &str| -> Result<usize, String> {
            value
                .parse::<usize>()
                .ok()
                .filter(|n| *n > 0)
                .ok_or_else(|| format!("{name}: must be a positive integer; got {value}"))
        };
        let cap = |name: &str| -> Result<f64, String> {
            value
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 1.0)
                .ok_or_else(|| format!("{name}: must be a number >= 1 like 1e8; got {value}"))
        };
        match args[i].as_str() {
            "--addr" => {
                cfg.addr = value
                    .parse()
                    .map_err(|_| format!("--addr: not an address like 127.0.0.1:8080: {value}"))?
            }
            "--data" => cfg.store = StoreSpec::Redb(value.into()),
            "--store" => cfg.store = StoreSpec::parse(value),
            "--workers" => {
                cfg.workers = value.parse::<usize>().map_err(|_| {
                    format!("--workers: must be a whole number (0: API only); got {value}")
                })?
            }
            "--lease-seconds" => cfg.lease = seconds("--lease-seconds", value)?,
            "--max-queue" => cfg.limits.max_queue = count("--max-queue")?,
            "--max-sweep-points" => cfg.limits.max_sweep_points = count("--max-sweep-points")?,
            "--max-body-bytes" => cfg.limits.max_body_bytes = count("--max-body-bytes")?,
            "--max-cost" => cfg.limits.max_cost = cap("--max-cost")?,
            "--max-samples" => cfg.limits.max_samples = cap("--max-samples")?,
            "--token" if value.is_empty() => return Err("--token: must not be empty".into()),
            "--token" => cfg.access.token = Some(value.clone()),
            "--cors-origin" => cfg
                .access
                .cors_origins
                .extend(filament::service::access::parse_origins(value)?),
            "--drain-seconds" => {
                cfg.drain = std::time::Duration::from_secs(value.parse::<u64>().map_err(|_| {
                    format!("--drain-seconds: must be a whole number of seconds; got {value}")
                })?)
            }
            other => return Err(format!("serve: unknown argument {other}")),
        }
        i += 2;
    }
    Ok(cfg)
}

fn dispatch(args: &[String]) -> Result<String, String> {
    if matches!(args.first().map(String::as_str), Some("serve" | "worker"))
        && args.iter().any(|a| a == "--help" || a == "-h")
    {
        return Ok(USAGE.to_string());
    }
    match args.first().map(String::as_str) {
        Some("serve") => {
            filament::service::serve(parse_serve(&args[1..])?)?;
            Ok(String::new())
        }
        Some("worker") => {
            filament::service::run_workers(parse_worker(&args[1..])?)?;
            Ok(String::new())
        }
        Some("run") => match args.get(1) {
            Some(path) if args.len() == 2 => cli::run_spec(path),
            _ => Err("run: expected exactly one SPEC (a path or -)".into()),
        },
        Some("theory") => cli::theory(&parse_theory(&args[1..])?),
        Some("bench") => {
            let quick = args.iter().any(|a| a == "--quick");
            if args.get(1).map(String::as_str) == Some("precision") {
                cli::bench_precision(flag_value(args, "--out").unwrap_or("docs"), quick)
            } else {
                cli::bench(quick)
            }
        }
        Some("reproduce") => cli::reproduce(&args[1..]),
        Some("-h" | "--help" | "help") => Ok(USAGE.to_string()),
        Some(other) => Err(format!("unknown command {other}\n{USAGE}")),
        None => Err(USAGE.to_string()),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match dispatch(&args) {
        Ok(out) => {
            if !out.is_empty() {
                // A reader that closed the pipe early (`| head`) is not an error.
                let _ = writeln!(std::io::stdout().lock(), "{out}");
            }
            ExitCode::SUCCESS
        }
        Err(msg) => {
            eprintln!("{}", msg.replace('\n', " ").trim());
            ExitCode::FAILURE
        }
    }
}
