//! Shared fixtures for the HTTP API tests: a `filament serve` child process
//! on an ephemeral loopback port (a child process, so that a test can kill
//! or restart it), a blocking HTTP client (ureq, one connection per
//! request, with deadlines), exact comparison of JSON values (serde_json
//! with correctly rounded float parsing), unique temporary data
//! directories and bounded polling of jobs and sweeps.

use serde_json::Value;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_filament");

/// How long the server may take to print its listening line.
const STARTUP_DEADLINE: Duration = Duration::from_secs(20);

/// How long connecting to the server may take.
const CONNECT_DEADLINE: Duration = Duration::from_secs(10);

/// How long one HTTP exchange may take (connect, write, read to the end).
const REQUEST_DEADLINE: Duration = Duration::from_secs(30);

/// Interval between polls of a job or sweep.
pub const POLL: Duration = Duration::from_millis(50);

/// The default deadline for a job or sweep to end.
pub const DEADLINE: Duration = Duration::from_secs(30);

// ---------------------------------------------------------------------------
// Assertions that print what was measured and what was expected.

/// Panics with "what: measured M, expected E" unless `measured == expected`.
#[track_caller]
pub fn check_eq<A, B>(what: &str, measured: A, expected: B)
where
    A: PartialEq<B> + std::fmt::Debug,
    B: std::fmt::Debug,
{
    if measured != expected {
        panic!("{what}: measured {measured:?}, expected {expected:?}");
    }
}

/// Panics with "what: measured M, expected E" unless `ok`.
#[track_caller]
pub fn check(ok: bool, what: &str, measured: impl std::fmt::Debug, expected: &str) {
    if !ok {
        panic!("{what}: measured {measured:?}, expected {expected}");
    }
}

// ---------------------------------------------------------------------------
// Tests that keep both cores busy, or time what a worker does.

static CPU_HEAVY: Mutex<()> = Mutex::new(());

/// Held for the whole of a test that keeps the simulation workers busy for
/// seconds (long jobs, big sweeps) or that times a worker (cancel within a
/// cycle), so that no two such tests share the machine's cores at once.
pub fn cpu_heavy() -> std::sync::MutexGuard<'static, ()> {
    CPU_HEAVY.lock().unwrap_or_else(|p| p.into_inner())
}

// ---------------------------------------------------------------------------
// Temporary data directories.

static DIR_COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A fresh directory under the system temp dir, removed on drop.
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        let n = DIR_COUNTER.fetch_add(1, Ordering::SeqCst);
        let nanos = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let path = std::env::temp_dir().join(format!(
            "filament-api-test-{}-{tag}-{n}-{nanos:09}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("create temp dir {}: {e}", path.display()));
        TempDir { path }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

// ---------------------------------------------------------------------------
// The HTTP client.

/// The one ureq agent of the tests: a 4xx or 5xx is a response like any
/// other (the tests check error statuses and bodies), no redirect is
/// followed (a test that wants a 3xx sees it), and no connection is kept
/// for a later request (each request opens its own: a killed or restarted
/// server leaves no stale connection behind). Deadlines: [`run`].
fn agent() -> &'static ureq::Agent {
    static AGENT: OnceLock<ureq::Agent> = OnceLock::new();
    AGENT.get_or_init(|| {
        ureq::Agent::config_builder()
            .http_status_as_error(false)
            .max_redirects(0)
            .max_idle_connections(0)
            .max_idle_connections_per_host(0)
            .timeout_connect(Some(CONNECT_DEADLINE))
            .build()
            .into()
    })
}

/// Runs one request, so that a server that hangs fails the test instead
/// of hanging it: a whole exchange within [`REQUEST_DEADLINE`]; an event
/// stream, which lasts as long as its job or sweep, its headers within
/// that and then no more than that between two reads of its body.
fn run<S: ureq::AsSendBody>(
    req: ureq::http::Request<S>,
    stream: bool,
) -> Result<ureq::http::Response<ureq::Body>, ureq::Error> {
    let config = agent().configure_request(req);
    let config = if stream {
        config
            .timeout_recv_response(Some(REQUEST_DEADLINE))
            .timeout_per_read(Some(REQUEST_DEADLINE))
    } else {
        config.timeout_global(Some(REQUEST_DEADLINE))
    };
    agent().run(config.build())
}

/// One HTTP response, read to its end.
#[derive(Debug, Clone)]
pub struct Response {
    pub status: u16,
    /// Header names lower-cased, as received.
    pub headers: Vec<(String, String)>,
    /// The body, with any chunked transfer coding removed.
    pub body: Vec<u8>,
    /// The response's `Transfer-Encoding` was chunked.
    pub chunked: bool,
}

impl Response {
    /// The first header of that name (case-insensitive).
    pub fn header(&self, name: &str) -> Option<&str> {
        let name = name.to_ascii_lowercase();
        self.headers
            .iter()
            .find(|(k, _)| *k == name)
            .map(|(_, v)| v.as_str())
    }

    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    /// The body as serde_json, numbers parsed correctly rounded (the
    /// `float_roundtrip` feature), so that they compare bit for bit: see
    /// [`Exact`].
    #[track_caller]
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "body of a {} response: measured non-JSON ({e}): {:?}, expected JSON",
                self.status,
                self.text()
            )
        })
    }
}

