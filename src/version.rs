//! What this binary is: the crate version and, where the build knew it, the
//! git commit it was built from (`build.rs`). Shown by `filament --version`,
//! `/healthz` and `/metrics` (`filament_build_info`).

/// The crate version, from Cargo.toml.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The short git commit, when the build had one (not in a container build
/// without `.git` unless `FILAMENT_GIT_COMMIT` was passed).
pub const COMMIT: Option<&str> = option_env!("FILAMENT_GIT_COMMIT");

/// `0.1.0 (commit 1a2b3c4)`, or `0.1.0` alone when the commit is unknown.
pub fn long() -> String {
    match COMMIT {
        Some(c) => format!("{VERSION} (commit {c})"),
        None => VERSION.to_string(),
    }
}
