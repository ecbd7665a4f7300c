//! Why `filament bench` stopped: the scene, file, child process or HTTP
//! call it was at, with the library's or the system's error as the cause.

use crate::sim::{SimError, SpecError};
use std::path::PathBuf;
use std::process::ExitStatus;

/// A failure of the speed table or the work-precision study; the message
/// names what failed (the scene, the path, the child's command line or
/// the URL) before the cause.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A scene of the study that the library refused (its specs are fixed
    /// here, so this is a bug of the study).
    #[error("bench scene {scene}: {source}")]
    Spec { scene: String, source: SpecError },
    /// A run of a scene failed.
    #[error("bench scene {scene}: {code}: {source}", code = .source.code())]
    Run { scene: String, source: SimError },
    /// A run came back without the error estimate the study compares.
    #[error("bench scene {scene}: the run has no error estimate")]
    NoEstimate { scene: String },
    /// The output directory could not be made.
    #[error("--out {}: {source}", path.display())]
    Out {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A CSV file's rows could not be written.
    #[error("{}: {source}", path.display())]
    Csv { path: PathBuf, source: csv::Error },
    /// A file could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// This program could not find its own executable to start a child.
    #[error("cannot find this program's executable to start `{child}`: {source}")]
    CurrentExe {
        child: &'static str,
        source: std::io::Error,
    },
    /// A child process could not be started or read; `child` is what it
    /// is, like `filament run on {spec}`.
    #[error("{child}: {source}")]
    Child {
        child: String,
        source: std::io::Error,
    },
    /// A child process exited unsuccessfully.
    #[error("{child}: exited with {status}: {stderr}")]
    ChildFailed {
        child: String,
        status: ExitStatus,
        /// Its stderr, trimmed (one line: the CLI's error).
        stderr: String,
    },
    /// A child's answer (stdout, or an HTTP body) that is not JSON of the shape read.
    #[error("{from}: not the JSON expected: {source}")]
    Json {
        from: String,
        source: serde_json::Error,
    },
    /// `filament serve` did not print the address it listens on first.
    #[error("`filament serve` did not say where it listens; its first line: {line:?}")]
    NoAddress { line: String },
    /// An HTTP call to the `filament serve` child failed.
    #[error("{method} {url}: {source}")]
    Http {
        method: &'static str,
        url: String,
        source: ureq::Error,
    },
}