/// Sends one request to `addr` ("127.0.0.1:PORT") and returns the status
/// and headers, with the body left to read from the reader as it arrives
/// (an event stream, when `stream`; deadlines: [`run`]).
fn send(
    addr: &str,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&[u8]>,
    stream: bool,
) -> Result<(Response, ureq::BodyReader<'static>), ureq::Error> {
    let mut req = ureq::http::Request::builder()
        .method(method)
        .uri(format!("http://{addr}{path}"));
    let has = |name: &str| headers.iter().any(|(k, _)| k.eq_ignore_ascii_case(name));
    if body.is_some() && !has("content-type") {
        req = req.header("content-type", "application/json");
    }
    for (k, v) in headers {
        req = req.header(*k, *v);
    }
    let res = match body {
        Some(b) => run(req.body(b)?, stream)?,
        None => run(req.body(())?, stream)?,
    };
    let headers: Vec<(String, String)> = res
        .headers()
        .iter()
        .map(|(k, v)| {
            let v = String::from_utf8_lossy(v.as_bytes()).into_owned();
            (k.as_str().to_string(), v)
        })
        .collect();
    let chunked = headers.iter().any(|(k, v)| {
        k == "transfer-encoding"
            && v.to_ascii_lowercase()
                .split(',')
                .any(|t| t.trim() == "chunked")
    });
    let status = res.status().as_u16();
    let reader = res.into_body().into_reader();
    let head = Response {
        status,
        headers,
        body: Vec::new(),
        chunked,
    };
    Ok((head, reader))
}

/// Sends one request to `addr` ("127.0.0.1:PORT") and reads the response
/// to its end.
pub fn http(
    addr: &str,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&[u8]>,
) -> Result<Response, ureq::Error> {
    let (mut r, mut reader) = send(addr, method, path, headers, body, false)?;
    reader.read_to_end(&mut r.body)?;
    Ok(r)
}

/// Sends a GET (an event stream's) to `addr` ("127.0.0.1:PORT") and
/// returns the status and headers, with the body left to read
/// incrementally from the reader.
pub fn open(
    addr: &str,
    path: &str,
    headers: &[(&str, &str)],
) -> Result<(Response, ureq::BodyReader<'static>), ureq::Error> {
    send(addr, "GET", path, headers, None, true)
}

// ---------------------------------------------------------------------------
// The server under test.

/// A running `filament serve`, killed on drop.
pub struct Server {
    child: Option<Child>,
    addr: String,
    log: Arc<Mutex<Vec<String>>>,
}

