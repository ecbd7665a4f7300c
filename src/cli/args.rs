//! The command line's grammar (clap derive): every subcommand, flag, unit,
//! default and environment variable, and the checks that turn the parsed
//! flags into the library's configurations.
//!
//! Invariants:
//! - a default shown in `--help` is the one the library uses: the serve
//!   limits are taken from [`Limits::default`] (`tests` below hold the two
//!   written as text, `1e11` and `1e6`, to it);
//! - every flag value is checked here, so that what reaches the library is
//!   valid; a bad value fails with a message naming the flag;
//! - `filament serve` on an address other than loopback needs a token or
//!   an explicit `--allow-anonymous` ([`ServeArgs::config`]);
//! - no value read from the environment shows in `--help` (one rule for
//!   every subcommand's flags, `hide_env_values`).
//!
//! Flags that subcommands share belong in a `#[command(flatten)]` group
//! like [`LogArgs`] and [`StoreArgs`] (the store of `serve` and `worker`).

use crate::cli::logging::{self, FilterError};
use crate::service::access::{self, OriginError};
use crate::service::jobs::Limits;
use crate::service::store::StoreSpec;
use crate::service::worker::{WorkerConfig, DEFAULT_LEASE};
use crate::service::{Access, ServeConfig};
use crate::sim::model::DriveInput;
use crate::sim::theory::DriveKind;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::LazyLock;
use std::time::Duration;

static VERSION: LazyLock<String> = LazyLock::new(crate::version::long);

/// Simulation of a driven elastic filament in a viscous fluid (the
/// one-armed swimmer): an HTTP service, single runs, the exact linear
/// theory, benchmarks and the paper's experiments.
///
/// Units throughout: filament length L = 1, bending stiffness k = 1,
/// transverse drag per length xi_perp = 1, so omega = Sp^4 and the period
/// is T = 2 pi / Sp^4 (docs/model.md).
#[derive(Debug, Parser)]
#[command(
    name = "filament",
    version = VERSION.as_str(),
    propagate_version = true,
    mut_subcommands = hide_env_values
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    #[command(flatten)]
    pub log: LogArgs,
}

/// How much is logged, and how (stderr).
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Logging")]
pub struct LogArgs {
    /// Log filter: a level (error, warn, info, debug, trace) or tracing
    /// directives such as `filament=debug,tower_http=info`. Overrides
    /// RUST_LOG; without either, `warn,filament=info` for serve and
    /// worker (this program's events at info, libraries' from warn) and
    /// `warn` otherwise.
    #[arg(long, global = true, value_name = "LEVEL", value_parser = parse_filter)]
    pub log: Option<String>,
    /// Log line format on stderr.
    #[arg(long, global = true, value_enum, value_name = "FORMAT", default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
}

/// The format of log lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// One human-readable line per event.
    Text,
    /// One JSON object per line (for log collectors).
    Json,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the HTTP API (jobs, sweeps, plots, theory) until Ctrl-C or SIGTERM.
    Serve(ServeArgs),
    /// Simulation workers with no HTTP, on a shared store, until Ctrl-C or
    /// SIGTERM: pair with `filament serve --workers 0` (API only) on one
    /// PostgreSQL (--store). On SIGTERM they claim nothing more, wait for
    /// running jobs and give the rest back to the queue.
    Worker(WorkerArgs),
    /// Run one job spec and print its result as JSON on stdout.
    ///
    /// A bad spec or a failed run prints one line on stderr naming the field
    /// or the cause (non_finite, constraint_drift, step_above_bound,
    /// no_convergence) and exits 1. On a terminal, a run longer than about
    /// a second shows its progress on stderr.
    Run(RunArgs),
    /// The exact small-amplitude linear theory, as JSON.
    Theory(TheoryFlags),
    /// Benchmark table: cost per step and time to a converged answer.
    Bench(BenchArgs),
    /// The paper's experiments: CSV, SVG and index.md in a directory.
    Reproduce(ReproduceArgs),
}

