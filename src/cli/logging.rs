//! The process's log subscriber: tracing events (request lines, job
//! lifecycle) on stderr, as text or one JSON object per line.
//!
//! The filter is `--log` when given, else `RUST_LOG`, else the command's
//! default (`warn,filament=info` for `serve` and `worker`). stdout stays the command's output alone.

use crate::cli::args::{LogArgs, LogFormat};
use std::io::IsTerminal;
use tracing_subscriber::EnvFilter;

/// Installs the global subscriber; a second call (tests) is a no-op.
pub fn init(args: &LogArgs, default_level: &str) -> Result<(), String> {
    let filter = match &args.log {
        Some(f) => EnvFilter::builder().parse(f),
        None => match std::env::var("RUST_LOG") {
            Ok(f) if !f.trim().is_empty() => EnvFilter::builder().parse(&f),
            _ => EnvFilter::builder().parse(default_level),
        },
    }
    .map_err(|e| format!("--log (or RUST_LOG): not a log level or filter: {e}"))?;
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