/// Starts `filament serve --addr 127.0.0.1:0 --data DIR --workers 2 EXTRA...`
/// and waits (at most 20 s) for its "listening on" line.
pub fn spawn_server(data_dir: &Path, extra_args: &[&str]) -> Server {
    spawn_server_env(data_dir, extra_args, &[])
}

/// The `--store` of the backend under test: none for redb (the default),
/// or with `FILAMENT_TEST_STORE=postgres` the database standing for
/// `data_dir` in the shared throwaway cluster.
pub fn store_args(data_dir: &Path) -> Vec<String> {
    match std::env::var("FILAMENT_TEST_STORE").as_deref() {
        Ok("postgres") => {
            let cluster = crate::pg::cluster("FILAMENT_TEST_STORE=postgres")
                .unwrap_or_else(|| panic!("FILAMENT_TEST_STORE=postgres needs PostgreSQL"));
            let url = cluster.database(&crate::pg::database_for(data_dir));
            vec!["--store".into(), url]
        }
        _ => Vec::new(),
    }
}

/// [`spawn_server`] with these environment variables set (and
/// `FILAMENT_TOKEN` removed unless given, whatever the test's own
/// environment holds).
pub fn spawn_server_env(data_dir: &Path, extra_args: &[&str], env: &[(&str, &str)]) -> Server {
    let mut args: Vec<String> = vec![
        "--addr".into(),
        "127.0.0.1:0".into(),
        "--data".into(),
        data_dir.display().to_string(),
        "--workers".into(),
        "2".into(),
    ];
    args.extend(store_args(data_dir));
    args.extend(extra_args.iter().map(|a| a.to_string()));
    spawn_process("serve", &args, env)
}

/// Starts `filament SUBCOMMAND ARGS...` and waits (at most 20 s) for its
/// first stderr line, "filament: listening on http://127.0.0.1:PORT" for
/// `serve`, "filament: worker running" for `worker`.
pub fn spawn_process(subcommand: &str, args: &[String], env: &[(&str, &str)]) -> Server {
    let mut cmd = Command::new(BIN);
    cmd.env_remove("FILAMENT_TOKEN");
    cmd.env_remove("FILAMENT_STORE");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd
        .arg(subcommand)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn {BIN} {subcommand}: {e}"));
    let stderr = child.stderr.take().expect("piped stderr");
    let log = Arc::new(Mutex::new(Vec::new()));
    let (tx, rx) = mpsc::channel();
    drain(stderr, Arc::clone(&log), tx);
    let line = match rx.recv_timeout(STARTUP_DEADLINE) {
        Ok(line) => line,
        Err(_) => {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "server start: measured no first stderr line within {STARTUP_DEADLINE:?} \
                 (log {:?}), expected \"filament: listening on http://127.0.0.1:PORT (...)\"",
                log.lock().map(|l| l.clone()).unwrap_or_default()
            );
        }
    };
    if subcommand == "worker" && line.starts_with("filament: worker running") {
        return Server {
            child: Some(child),
            addr: String::new(),
            log,
        };
    }
    let port = line
        .strip_prefix("filament: listening on http://127.0.0.1:")
        .and_then(|rest| rest.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|p| p.parse::<u16>().ok());
    let Some(port) = port else {
        let _ = child.kill();
        let _ = child.wait();
        panic!(
            "server start: measured first stderr line {line:?}, \
             expected \"filament: listening on http://127.0.0.1:PORT (...)\""
        );
    };
    Server {
        child: Some(child),
        addr: format!("127.0.0.1:{port}"),
        log,
    }
}

/// Reads stderr lines until EOF: the first one goes to `first`, all are kept.
fn drain(stderr: ChildStderr, log: Arc<Mutex<Vec<String>>>, first: mpsc::Sender<String>) {
    std::thread::spawn(move || {
        let mut first = Some(first);
        for line in BufReader::new(stderr).lines() {
            let Ok(line) = line else { break };
            if let Some(tx) = first.take() {
                let _ = tx.send(line.clone());
            }
            if let Ok(mut l) = log.lock() {
                l.push(line);
            }
        }
    });
}