/// `filament serve`. A flag given twice takes its last value (scripts
/// append overrides to a base command line); `--cors-origin` accumulates.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct ServeArgs {
    /// Address to listen on. Anything but loopback needs --token (or
    /// FILAMENT_TOKEN), or --allow-anonymous.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    #[command(flatten)]
    pub store: StoreArgs,
    /// Simulation workers in this process (jobs run at once) [default: one
    /// per core]; --workers 0 serves the API only, for `filament worker`
    /// processes on a shared --store.
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole)]
    pub workers: Option<usize>,
    /// Most jobs waiting for a worker; beyond it a submission gets 429.
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = positive, default_value_t = Limits::default().max_queue)]
    pub max_queue: usize,
    /// Most points in one sweep (422 too_many_points beyond).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = positive, default_value_t = Limits::default().max_sweep_points)]
    pub max_sweep_points: usize,
    /// Largest request body, bytes (413 beyond).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = positive, default_value_t = Limits::default().max_body_bytes)]
    pub max_body_bytes: usize,
    /// Largest estimated cost of a job or sweep point, beads x
    /// steps_per_cycle x cycles in bead-steps (422 too_costly beyond).
    #[arg(long, value_name = "X", allow_negative_numbers = true, value_parser = cap, default_value = "1e11")]
    pub max_cost: f64,
    /// Largest time-series samples_per_cycle x cycles of a job.
    #[arg(long, value_name = "X", allow_negative_numbers = true, value_parser = cap, default_value = "1e6")]
    pub max_samples: f64,
    /// Bearer token every route but /healthz requires
    /// (`Authorization: Bearer TOKEN`) [default: none].
    #[arg(long, env = "FILAMENT_TOKEN", value_name = "TOKEN")]
    pub token: Option<String>,
    /// Serve without a token on an address other than loopback: anyone who
    /// can reach the port may submit, read and cancel jobs.
    #[arg(long)]
    pub allow_anonymous: bool,
    /// Browser origin allowed by CORS, like http://localhost:3000, or * for
    /// any; repeatable or a comma list [default: no CORS].
    #[arg(long, value_name = "ORIGIN", value_parser = origins)]
    pub cors_origin: Vec<Origins>,
    /// On SIGTERM, seconds to wait for running jobs (new submissions get
    /// 503 meanwhile); what is still running then runs again on the next start.
    #[arg(
        long,
        value_name = "S",
        allow_negative_numbers = true,
        default_value_t = 30
    )]
    pub drain_seconds: u64,
}

/// Where jobs live, and how long a claim on one lasts; shared by `serve`
/// and `worker`.
#[derive(Debug, Clone, Args)]
#[command(next_help_heading = "Store")]
pub struct StoreArgs {
    /// Directory of the embedded store (one redb file, one process).
    #[arg(long, value_name = "DIR", default_value = "filament-data")]
    pub data: PathBuf,
    /// A PostgreSQL URL, postgres://USER@HOST:PORT/DB (add ?sslmode=require
    /// for TLS), shared by any number of serve and worker processes on any
    /// hosts; when given it takes precedence over --data. (Its value, which
    /// may hold a password, is never shown in this help.)
    #[arg(long, env = "FILAMENT_STORE", value_name = "URL")]
    pub store: Option<String>,
    /// Seconds a claim on a job lasts without a heartbeat: the job of a
    /// worker that died runs elsewhere after this long.
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = seconds, default_value_t = DEFAULT_LEASE.as_secs_f64())]
    pub lease_seconds: f64,
}

impl StoreArgs {
    fn spec(&self) -> StoreSpec {
        match self.store.as_deref().filter(|s| !s.is_empty()) {
            Some(url) => StoreSpec::parse(url),
            None => StoreSpec::Redb(self.data.clone()),
        }
    }

    fn lease(&self) -> Duration {
        Duration::from_secs_f64(self.lease_seconds)
    }
}

