//! `/healthz` latency while every core simulates.
//!
//! Starts the release binary (`FILAMENT_BIN`, default
//! `target/release/filament` of this crate; build it first with
//! `cargo build --release`) as `filament serve --addr 127.0.0.1:0` with a
//! temporary data directory and the default workers (one per core), submits
//! a sweep of 2 points per worker, each about 10 s of simulation, waits until
//! every worker is running a point, then sends 200 sequential
//! `GET /healthz` requests, each on a fresh connection, and prints the p50,
//! p99 and max latency in ms and whether the sweep was still running at the
//! end. Kills the server and removes the data directory. No assertion on
//! time: it reports.
//!
//! ```sh
//! cargo build --release && cargo run --release --example healthz_latency
//! ```

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

const REQUESTS: usize = 200;

/// Kills the server and removes its data directory, however the run ends.
struct Guard {
    child: Child,
    dir: PathBuf,
}

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// One request on a fresh connection: (status, body).
fn http(addr: &str, method: &str, path: &str, body: &str) -> Result<(u16, String), String> {
    let mut s = TcpStream::connect(addr).map_err(|e| format!("connect {addr}: {e}"))?;
    s.set_read_timeout(Some(Duration::from_secs(30)))
        .map_err(|e| e.to_string())?;
    let mut req = format!("{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n");
    if method == "POST" {
        req.push_str(&format!(
            "Content-Type: application/json\r\nContent-Length: {}\r\n",
            body.len()
        ));
    }
    req.push_str("\r\n");
    req.push_str(body);
    s.write_all(req.as_bytes())
        .map_err(|e| format!("{method} {path}: {e}"))?;
    let mut raw = Vec::new();
    s.read_to_end(&mut raw)
        .map_err(|e| format!("{method} {path}: {e}"))?;
    let text = String::from_utf8_lossy(&raw).into_owned();
    let (head, rest) = text
        .split_once("\r\n\r\n")
        .ok_or_else(|| format!("{method} {path}: no header end in {text:?}"))?;
    let status = head
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("{method} {path}: bad status line in {head:?}"))?;
    let len = head.lines().find_map(|l| {
        let (k, v) = l.split_once(':')?;
        k.trim()
            .eq_ignore_ascii_case("content-length")
            .then(|| v.trim().parse::<usize>().ok())
            .flatten()
    });
    let body = match len {
        Some(n) if n <= rest.len() => rest[..n].to_string(),
        _ => rest.to_string(),
    };
    Ok((status, body))
}

fn json(addr: &str, method: &str, path: &str, body: &str) -> Result<serde_json::Value, String> {
    let (status, text) = http(addr, method, path, body)?;
    if !(200..300).contains(&status) {
        return Err(format!("{method} {path}: HTTP {status}: {text}"));
    }
    serde_json::from_str(&text).map_err(|e| format!("{method} {path}: {e}: {text}"))
}

fn running(sweep: &serde_json::Value) -> usize {
    sweep["rows"]
        .as_array()
        .map_or(0, |r| r.iter().filter(|p| p["status"] == "running").count())
}

fn main() -> Result<(), String> {
    let bin = std::env::var_os("FILAMENT_BIN").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/release/filament"),
        PathBuf::from,
    );
    if !bin.exists() {
        return Err(format!(
            "{}: not found; run `cargo build --release` or set FILAMENT_BIN",
            bin.display()
        ));
    }
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let dir = std::env::temp_dir().join(format!("filament-healthz-{}-{nanos}", std::process::id()));
    let mut child = Command::new(&bin)
        .arg("serve")
        .args(["--addr", "127.0.0.1:0", "--data"])
        .arg(&dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn {}: {e}", bin.display()))?;
    let stderr = child.stderr.take().ok_or("no stderr")?;
    let guard = Guard { child, dir };
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let first = rx
        .recv_timeout(Duration::from_secs(20))
        .map_err(|_| "the server printed nothing within 20 s".to_string())?;
    let port: u16 = first
        .strip_prefix("filament: listening on http://127.0.0.1:")
        .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|p| p.parse().ok())
        .ok_or_else(|| format!("unexpected first line: {first}"))?;
    let workers: usize = first
        .rsplit_once(", ")
        .and_then(|(_, w)| w.split(' ').next())
        .and_then(|w| w.parse().ok())
        .ok_or_else(|| format!("no worker count in: {first}"))?;
    let addr = format!("127.0.0.1:{port}");
    println!("server: {first}");

    // 2 points per worker, ~0.37 s per cycle x 30 cycles each (release
    // build, one core): every core busy for ~20 s.
    let sps: Vec<f64> = (0..2 * workers).map(|i| 4.0 + 0.1 * i as f64).collect();
    let sweep = serde_json::json!({
        "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 400,
                 "steps_per_cycle": 2000, "cycles": 30, "tolerance": 1e-12},
        "vary": {"sp": sps},
    });
    let created = json(&addr, "POST", "/v1/sweeps", &sweep.to_string())?;
    let id = created["id"].as_str().ok_or("no sweep id")?.to_string();
    let path = format!("/v1/sweeps/{id}");
    let waited = Instant::now();
    loop {
        let s = json(&addr, "GET", &path, "")?;
        if running(&s) >= workers {
            break;
        }
        if waited.elapsed() > Duration::from_secs(10) {
            return Err(format!(
                "only {} of {workers} points running after 10 s",
                running(&s)
            ));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    println!(
        "sweep {id}: {} points, {workers} running after {:.2} s",
        2 * workers,
        waited.elapsed().as_secs_f64()
    );

    let started = Instant::now();
    let mut ms = Vec::with_capacity(REQUESTS);
    for _ in 0..REQUESTS {
        let t = Instant::now();
        let (status, body) = http(&addr, "GET", "/healthz", "")?;
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        if status != 200 {
            return Err(format!("GET /healthz: HTTP {status}: {body}"));
        }
    }
    let total = started.elapsed().as_secs_f64();
    let end = json(&addr, "GET", &path, "")?;
    ms.sort_by(f64::total_cmp);
    let rank = |p: f64| ms[((p * REQUESTS as f64).ceil() as usize).clamp(1, REQUESTS) - 1];
    println!(
        "GET /healthz x {REQUESTS} (sequential, fresh connection each, {total:.2} s): \
         p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms (min {:.3} ms)",
        rank(0.50),
        rank(0.99),
        ms[REQUESTS - 1],
        ms[0]
    );
    println!(
        "sweep still running at the end: {} (status {}, {} of {workers} workers busy, progress {})",
        if end["status"] == "running" {
            "yes"
        } else {
            "no"
        },
        end["status"],
        running(&end),
        end["progress"]
    );
    drop(guard);
    Ok(())
}
