//! The Docker fixtures of the container tests: the `docker` CLI as a user
//! runs it (no client library), containers and volumes removed on drop,
//! published ports on loopback and a small HTTP client with deadlines.
//!
//! A test calls [`engine`] first: without a Docker engine or without the
//! image (`deploy/build-image.sh` builds `filament:latest`) it returns false
//! after printing why, so the test passes with that note; with
//! `FILAMENT_REQUIRE_DOCKER` set (CI sets it) it panics instead.

#![allow(dead_code)]

use serde_json::Value;
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The image under test.
pub const IMAGE: &str = "filament:latest";

/// How long one HTTP exchange may take.
const REQUEST_DEADLINE: Duration = Duration::from_secs(20);

/// Whether the engine and the image are there (once per process); see the
/// module docs.
pub fn engine(test: &str, images: &[&str]) -> bool {
    static ENGINE: OnceLock<Result<(), String>> = OnceLock::new();
    let found = ENGINE.get_or_init(|| {
        let out = Command::new("docker")
            .args(["version", "--format", "{{.Server.Version}}"])
            .stdin(Stdio::null())
            .output();
        match out {
            Ok(o) if o.status.success() => Ok(()),
            Ok(o) => Err(format!(
                "no Docker engine answers (docker version: {})",
                String::from_utf8_lossy(&o.stderr).trim()
            )),
            Err(e) => Err(format!("no docker command ({e})")),
        }
    });
    let why = match found {
        Err(why) => Some(why.clone()),
        Ok(()) => images
            .iter()
            .find(|i| !image_exists(i))
            .map(|i| format!("no image {i} (build it with deploy/build-image.sh)")),
    };
    match why {
        None => true,
        Some(why) if std::env::var_os("FILAMENT_REQUIRE_DOCKER").is_some() => {
            panic!("{test}: FILAMENT_REQUIRE_DOCKER is set but {why}")
        }
        Some(why) => {
            println!("{test}: skipped: {why}");
            false
        }
    }
}

pub fn image_exists(image: &str) -> bool {
    Command::new("docker")
        .args(["image", "inspect", image])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// `docker ARGS`, whatever its exit status.
pub fn docker_output(args: &[&str]) -> Output {
    Command::new("docker")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap_or_else(|e| panic!("run docker {args:?}: {e}"))
}

/// `docker ARGS`, which must succeed; its stdout, trimmed.
#[track_caller]
pub fn docker(args: &[&str]) -> String {
    let out = docker_output(args);
    assert!(
        out.status.success(),
        "docker {}: measured {} (stderr: {}), expected success",
        args.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stderr).trim()
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// A name no other test or run uses: `filament-test-PID-TAG-N`.
pub fn unique(tag: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "filament-test-{}-{tag}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    )
}

/// A container of this test, removed (with its anonymous volumes) on drop.
pub struct Container {
    pub name: String,
}

impl Container {
    /// `docker run -d --name NAME ARGS...`; ARGS end with the image and its
    /// command.
    #[track_caller]
    pub fn run(tag: &str, args: &[&str]) -> Container {
        let name = unique(tag);
        let mut all = vec!["run", "-d", "--name", &name];
        all.extend_from_slice(args);
        docker(&all);
        Container { name }
    }

    /// `filament serve` in the image on 0.0.0.0:8080, published on a
    /// loopback port, data in /data: `docker run -d DOCKER_ARGS... -p
    /// 127.0.0.1::8080 IMAGE serve --addr 0.0.0.0:8080 --data /data
    /// SERVE_ARGS...`.
    #[track_caller]
    pub fn serve(tag: &str, docker_args: &[&str], serve_args: &[&str]) -> Container {
        let mut all = docker_args.to_vec();
        all.extend_from_slice(&[
            "-p",
            "127.0.0.1::8080",
            IMAGE,
            "serve",
            "--addr",
            "0.0.0.0:8080",
        ]);
        all.extend_from_slice(&["--data", "/data"]);
        all.extend_from_slice(serve_args);
        Container::run(tag, &all)
    }

    /// The loopback address ("127.0.0.1:PORT") a container port is
    /// published on (`-p 127.0.0.1::PORT`).
    pub fn published(&self, port: u16) -> String {
        let out = docker(&["port", &self.name, &format!("{port}/tcp")]);
        out.lines()
            .find(|l| l.starts_with("127.0.0.1:"))
            .unwrap_or_else(|| panic!("docker port {} {port}: {out}", self.name))
            .to_string()
    }

    /// `docker inspect -f FORMAT`.
    pub fn inspect(&self, format: &str) -> String {
        docker(&["inspect", "-f", format, &self.name])
    }

    /// The container's logs (stdout and stderr).
    pub fn logs(&self) -> String {
        let out = docker_output(&["logs", &self.name]);
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    }

    /// Polls the healthcheck until `healthy`; panics after `deadline`
    /// naming the last status and the logs.
    #[track_caller]
    pub fn wait_healthy(&self, deadline: Duration) -> Duration {
        let start = Instant::now();
        let mut last = String::new();
        while start.elapsed() < deadline {
            last = self.inspect("{{.State.Health.Status}}");
            if last == "healthy" {
                return start.elapsed();
            }
            std::thread::sleep(Duration::from_millis(250));
        }
        panic!(
            "{}: health status {last:?} after {deadline:?}, expected healthy (logs: {})",
            self.name,
            self.logs()
        );
    }
}

impl Drop for Container {
    fn drop(&mut self) {
        let _ = docker_output(&["rm", "-f", "-v", &self.name]);
    }
}

/// A named volume of this test, removed on drop (after its containers:
/// declare it first).
pub struct Volume {
    pub name: String,
}

impl Volume {
    pub fn new(tag: &str) -> Volume {
        let name = unique(tag);
        docker(&["volume", "create", &name]);
        Volume { name }
    }
}

impl Drop for Volume {
    fn drop(&mut self) {
        let _ = docker_output(&["volume", "rm", "-f", &self.name]);
    }
}

/// A private network of this test, removed on drop (declare it first).
pub struct Network {
    pub name: String,
}

impl Network {
    pub fn new(tag: &str) -> Network {
        let name = unique(tag);
        docker(&["network", "create", &name]);
        Network { name }
    }
}

impl Drop for Network {
    fn drop(&mut self) {
        let _ = docker_output(&["network", "rm", &self.name]);
    }
}

// ---------------------------------------------------------------------------
// HTTP to a published port.

/// One HTTP answer, read to its end.
#[derive(Debug, Clone)]
pub struct Answer {
    pub status: u16,
    pub retry_after: Option<String>,
    pub body: String,
}

impl Answer {
    #[track_caller]
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {} {}", self.status, self.body))
    }
}

fn agent() -> &'static ureq::Agent {
    static AGENT: OnceLock<ureq::Agent> = OnceLock::new();
    AGENT.get_or_init(|| {
        ureq::Agent::config_builder()
            .http_status_as_error(false)
            .max_redirects(0)
            .max_idle_connections(0)
            .max_idle_connections_per_host(0)
            .timeout_global(Some(REQUEST_DEADLINE))
            .build()
            .into()
    })
}

