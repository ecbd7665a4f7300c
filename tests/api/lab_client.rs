//! Behaviour checked: `api/lab_client.py` (when python3 is installed) passes
//! its offline self-test; with nothing listening at `--url` it exits 1 with
//! one message naming that URL and asking whether `filament serve` runs;
//! against a real server it saves the sweep's CSV, reports progress on
//! stderr and sends the token from FILAMENT_TOKEN; imported as a module,
//! `wait()` prints nothing on a stderr that is not a terminal (and its
//! progress when asked), and `parse_csv` gives numbers and booleans.

use crate::helpers::*;
use std::process::Command;

const CLIENT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/api/lab_client.py");

fn python() -> Option<Command> {
    Command::new("python3")
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|_| Command::new("python3"))
}

#[test]
fn lab_client_names_the_url_and_uses_the_token() {
    let Some(mut selftest) = python() else {
        eprintln!("python3 not found: lab_client.py not checked");
        return;
    };
    let out = selftest
        .args([CLIENT, "--selftest"])
        .output()
        .expect("run selftest");
    check(
        out.status.success(),
        "lab_client.py --selftest",
        &out,
        "exit 0",
    );

    // A port nothing listens on: bind one, then let it go.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port");
    let url = format!("http://127.0.0.1:{port}");
    let sweep = concat!(env!("CARGO_MANIFEST_DIR"), "/api/sweep_amplitude.json");
    let out = python()
        .expect("python3")
        .args([CLIENT, sweep, "--url", &url])
        .env_remove("FILAMENT_TOKEN")
        .output()
        .expect("run lab_client.py");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    check(
        out.status.code() == Some(1) && err.contains(&url) && err.contains("filament serve"),
        "lab_client.py against a closed port",
        (out.status, &err),
        "exit 1 naming the URL and asking whether `filament serve` runs",
    );

    let dir = TempDir::new("lab-client");
    let server = spawn_server(dir.path(), &["--token", "lab-secret"]);
    let csv = dir.path().join("out.csv");
    let out = python()
        .expect("python3")
        .args([
            CLIENT,
            sweep,
            "--url",
            &server.url(),
            "--poll",
            "0.1",
            "--out",
        ])
        .arg(&csv)
        .env("FILAMENT_TOKEN", "lab-secret")
        .output()
        .expect("run lab_client.py");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    check(
        out.status.success(),
        "lab_client.py with FILAMENT_TOKEN",
        (out.status, &err),
        "exit 0",
    );
    check(
        err.contains("points done"),
        "lab_client.py progress",
        &err,
        "a 'points done' line on stderr",
    );
    let text = std::fs::read_to_string(&csv).unwrap_or_default();
    check(
        text.lines().count() > 1 && text.starts_with("index,job_id,status"),
        "saved CSV",
        &text,
        "a header and rows",
    );
    as_a_module(&server.url(), sweep);
}

/// The client imported by a script whose stderr is a pipe: `wait()` quiet
/// unless asked, `parse_csv` typed.
fn as_a_module(url: &str, sweep: &str) {
    let script = r#"
import json, sys
sys.path.insert(0, sys.argv[1])
import lab_client as c
url, token = sys.argv[2], "lab-secret"
with open(sys.argv[3]) as f:
    spec = json.load(f)
sid = c.submit_sweep(url, spec, token)
c.wait(url, sid, poll=0.1, token=token)
print("-- quiet above, asked below --", file=sys.stderr)
c.wait(url, sid, poll=0.1, token=token, show=True)
rows = c.parse_csv(c.csv(url, sid, token))
print(json.dumps([[type(r[k]).__name__ for k in ("index", "sp", "velocity", "converged", "status")]
                  for r in rows]))
"#;
    let api = concat!(env!("CARGO_MANIFEST_DIR"), "/api");
    let out = python()
        .expect("python3")
        .args(["-c", script, api, url, sweep])
        .output()
        .expect("run the module script");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let (quiet, asked) = err
        .split_once("-- quiet above, asked below --")
        .unwrap_or((&err, ""));
    check(
        out.status.success() && quiet.is_empty() && asked.contains("points done"),
        "wait() as a module, stderr a pipe",
        (out.status, &err),
        "no progress by default, progress with show=True",
    );
    let types: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    let rows = types.as_array().map_or(0, Vec::len);
    check(
        rows > 0
            && types
                .as_array()
                .into_iter()
                .flatten()
                .all(|t| *t == serde_json::json!(["int", "float", "float", "bool", "str"])),
        "parse_csv's types (index, sp, velocity, converged, status)",
        &types,
        "int, float, float, bool, str in every row",
    );
}