impl Server {
    /// `http://127.0.0.1:PORT`.
    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// What the server has written to stderr so far.
    pub fn log(&self) -> Vec<String> {
        self.log.lock().map(|l| l.clone()).unwrap_or_default()
    }

    /// Sends one request and reads the response to its end.
    #[track_caller]
    pub fn request(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: Option<&[u8]>,
    ) -> Response {
        http(&self.addr, method, path, headers, body)
            .unwrap_or_else(|e| self.no_response(method, path, e))
    }

    /// Sends a GET and returns the status and headers, with the body left
    /// to read incrementally from the reader (an event stream).
    #[track_caller]
    pub fn open(
        &self,
        path: &str,
        headers: &[(&str, &str)],
    ) -> (Response, ureq::BodyReader<'static>) {
        open(&self.addr, path, headers).unwrap_or_else(|e| self.no_response("GET", path, e))
    }

    #[track_caller]
    fn no_response(&self, method: &str, path: &str, e: ureq::Error) -> ! {
        panic!(
            "{method} {}{path}: measured error {e}, expected a response (server log {:?})",
            self.url(),
            self.log()
        )
    }

    #[track_caller]
    pub fn get(&self, path: &str) -> Response {
        self.request("GET", path, &[], None)
    }

    #[track_caller]
    pub fn post(&self, path: &str, body: &str) -> Response {
        self.request("POST", path, &[], Some(body.as_bytes()))
    }

    /// The server's process id.
    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, Child::id)
    }

    /// Sends SIGTERM with the system's `kill` command.
    #[track_caller]
    pub fn terminate(&self) {
        let pid = self.pid().to_string();
        let st = Command::new("kill")
            .args(["-TERM", pid.as_str()])
            .status()
            .unwrap_or_else(|e| panic!("run kill -TERM {pid}: {e}"));
        check(st.success(), &format!("kill -TERM {pid}"), st, "success");
    }

    /// Waits at most `deadline` for the process to exit; its exit status,
    /// or None if it is still running (it is then left running).
    pub fn wait_exit(&mut self, deadline: Duration) -> Option<ExitStatus> {
        let start = Instant::now();
        loop {
            let c = self.child.as_mut()?;
            if let Ok(Some(st)) = c.try_wait() {
                self.child = None;
                return Some(st);
            }
            if start.elapsed() > deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// SIGKILL, and wait for the process to be gone (its store lock with it).
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.kill();
    }
}

// ---------------------------------------------------------------------------
// Jobs and sweeps.

/// Whether a status string is one a job or sweep never leaves.
pub fn is_final(status: &str) -> bool {
    matches!(status, "succeeded" | "failed" | "cancelled")
}

/// The `id` of a 202 answer to a POST, checking the status and `Location`.
#[track_caller]
pub fn created_id(r: &Response, collection: &str) -> String {
    check_eq(
        &format!("status of POST /v1/{collection} (body {})", r.text()),
        r.status,
        202,
    );
    let id = r.json()["id"]
        .as_str()
        .unwrap_or_else(|| {
            panic!(
                "POST /v1/{collection}: measured body {}, expected an id",
                r.text()
            )
        })
        .to_string();
    check_eq(
        &format!("Location header of POST /v1/{collection}"),
        r.header("location"),
        Some(format!("/v1/{collection}/{id}").as_str()),
    );
    id
}

/// Submits a job spec (JSON text) and returns its id.
#[track_caller]
pub fn submit_job(server: &Server, spec: &str) -> String {
    created_id(&server.post("/v1/jobs", spec), "jobs")
}

/// Submits a sweep (JSON text) and returns its id.
#[track_caller]
pub fn submit_sweep(server: &Server, sweep: &str) -> String {
    created_id(&server.post("/v1/sweeps", sweep), "sweeps")
}