/// `filament worker`.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct WorkerArgs {
    #[command(flatten)]
    pub store: StoreArgs,
    /// Simulation workers in this process (jobs run at once) [default: one
    /// per core].
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = positive)]
    pub workers: Option<usize>,
    /// On SIGTERM, seconds to wait for running jobs before giving them back
    /// to the queue.
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = seconds, default_value_t = 30.0)]
    pub drain_seconds: f64,
}

impl WorkerArgs {
    /// The workers' configuration.
    pub fn config(&self) -> WorkerConfig {
        let defaults = WorkerConfig::default();
        WorkerConfig {
            store: self.store.spec(),
            workers: self.workers.unwrap_or(defaults.workers),
            lease: self.store.lease(),
            drain: Duration::from_secs_f64(self.drain_seconds),
        }
    }
}

/// One `--cors-origin` value: one origin or a comma list.
#[derive(Debug, Clone)]
pub struct Origins(pub Vec<String>);

fn origins(s: &str) -> Result<Origins, OriginError> {
    access::parse_origins(s).map(Origins)
}

/// A flag's value that is not of its kind; clap's message adds the flag
/// and the value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ValueError {
    #[error("must be a positive integer")]
    NotPositive,
    #[error("must be a whole number (0: API only)")]
    NotWhole,
    #[error("must be a positive number of seconds")]
    NotSeconds,
    #[error("must be a finite number >= 1 like 1e8")]
    NotCap,
}

/// `s` as a `T` that passes `ok`, else `err`.
fn number<T: FromStr>(s: &str, ok: fn(&T) -> bool, err: ValueError) -> Result<T, ValueError> {
    s.parse::<T>().ok().filter(ok).ok_or(err)
}

fn positive(s: &str) -> Result<usize, ValueError> {
    number(s, |n| *n > 0, ValueError::NotPositive)
}

fn whole(s: &str) -> Result<usize, ValueError> {
    number(s, |_| true, ValueError::NotWhole)
}

fn seconds(s: &str) -> Result<f64, ValueError> {
    number(s, |x| x.is_finite() && *x > 0.0, ValueError::NotSeconds)
}

fn cap(s: &str) -> Result<f64, ValueError> {
    number(s, |x| x.is_finite() && *x >= 1.0, ValueError::NotCap)
}

fn parse_filter(s: &str) -> Result<String, FilterError> {
    logging::filter(s).map(|_| s.to_string())
}

/// Every flag read from the environment keeps its value out of `--help`:
/// the two there, the token and the store URL, are secrets (the URL may
/// hold a password).
fn hide_env_values(sub: clap::Command) -> clap::Command {
    sub.mut_args(|a| {
        if a.get_env().is_some() {
            a.hide_env_values(true)
        } else {
            a
        }
    })
}

/// A flag, or a combination of flags, that cannot be used; the message
/// names the flags.
#[derive(Debug, thiserror::Error)]
pub enum FlagError {
    #[error("--token: must not be empty")]
    EmptyToken,
    #[error(
        "--addr {addr}: not a loopback address, and no token: anyone who can reach it could \
         submit, read and cancel jobs. Give a token with --token TOKEN or the environment \
         variable FILAMENT_TOKEN (clients send Authorization: Bearer TOKEN), or serve \
         without one with --allow-anonymous"
    )]
    Anonymous { addr: SocketAddr },
    #[error("--drive: must be heave or torque; got {drive}")]
    Drive { drive: String },
    #[error("--amplitude and --max-angle-deg: give one, not both")]
    AmplitudeAndAngle,
    #[error("--max-angle-deg: only for --drive torque")]
    AngleWithoutTorque,
    #[error("--amplitude: required")]
    NoAmplitude,
    #[error("--model: must be local or rpy; got {model}")]
    Model { model: String },
    #[error("--model rpy, --radius: {}", theory_not_rpy(*radius))]
    TheoryNotRpy { radius: Option<f64> },
    /// `RUST_LOG` (or `--log`, though clap checks that first).
    #[error("--log (or RUST_LOG): {0}")]
    Log(FilterError),
}

