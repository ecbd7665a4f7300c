//! A headless Chromium driven over WebDriver: chromedriver started on a
//! free loopback port, a fresh profile directory, the flags without which
//! Chromium stalls on a machine with no network, and the browser's console
//! log (`goog:loggingPrefs`) read back with chromedriver's log command.

use crate::helpers::TempDir;
use fantoccini::wd::WebDriverCompatibleCommand;
use fantoccini::{Client, ClientBuilder};
use serde_json::{json, Value};
use std::net::{TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Debian's `chromium` and `chromium-driver` packages, unless
/// `FILAMENT_CHROMIUM` or `FILAMENT_CHROMEDRIVER` name others.
fn chromium() -> String {
    std::env::var("FILAMENT_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into())
}

fn chromedriver() -> String {
    std::env::var("FILAMENT_CHROMEDRIVER").unwrap_or_else(|_| "/usr/bin/chromedriver".into())
}

/// How long chromedriver may take to accept connections.
const DRIVER_DEADLINE: Duration = Duration::from_secs(20);

/// Whether the browser test can run here: None when it can, or why not.
pub fn missing() -> Option<String> {
    let absent: Vec<String> = [chromium(), chromedriver()]
        .into_iter()
        .filter(|p| !std::path::Path::new(p).exists())
        .collect();
    (!absent.is_empty()).then(|| format!("{} not installed", absent.join(" and ")))
}

/// A chromedriver process and a browser session on it; both end on drop,
/// the session first (killing chromedriver alone would leave Chromium
/// running).
pub struct Browser {
    pub client: Client,
    driver: Child,
    port: u16,
    session: String,
    profile: TempDir,
}

/// A port that was free a moment ago (chromedriver takes a port number,
/// not a socket).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .unwrap_or_else(|e| panic!("find a free port: {e}"))
}

fn wait_until_listening(port: u16, driver: &mut Child) {
    let start = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        if let Ok(Some(st)) = driver.try_wait() {
            panic!("chromedriver exited with {st} before listening on port {port}");
        }
        if start.elapsed() > DRIVER_DEADLINE {
            panic!("chromedriver: not listening on port {port} within {DRIVER_DEADLINE:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

impl Browser {
    /// Starts chromedriver and a headless Chromium with a window of
    /// `width` x `height` CSS pixels.
    pub async fn start(width: u32, height: u32) -> Browser {
        let port = free_port();
        let mut driver = Command::new(chromedriver())
            .arg(format!("--port={port}"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("spawn {}: {e}", chromedriver()));
        wait_until_listening(port, &mut driver);
        let profile = TempDir::new("chromium-profile");
        let caps = json!({
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium(),
                "args": [
                    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                    "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync",
                    "--disable-dev-shm-usage", "--hide-scrollbars",
                    format!("--user-data-dir={}", profile.path().display()),
                    format!("--window-size={width},{height}"),
                ],
                "prefs": {
                    "download.default_directory": profile.path().join("downloads"),
                    "download.prompt_for_download": false,
                },
            },
            "goog:loggingPrefs": {"browser": "ALL"},
        });
        let Value::Object(caps) = caps else {
            unreachable!("a JSON object literal")
        };
        let client = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps)
            .connect(&format!("http://127.0.0.1:{port}"))
            .await
            .unwrap_or_else(|e| panic!("start a Chromium session on chromedriver: {e}"));
        let session = client.session_id().await.ok().flatten().unwrap_or_default();
        Browser {
            client,
            driver,
            port,
            session,
            profile,
        }
    }

    /// Where the browser saves downloads (inside its throwaway profile).
    pub fn downloads(&self) -> std::path::PathBuf {
        self.profile.path().join("downloads")
    }

    /// The browser console's entries since the last call (chromedriver
    /// hands each entry out once): `{level, message, source, timestamp}`.
    pub async fn console(&self) -> Vec<Value> {
        let v = self
            .client
            .issue_cmd(BrowserLog)
            .await
            .unwrap_or_else(|e| panic!("read the browser console log: {e}"));
        v.as_array().cloned().unwrap_or_default()
    }

    /// The value of a script's `return`.
    pub async fn eval(&self, script: &str) -> Value {
        self.client
            .execute(script, vec![])
            .await
            .unwrap_or_else(|e| panic!("execute {script:?}: {e}"))
    }

    /// Polls `script` (a function body returning a value) until `done`
    /// holds for its value or `deadline` passes; the last value either way,
    /// with whether `done` held.
    pub async fn poll(
        &self,
        script: &str,
        deadline: Duration,
        done: impl Fn(&Value) -> bool,
    ) -> (bool, Value) {
        let start = Instant::now();
        loop {
            let v = self.eval(script).await;
            if done(&v) {
                return (true, v);
            }
            if start.elapsed() > deadline {
                return (false, v);
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        // Blocking, so that it also runs while a failed test unwinds.
        let _ = crate::helpers::http(
            &format!("127.0.0.1:{}", self.port),
            "DELETE",
            &format!("/session/{}", self.session),
            &[],
            None,
        );
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// chromedriver's `POST /session/{id}/se/log` for the `browser` log: the
/// console messages, uncaught errors and failed loads, which no script in
/// the page could see all of (a failed load of the page's own assets
/// happens before any script runs).
#[derive(Debug)]
struct BrowserLog;

impl WebDriverCompatibleCommand for BrowserLog {
    fn endpoint(
        &self,
        base_url: &url::Url,
        session_id: Option<&str>,
    ) -> Result<url::Url, url::ParseError> {
        base_url.join(&format!(
            "session/{}/se/log",
            session_id.unwrap_or_default()
        ))
    }

    fn method_and_body(&self, _request_url: &url::Url) -> (http::Method, Option<String>) {
        (
            http::Method::POST,
            Some(r#"{"type": "browser"}"#.to_string()),
        )
    }
}