/// GET `path` every 50 ms until `done` holds for its JSON (200 required),
/// at most until `deadline`; returns that JSON.
#[track_caller]
pub fn poll_until(
    server: &Server,
    path: &str,
    deadline: Duration,
    what: &str,
    done: impl Fn(&Value) -> bool,
) -> Value {
    let start = Instant::now();
    let max_polls = (deadline.as_millis() / POLL.as_millis()) as usize + 1;
    let mut last = Value::Null;
    for _ in 0..max_polls {
        let r = server.get(path);
        check_eq(
            &format!("status of GET {path} (body {})", r.text()),
            r.status,
            200,
        );
        last = r.json();
        if done(&last) {
            return last;
        }
        if start.elapsed() > deadline {
            break;
        }
        std::thread::sleep(POLL);
    }
    panic!(
        "GET {path}: measured {last} after {:.1} s, expected {what} within {deadline:?}",
        start.elapsed().as_secs_f64()
    );
}

/// Polls a job until it has a final status; returns its JSON.
#[track_caller]
pub fn wait_for_job(server: &Server, id: &str, deadline: Duration) -> Value {
    poll_until(
        server,
        &format!("/v1/jobs/{id}"),
        deadline,
        "a final status",
        |j| is_final(j["status"].as_str().unwrap_or_default()),
    )
}

/// Polls a sweep until it has a final status; returns its JSON.
#[track_caller]
pub fn wait_for_sweep(server: &Server, id: &str, deadline: Duration) -> Value {
    poll_until(
        server,
        &format!("/v1/sweeps/{id}"),
        deadline,
        "a final status",
        |s| is_final(s["status"].as_str().unwrap_or_default()),
    )
}

/// Checks a `/healthz` answer: 200, status ok and this crate's version.
#[track_caller]
pub fn check_health(r: &Response, what: &str) {
    check_eq(&format!("{what}: HTTP status"), r.status, 200);
    let h = r.json();
    check_eq(
        &format!("{what}: status field"),
        h["status"].as_str(),
        Some("ok"),
    );
    check_eq(
        &format!("{what}: version field"),
        h["version"].as_str(),
        Some(env!("CARGO_PKG_VERSION")),
    );
}

/// Checks the shape `{"error": {"code", "message", "field"?}}` with this
/// status, code and (when given) field, served as JSON; returns the error.
#[track_caller]
pub fn check_error(r: &Response, status: u16, code: &str, field: Option<&str>) -> Value {
    let body = r.text();
    check_eq(&format!("HTTP status (body {body})"), r.status, status);
    let ct = r.header("content-type").unwrap_or_default();
    check(
        ct.starts_with("application/json"),
        &format!("content-type of the {status} error"),
        ct,
        "application/json",
    );
    let v = r.json();
    let e = &v["error"];
    check(e.is_object(), "error body", &body, "{\"error\": {...}}");
    check_eq(
        &format!("error.code (body {body})"),
        e["code"].as_str(),
        Some(code),
    );
    let msg = e["message"].as_str().unwrap_or_default();
    check(
        !msg.is_empty(),
        "error.message",
        &body,
        "a non-empty string",
    );
    if let Some(f) = field {
        check_eq(
            &format!("error.field (body {body})"),
            e["field"].as_str(),
            Some(f),
        );
    }
    e.clone()
}