impl ServeArgs {
    /// The service's configuration; refuses an address other than loopback
    /// without a token unless `--allow-anonymous` says the risk is taken.
    pub fn config(&self) -> Result<ServeConfig, FlagError> {
        // An empty FILAMENT_TOKEN (`docker run -e FILAMENT_TOKEN=`) means
        // none; an empty --token is a mistake.
        let token = match self.token.as_deref() {
            Some("") if std::env::var("FILAMENT_TOKEN").is_ok_and(|t| t.is_empty()) => None,
            Some("") => return Err(FlagError::EmptyToken),
            t => t.map(str::to_string),
        };
        if !self.addr.ip().is_loopback() && token.is_none() && !self.allow_anonymous {
            return Err(FlagError::Anonymous { addr: self.addr });
        }
        let defaults = ServeConfig::default();
        Ok(ServeConfig {
            addr: self.addr,
            store: self.store.spec(),
            workers: self.workers.unwrap_or(defaults.workers),
            lease: self.store.lease(),
            limits: Limits {
                max_queue: self.max_queue,
                max_sweep_points: self.max_sweep_points,
                max_body_bytes: self.max_body_bytes,
                max_cost: self.max_cost,
                max_samples: self.max_samples,
            },
            access: Access {
                token,
                cors_origins: self.cors_origin.iter().flat_map(|o| o.0.clone()).collect(),
            },
            drain: Duration::from_secs(self.drain_seconds),
        })
    }
}

/// `filament run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The job spec: a JSON file, or - for stdin (fields: README, "The job
    /// spec"; units and results: docs/model.md).
    #[arg(value_name = "SPEC")]
    pub spec: String,
}

/// `filament theory`.
#[derive(Debug, Args)]
pub struct TheoryFlags {
    /// heave (the driven end's y is h0 sin(omega t)) or torque (a couple
    /// B sin(omega t) at the driven end).
    #[arg(long, value_name = "heave|torque")]
    pub drive: String,
    /// Sperm number Sp = L (omega xi_perp / k)^(1/4).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub sp: f64,
    /// Drive amplitude: h0 / L for heave, B L / k for torque.
    #[arg(long, value_name = "A", allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
    /// Torque only: the end angle's amplitude in degrees, B found to match.
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    pub max_angle_deg: Option<f64>,
    /// Drag ratio xi_perp / xi_par [default: 1.5].
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub drag_ratio: Option<f64>,
    /// The drag law: the linear theory is local drag's only; `rpy` is
    /// refused, naming its local counterpart.
    #[arg(long, value_name = "local|rpy", default_value = "local")]
    pub model: String,
    /// RPY only: the beads' radius a / L (refused, as --model rpy is).
    #[arg(long, value_name = "A", allow_negative_numbers = true)]
    pub radius: Option<f64>,
}

impl TheoryFlags {
    /// Refuses a drag law other than local drag, the only one the linear
    /// theory has.
    pub fn check_local(&self) -> Result<(), FlagError> {
        match (self.model.as_str(), self.radius) {
            ("local", None) => Ok(()),
            ("local" | "rpy", radius) => Err(FlagError::TheoryNotRpy { radius }),
            (other, _) => Err(FlagError::Model {
                model: other.to_string(),
            }),
        }
    }

