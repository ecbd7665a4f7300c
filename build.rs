//! Build script: records the git commit the binary is built from, so that
//! `filament --version`, `/healthz` and `/metrics` can name it.
//!
//! The commit comes from the environment variable `FILAMENT_GIT_COMMIT` when
//! it is set (a container build has no `.git`: pass it as a build argument),
//! else from `git rev-parse --short HEAD`. When neither gives one (no git, no
//! repository) the build goes on without it and the version stands alone.
//!
//! On Linux with glibc the executable is linked position-dependent
//! (`-no-pie`, see `link_position_dependent`).

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

/// A commit id we are willing to put in a label: short hex only.
fn plausible(id: &str) -> bool {
    (4..=40).contains(&id.len()) && id.chars().all(|c| c.is_ascii_hexdigit())
}

/// A position-independent executable has about 14 000 relocations that the
/// dynamic loader applies at every start, copying the pages they touch:
/// measured here, `filament --version` takes 176 page faults as a PIE and
/// 128 without, and `filament run` of a 6 ms scene about 0.35 ms less
/// (6.03 against 5.68 ms, medians of 200 interleaved processes). The
/// cost is that the executable's own image is not placed at a random
/// address (the stacks, the heap and the shared libraries still are); the
/// code is safe Rust (`unsafe_code` is forbidden). Only the binaries are
/// linked so: the library, tests and proc-macros keep their defaults.
fn link_position_dependent() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    if os == "linux" && env == "gnu" {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    link_position_dependent();
    println!("cargo:rerun-if-env-changed=FILAMENT_GIT_COMMIT");
    let commit = std::env::var("FILAMENT_GIT_COMMIT")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| plausible(s))
        .or_else(|| {
            let id = git(&["rev-parse", "--short", "HEAD"])?;
            // Rebuild when HEAD moves: HEAD itself (a branch switch), the
            // branch's ref (a commit) and packed-refs (a gc). Paths come
            // from git, so a worktree (where .git is a file) works too.
            // A path that does not exist is left out: cargo would rerun the
            // script on every build.
            let branch = git(&["rev-parse", "--symbolic-full-name", "HEAD"]);
            for p in ["HEAD", "packed-refs"].into_iter().chain(branch.as_deref()) {
                if let Some(path) = git(&["rev-parse", "--git-path", p]) {
                    if std::path::Path::new(&path).exists() {
                        println!("cargo:rerun-if-changed={path}");
                    }
                }
            }
            plausible(&id).then_some(id)
        });
    if let Some(c) = commit {
        println!("cargo:rustc-env=FILAMENT_GIT_COMMIT={c}");
    }
}