/// Runs `filament run -` with `spec` on stdin; returns stdout.
#[track_caller]
pub fn cli_run(spec: &str) -> String {
    let mut child = Command::new(BIN)
        .args(["run", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn {BIN} run -: {e}"));
    child
        .stdin
        .take()
        .expect("piped stdin")
        .write_all(spec.as_bytes())
        .expect("write spec to stdin");
    let out = child.wait_with_output().expect("wait for filament run");
    check(
        out.status.success(),
        &format!(
            "exit of `filament run -` (stderr {:?})",
            String::from_utf8_lossy(&out.stderr)
        ),
        out.status,
        "success",
    );
    String::from_utf8(out.stdout).expect("utf-8 stdout")
}

// ---------------------------------------------------------------------------
// Exact comparison of JSON values.

/// What the tests ask of a JSON value beyond serde_json's own API: members
/// by path, numbers as f64, and comparisons in which a number is equal
/// only to the same number (bit for bit: -0.0 is not 0.0, and 1 is not
/// 1.0). With `float_roundtrip` (the dev-dependency turns it on) serde_json
/// parses a number to the f64 nearest its text and writes an f64 as the
/// shortest text that parses back to it, so two numbers the service wrote
/// compare equal here exactly when their texts are the same; objects
/// compare regardless of key order.
pub trait Exact {
    /// Follows a path of object keys; panics naming the first missing one.
    fn at(&self, path: &[&str]) -> &Value;
    /// A number, as f64 (correctly rounded from its text).
    fn f64(&self) -> f64;
    /// Removes every member named `key`, at any depth (e.g. wall-clock
    /// timings, which no two runs share).
    fn remove_everywhere(&mut self, key: &str);
    /// Every place where `self` and `other` differ, as "path: a vs b".
    fn differences(&self, other: &Value) -> Vec<String>;
    /// The first place where `self` and `other` differ, as "path: a vs b".
    fn first_difference(&self, other: &Value) -> Option<String> {
        self.differences(other).into_iter().next()
    }
    /// `self` and `other` are the same JSON, numbers bit for bit.
    fn same(&self, other: &Value) -> bool {
        self.differences(other).is_empty()
    }
}

impl Exact for Value {
    #[track_caller]
    fn at(&self, path: &[&str]) -> &Value {
        let mut v = self;
        for k in path {
            v = v.get(k).unwrap_or_else(|| {
                panic!("JSON path {path:?}: measured no member {k:?}, expected one")
            });
        }
        v
    }

    #[track_caller]
    fn f64(&self) -> f64 {
        self.as_f64()
            .unwrap_or_else(|| panic!("measured {self}, expected a JSON number"))
    }

    fn remove_everywhere(&mut self, key: &str) {
        match self {
            Value::Object(m) => {
                m.remove(key);
                m.values_mut().for_each(|v| v.remove_everywhere(key));
            }
            Value::Array(a) => a.iter_mut().for_each(|v| v.remove_everywhere(key)),
            _ => {}
        }
    }

    fn differences(&self, other: &Value) -> Vec<String> {
        fn walk(a: &Value, b: &Value, path: &mut String, out: &mut Vec<String>) {
            match (a, b) {
                (Value::Object(x), Value::Object(y)) => {
                    let keys: std::collections::BTreeSet<&String> =
                        x.keys().chain(y.keys()).collect();
                    for k in keys {
                        let n = path.len();
                        path.push('.');
                        path.push_str(k);
                        match (x.get(k), y.get(k)) {
                            (Some(p), Some(q)) => walk(p, q, path, out),
                            (p, q) => out.push(format!("{path}: {} vs {}", show(p), show(q))),
                        }
                        path.truncate(n);
                    }
                }
                (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
                    for (i, (p, q)) in x.iter().zip(y).enumerate() {
                        let n = path.len();
                        path.push_str(&format!("[{i}]"));
                        walk(p, q, path, out);
                        path.truncate(n);
                    }
                }
                (Value::Array(x), Value::Array(y)) => {
                    out.push(format!("{path}: length {} vs {}", x.len(), y.len()))
                }
                // Numbers by their text: f64's == would take -0.0 for 0.0.
                (Value::Number(p), Value::Number(q)) if p.to_string() == q.to_string() => {}
                (Value::Number(_), _) | (_, Value::Number(_)) => {
                    out.push(format!("{path}: {a} vs {b}"))
                }
                (p, q) if p == q => {}
                (p, q) => out.push(format!("{path}: {p} vs {q}")),
            }
        }
        let mut out = Vec::new();
        walk(self, other, &mut String::new(), &mut out);
        out
    }
}

fn show(v: Option<&Value>) -> String {
    v.map_or_else(|| "(absent)".to_string(), Value::to_string)
}