    /// The drive as a job spec writes it (checked then by the spec's own
    /// rules); refuses a drive other than heave or torque, and an
    /// amplitude given twice, not at all, or as an angle for heave.
    pub fn drive_input(&self) -> Result<DriveInput, FlagError> {
        let kind = match self.drive.as_str() {
            "heave" => DriveKind::Heave,
            "torque" => DriveKind::Torque,
            other => {
                return Err(FlagError::Drive {
                    drive: other.to_string(),
                })
            }
        };
        Ok(match (kind, self.amplitude, self.max_angle_deg) {
            (_, Some(_), Some(_)) => return Err(FlagError::AmplitudeAndAngle),
            (DriveKind::Heave, None, Some(_)) => return Err(FlagError::AngleWithoutTorque),
            (_, None, None) => return Err(FlagError::NoAmplitude),
            (DriveKind::Heave, Some(amplitude), None) => DriveInput::Heave { amplitude },
            (DriveKind::Torque, amplitude, max_angle_deg) => DriveInput::Torque {
                amplitude,
                max_angle_deg,
            },
        })
    }
}

/// Why `filament theory` has no RPY answer, and what to run instead.
fn theory_not_rpy(radius: Option<f64>) -> String {
    let counterpart = match radius.filter(|a| *a > 0.0 && *a <= crate::sim::model::MAX_RPY_RADIUS) {
        Some(a) => format!(
            "; the local counterpart of radius {a} has --drag-ratio {:.4}",
            crate::sim::drag::rpy::local_drag_ratio(a)
        ),
        None => String::new(),
    };
    format!(
        "the linear theory is local drag's only (resistive force theory); run the RPY model \
         with `filament run` and a spec with \"hydrodynamics\": {{\"model\": \"rpy\", \
         \"radius\": A}}{counterpart}"
    )
}

/// `filament bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub study: Option<BenchStudy>,
    /// Fewer sizes and repetitions, and without the rows that take minutes
    /// (beads above 80, the 100-bead table, the hard corner, the tolerance
    /// 1e-3 sweep): seconds instead of minutes.
    #[arg(long)]
    pub quick: bool,
}

#[derive(Debug, Subcommand)]
pub enum BenchStudy {
    /// Error against run time for both integrators: a table on stdout, CSV
    /// and SVG in DIR.
    Precision {
        /// Where the CSV and SVG files go.
        #[arg(long, value_name = "DIR", default_value = "docs")]
        out: PathBuf,
        /// Fewer rungs (seconds instead of minutes).
        #[arg(long)]
        quick: bool,
    },
}

