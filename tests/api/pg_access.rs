//! Behaviour checked: the README's scale-out set-up, done as it says on a
//! PostgreSQL whose TCP connections need a password (scram-sha-256). The
//! administrator creates the role (`createuser --pwprompt`, the password
//! on its prompt) and its database (`createdb -O`); `filament serve` then
//! reaches the database and runs a job with the password given each of
//! the three documented ways: in the URL (percent-encoded), in
//! `PGPASSWORD`, or in a password file (`PGPASSFILE`, libpq's format,
//! escapes undone). Without a password, or with a password file others
//! may read (ignored, with a warning, as libpq ignores it), it does not
//! start and says why.

use crate::helpers::*;
use std::os::unix::fs::PermissionsExt;
use std::process::Command;
use std::time::Duration;

/// A password with the characters a URL and a password file escape.
const PASSWORD: &str = "p@ss:w/rd";
const IN_URL: &str = "p%40ss%3Aw%2Frd";
const IN_FILE: &str = "p@ss\\:w/rd";

const JOB: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 20, "steps_per_cycle": 50, "cycles": 3, "error_estimate": false}"#;

/// `filament serve` on `url` with `env`: its job runs to success.
#[track_caller]
fn serves(url: &str, env: &[(&str, &str)], how: &str) {
    let args: Vec<String> = ["--addr", "127.0.0.1:0", "--workers", "1", "--store", url]
        .map(String::from)
        .to_vec();
    let server = spawn_process("serve", &args, env);
    let id = submit_job(&server, JOB);
    let job = wait_for_job(&server, &id, DEADLINE);
    check_eq(
        &format!("a job through a store whose password is {how}"),
        job["status"].as_str(),
        Some("succeeded"),
    );
}

/// `filament serve` on `url` with `env` exits non-zero; its stderr.
#[track_caller]
fn refused(url: &str, env: &[(&str, &str)], how: &str) -> String {
    let mut cmd = Command::new(BIN);
    cmd.args([
        "serve",
        "--addr",
        "127.0.0.1:0",
        "--workers",
        "0",
        "--store",
        url,
    ])
    .env_remove("PGPASSWORD")
    .env_remove("PGPASSFILE")
    .env_remove("FILAMENT_STORE");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn filament serve");
    let start = std::time::Instant::now();
    while child.try_wait().ok().flatten().is_none() && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(POLL);
    }
    let _ = child.kill();
    let out = child.wait_with_output().expect("its output");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    check(
        !out.status.success() && !err.contains("listening on"),
        &format!("filament serve with its password {how}"),
        (&out.status, &err),
        "a refusal to start, saying why",
    );
    err
}

#[test]
fn the_documented_role_database_and_passwords_work() {
    let Some(c) = crate::pg::own_password_cluster("pg_access") else {
        return;
    };
    for (tool, args, input) in [
        (
            "createuser",
            &["--pwprompt", "filament"][..],
            format!("{PASSWORD}\n{PASSWORD}\n"),
        ),
        (
            "createdb",
            &["-O", "filament", "filament"][..],
            String::new(),
        ),
    ] {
        let out = c.admin(tool, args, &input);
        check(
            out.status.success(),
            &format!("{tool} {args:?}"),
            String::from_utf8_lossy(&out.stderr),
            "success",
        );
    }
    let at = format!("127.0.0.1:{}/filament", c.port);
    serves(
        &format!("postgres://filament:{IN_URL}@{at}"),
        &[],
        "in the URL",
    );
    let bare = format!("postgres://filament@{at}");
    serves(&bare, &[("PGPASSWORD", PASSWORD)], "in PGPASSWORD");

    let dir = TempDir::new("pgpass");
    let file = dir.path().join("pgpass");
    let line = format!("127.0.0.1:{}:filament:filament:{IN_FILE}\n", c.port);
    std::fs::write(&file, format!("# host:port:database:user:password\n{line}"))
        .expect("write the password file");
    let path = file.display().to_string();
    std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o600)).expect("chmod 600");
    serves(&bare, &[("PGPASSFILE", &path)], "in the password file");

    let err = refused(&bare, &[("PGPASSFILE", "/nonexistent")], "not given");
    check(
        err.contains("store"),
        "the refusal without a password",
        &err,
        "names the store",
    );
    std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o644)).expect("chmod 644");
    let err = refused(&bare, &[("PGPASSFILE", &path)], "in a file others may read");
    check(
        err.contains("password file ignored") && err.contains("chmod 600"),
        "the refusal with a readable password file",
        &err,
        "the warning that the file was ignored, and the fix",
    );
    let wrong = format!("postgres://filament:wrong@{at}");
    let err = refused(&wrong, &[], "wrong");
    check(
        err.contains("password authentication failed"),
        "the refusal with a wrong password",
        &err,
        "PostgreSQL's password authentication failed",
    );
}