/// `METHOD http://ADDR/PATH` with the bearer `token` if given and a JSON
/// `body` if given; Err for a failure to connect or read (no answer).
pub fn try_call(
    addr: &str,
    method: &str,
    path: &str,
    token: Option<&str>,
    body: Option<&str>,
) -> Result<Answer, String> {
    let mut req = ureq::http::Request::builder()
        .method(method)
        .uri(format!("http://{addr}{path}"));
    if let Some(t) = token {
        req = req.header("authorization", format!("Bearer {t}"));
    }
    let res = match body {
        Some(b) => {
            let req = req
                .header("content-type", "application/json")
                .body(b.as_bytes())
                .map_err(|e| e.to_string())?;
            agent().run(req)
        }
        None => agent().run(req.body(()).map_err(|e| e.to_string())?),
    };
    let mut res = res.map_err(|e| e.to_string())?;
    let status = res.status().as_u16();
    let retry_after = res
        .headers()
        .get("retry-after")
        .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned());
    let body = res.body_mut().read_to_string().map_err(|e| e.to_string())?;
    Ok(Answer {
        status,
        retry_after,
        body,
    })
}

/// [`try_call`] that must get an answer.
#[track_caller]
pub fn call(
    addr: &str,
    method: &str,
    path: &str,
    token: Option<&str>,
    body: Option<&str>,
) -> Answer {
    try_call(addr, method, path, token, body)
        .unwrap_or_else(|e| panic!("{method} http://{addr}{path}: no answer: {e}"))
}

/// Polls `GET path` until `done` holds of its JSON, at most `deadline`;
/// the last answer.
#[track_caller]
pub fn poll(
    addr: &str,
    path: &str,
    token: Option<&str>,
    deadline: Duration,
    what: &str,
    done: impl Fn(&Value) -> bool,
) -> Value {
    let start = Instant::now();
    let mut last = Value::Null;
    while start.elapsed() < deadline {
        if let Ok(a) = try_call(addr, "GET", path, token, None) {
            if a.status == 200 {
                last = a.json();
                if done(&last) {
                    return last;
                }
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    panic!("{what}: not within {deadline:?}; last GET {path}: {last}");
}

/// Polls `GET /readyz` until 200, at most `deadline`; how long it took.
#[track_caller]
pub fn wait_ready(addr: &str, deadline: Duration) -> Duration {
    let start = Instant::now();
    while start.elapsed() < deadline {
        if try_call(addr, "GET", "/readyz", None, None).is_ok_and(|a| a.status == 200) {
            return start.elapsed();
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    panic!("GET http://{addr}/readyz: no 200 within {deadline:?}");
}

/// The job's status field.
pub fn status(v: &Value) -> &str {
    v["status"].as_str().unwrap_or("")
}

/// Whether a status is final.
pub fn is_final(s: &str) -> bool {
    matches!(s, "succeeded" | "failed" | "cancelled")
}

/// The id of a 202 answer's resource (`{"id": ...}`).
#[track_caller]
pub fn created(a: &Answer, what: &str) -> String {
    assert_eq!(a.status, 202, "{what}: {} {}", a.status, a.body);
    a.json()["id"]
        .as_str()
        .unwrap_or_else(|| panic!("{what}: no id in {}", a.body))
        .to_string()
}

/// `git rev-parse --short HEAD` of this repository.
pub fn head_commit() -> String {
    let out = Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("git rev-parse: {e}"));
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}