/// `filament reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Where the CSVs, SVGs and index.md go.
    #[arg(long, value_name = "DIR", default_value = "reproduce-out")]
    pub out: PathBuf,
    /// Coarser runs (about a minute instead of many).
    #[arg(long)]
    pub quick: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn grammar_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn no_value_from_the_environment_shows_in_help() {
        fn check(cmd: &clap::Command, seen: &mut usize) {
            for a in cmd.get_arguments().filter(|a| a.get_env().is_some()) {
                *seen += 1;
                assert!(
                    a.is_hide_env_values_set(),
                    "{} --{}: its environment value would show in --help",
                    cmd.get_name(),
                    a.get_id()
                );
            }
            for sub in cmd.get_subcommands() {
                check(sub, seen);
            }
        }
        let mut seen = 0;
        check(&Cli::command(), &mut seen);
        // --token of serve, --store of serve and of worker.
        assert_eq!(seen, 3, "flags read from the environment");
    }

    #[test]
    fn theory_takes_one_amplitude_for_heave_or_torque() {
        let flags = |drive: &str, amplitude, max_angle_deg| TheoryFlags {
            drive: drive.into(),
            sp: 4.0,
            amplitude,
            max_angle_deg,
            drag_ratio: None,
            model: "local".into(),
            radius: None,
        };
        let given = flags("heave", Some(0.1), None).drive_input();
        assert!(matches!(given, Ok(DriveInput::Heave { amplitude }) if amplitude == 0.1));
        let angle = flags("torque", None, Some(60.0)).drive_input();
        assert!(matches!(
            angle,
            Ok(DriveInput::Torque {
                amplitude: None,
                max_angle_deg: Some(d)
            }) if d == 60.0
        ));
        for (f, expected) in [
            (
                flags("spin", Some(0.1), None),
                "--drive: must be heave or torque; got spin",
            ),
            (
                flags("torque", Some(1.0), Some(60.0)),
                "--amplitude and --max-angle-deg: give one, not both",
            ),
            (
                flags("heave", None, Some(60.0)),
                "--max-angle-deg: only for --drive torque",
            ),
            (flags("heave", None, None), "--amplitude: required"),
        ] {
            let err = f.drive_input().expect_err(expected);
            assert_eq!(err.to_string(), expected);
        }
    }

    /// The theory is local drag's: RPY is refused, naming the local
    /// counterpart when the radius is known.
    #[test]
    fn theory_refuses_rpy() {
        let flags = |model: &str, radius| TheoryFlags {
            drive: "heave".into(),
            sp: 4.0,
            amplitude: Some(0.1),
            max_angle_deg: None,
            drag_ratio: None,
            model: model.into(),
            radius,
        };
        assert!(flags("local", None).check_local().is_ok());
        let e = flags("rpy", Some(0.03)).check_local().expect_err("rpy");
        assert!(e.to_string().contains("local drag's only"), "{e}");
        assert!(e.to_string().contains("--drag-ratio 1.5008"), "{e}");
        assert!(flags("local", Some(0.03)).check_local().is_err());
        let e = flags("stokes", None).check_local().expect_err("unknown");
        assert_eq!(e.to_string(), "--model: must be local or rpy; got stokes");
    }

    #[test]
    fn values_of_the_wrong_kind_say_what_they_must_be() {
        assert_eq!(positive("3"), Ok(3));
        assert_eq!(positive("0"), Err(ValueError::NotPositive));
        assert_eq!(whole("0"), Ok(0));
        assert_eq!(whole("-1"), Err(ValueError::NotWhole));
        assert_eq!(seconds("inf"), Err(ValueError::NotSeconds));
        assert_eq!(cap("0.5"), Err(ValueError::NotCap));
        assert_eq!(cap("1e8"), Ok(1e8));
    }

    #[test]
    fn text_defaults_are_the_library_defaults() {
        let cli = Cli::try_parse_from(["filament", "serve"]).expect("serve parses");
        let Command::Serve(s) = cli.command else {
            panic!("expected serve, got {:?}", cli.command);
        };
        let d = Limits::default();
        assert_eq!((s.max_cost, s.max_samples), (d.max_cost, d.max_samples));
        let cfg = s.config().expect("loopback needs no token");
        assert_eq!(cfg.addr, ServeConfig::default().addr);
        assert_eq!(cfg.drain, ServeConfig::default().drain);
    }

    #[test]
    fn off_loopback_needs_a_token_or_consent() {
        let parse = |extra: &[&str]| {
            let mut a = vec!["filament", "serve", "--addr", "0.0.0.0:8080"];
            a.extend_from_slice(extra);
            match Cli::try_parse_from(a).expect("parses").command {
                Command::Serve(s) => s.config(),
                other => panic!("expected serve, got {other:?}"),
            }
        };
        // FILAMENT_TOKEN in the test's environment would be read by clap.
        if std::env::var_os("FILAMENT_TOKEN").is_none() {
            let err = parse(&[]).expect_err("0.0.0.0 without a token").to_string();
            for needle in ["--token", "FILAMENT_TOKEN", "--allow-anonymous"] {
                assert!(err.contains(needle), "{err:?} should name {needle}");
            }
        }
        assert!(parse(&["--token", "t"]).is_ok());
        let cfg = parse(&[
            "--allow-anonymous",
            "--workers",
            "2",
            "--workers",
            "1",
            "--cors-origin",
            "http://a.test",
            "--cors-origin",
            "http://b.test,http://c.test",
        ])
        .expect("parses");
        assert_eq!(cfg.workers, 1, "the last --workers wins");
        assert_eq!(cfg.access.cors_origins.len(), 3, "{:?}", cfg.access);
        assert!(parse(&["--allow-anonymous"]).is_ok());
    }
}
