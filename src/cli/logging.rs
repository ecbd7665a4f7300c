//! The process's log subscriber: tracing events (request lines, job
//! lifecycle) on stderr, as text or one JSON object per line.
//!
//! The filter is `--log` when given, else `RUST_LOG`, else the command's
//! default (`warn,filament=info` for `serve` and `worker`). stdout stays the command's output alone.

use crate::cli::args::{FlagError, LogArgs, LogFormat};
use std::io::IsTerminal;
use tracing_subscriber::EnvFilter;

/// A log filter (`--log` or `RUST_LOG`) that does not parse.
#[derive(Debug, thiserror::Error)]
#[error("not a log level or filter: {0}")]
pub struct FilterError(#[from] tracing_subscriber::filter::ParseError);

/// A log filter as `--log` and `RUST_LOG` give it: a level or tracing
/// directives.
pub fn filter(text: &str) -> Result<EnvFilter, FilterError> {
    Ok(EnvFilter::builder().parse(text)?)
}

/// Installs the global subscriber; a second call (tests) is a no-op.
/// Only `RUST_LOG` can fail here: clap has checked `--log`.
pub fn init(args: &LogArgs, default_level: &str) -> Result<(), FlagError> {
    let filter = match &args.log {
        Some(f) => filter(f),
        None => match std::env::var("RUST_LOG") {
            Ok(f) if !f.trim().is_empty() => filter(&f),
            _ => filter(default_level),
        },
    }
    .map_err(FlagError::Log)?;
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    // An already installed subscriber (a test harness) is kept.
    let _ = match args.log_format {
        LogFormat::Text => builder
            .with_ansi(std::io::stderr().is_terminal())
            .try_init(),
        LogFormat::Json => builder
            .json()
            .with_current_span(true)
            .with_span_list(false)
            .try_init(),
    };
    Ok(())
}
