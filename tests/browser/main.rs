//! The browser page in a real headless Chromium (Debian's `chromium` and
//! `chromium-driver`) against a real `filament serve` child process: a
//! sweep submitted through the form, its progress followed to the end
//! without a reload, its plots with one marker per point, its CSV
//! downloaded, a point's job
//! page, a validation error beside its field, a phone-sized window without
//! horizontal scrolling, the token prompt, and a browser console free of
//! errors. The screenshots are kept as artefacts in `target/browser/`:
//! `sweep.png` and `list.png` (a laptop), `sweep-phone.png` and
//! `list-phone.png`.
//!
//! Without Chromium or chromedriver the test prints a line saying it
//! skipped and passes, unless `FILAMENT_REQUIRE_BROWSER=1` (CI sets it).
//! `FILAMENT_CHROMIUM` and `FILAMENT_CHROMEDRIVER` name other binaries
//! than Debian's `/usr/bin/chromium` and `/usr/bin/chromedriver`.

// Shared with tests/api/ (the server child process, the HTTP client, the
// checks); this test uses part of them (and none of its re-exports).
#[allow(dead_code, unused_imports)]
#[path = "../api/helpers.rs"]
mod helpers;
#[path = "../support/pg.rs"]
mod pg;

mod driver;

use driver::Browser;
use fantoccini::key::Key;
use fantoccini::Locator;
use helpers::{check, check_eq, spawn_server, TempDir};
use serde_json::Value;
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

/// How long the small sweep may take to end, on a loaded 2-core machine.
const SWEEP_DEADLINE: Duration = Duration::from_secs(120);

/// How long a page may take to show what it loads.
const PAGE_DEADLINE: Duration = Duration::from_secs(20);

/// A sweep posted to the API, as a lab script would (two points of about
/// two seconds each).
const SCRIPT_SWEEP: &str = r#"{"base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 3, "beads": 20,
  "steps_per_cycle": 100, "cycles": 120, "tolerance": 1e-9}, "vary": {"sp": [3, 4]}}"#;

/// Points of the sweep the test submits.
const POINTS: usize = 4;

/// Whether to run: false (after a printed line) when the browser is
/// missing and not required.
fn browser_available(test: &str) -> bool {
    let Some(why) = driver::missing() else {
        return true;
    };
    if std::env::var("FILAMENT_REQUIRE_BROWSER").as_deref() == Ok("1") {
        panic!("{test}: FILAMENT_REQUIRE_BROWSER=1 but {why} (apt-get install chromium chromium-driver)");
    }
    // Straight to the process's stderr: libtest captures println! and
    // eprintln! of a passing test, and this line must be seen.
    let line =
        format!("{test}: skipped: {why} (apt-get install chromium chromium-driver to run it)\n");
    let _ = std::io::stderr().lock().write_all(line.as_bytes());
    false
}

/// Where the screenshot is kept: `target/browser/`.
fn artefact_dir() -> PathBuf {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let dir = tmp.parent().map_or(tmp.clone(), |t| t.join("browser"));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("create {}: {e}", dir.display()));
    dir
}

/// Keeps a screenshot of the window in `target/browser/NAME`.
async fn screenshot(b: &Browser, name: &str) {
    let png = b
        .client
        .screenshot()
        .await
        .unwrap_or_else(|e| panic!("screenshot {name}: {e}"));
    check(png.starts_with(b"\x89PNG"), name, png.len(), "a PNG");
    let path = artefact_dir().join(name);
    std::fs::write(&path, png).unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
}

/// Types `value` into the input `#id`, replacing what it held.
async fn fill(b: &Browser, id: &str, value: &str) {
    let e = b
        .client
        .find(Locator::Css(&format!("#{id}")))
        .await
        .unwrap_or_else(|e| panic!("find #{id}: {e}"));
    e.clear()
        .await
        .unwrap_or_else(|e| panic!("clear #{id}: {e}"));
    e.send_keys(value)
        .await
        .unwrap_or_else(|e| panic!("type into #{id}: {e}"));
}

async fn select(b: &Browser, id: &str, value: &str) {
    b.client
        .find(Locator::Css(&format!("#{id}")))
        .await
        .unwrap_or_else(|e| panic!("find #{id}: {e}"))
        .select_by_value(value)
        .await
        .unwrap_or_else(|e| panic!("select {value} in #{id}: {e}"));
}

async fn click(b: &Browser, css: &str) {
    b.client
        .find(Locator::Css(css))
        .await
        .unwrap_or_else(|e| panic!("find {css}: {e}"))
        .click()
        .await
        .unwrap_or_else(|e| panic!("click {css}: {e}"));
}

async fn goto(b: &Browser, url: &str) {
    b.client
        .goto(url)
        .await
        .unwrap_or_else(|e| panic!("open {url}: {e}"));
}

/// A text the page shows, polled until `done` holds for it.
async fn wait_text(b: &Browser, css: &str, what: &str, done: impl Fn(&str) -> bool) -> String {
    let script =
        format!("const e = document.querySelector({css:?}); return e ? e.textContent : null;");
    let (ok, v) = b
        .poll(&script, PAGE_DEADLINE, |v| v.as_str().is_some_and(&done))
        .await;
    check(ok, what, &v, "the text the page should show");
    v.as_str().unwrap_or_default().to_string()
}

/// The markers of the "simulation" curve in one of the sweep's plots.
fn markers_script(y: &str) -> String {
    format!(
        r#"return document.querySelectorAll('#plot-{y} svg g.series[data-name="simulation"] circle').length;"#
    )
}

/// Console entries at level SEVERE (errors, failed loads, uncaught
/// exceptions).
fn errors(entries: &[Value]) -> Vec<&Value> {
    entries
        .iter()
        .filter(|e| e["level"].as_str() == Some("SEVERE"))
        .collect()
}

/// Submits the small sweep through the form; the sweep page's URL.
async fn submit_sweep(b: &Browser, base: &str) -> String {
    goto(b, &format!("{base}/")).await;
    b.client
        .wait()
        .at_most(PAGE_DEADLINE)
        .for_element(Locator::Css("#sweep-form"))
        .await
        .unwrap_or_else(|e| panic!("the form at /: {e}"));
    select(b, "drive", "heave").await;
    fill(b, "amplitude", "0.1").await;
    select(b, "vary", "sp").await;
    fill(b, "from", "2").await;
    fill(b, "to", "5").await;
    fill(b, "steps", &POINTS.to_string()).await;
    // Converged to 1e-9 only after many cycles: each point runs long
    // enough (about a second) that the page has to follow it live.
    fill(b, "tolerance", "1e-9").await;
    click(b, "#sweep-form details summary").await;
    fill(b, "beads", "20").await;
    fill(b, "steps_per_cycle", "100").await;
    fill(b, "cycles", "120").await;
    fill(b, "snapshots", "6").await;
    click(b, "#submit-sweep").await;
    let (ok, url) = b
        .poll("return location.pathname;", PAGE_DEADLINE, |v| {
            v.as_str().is_some_and(|p| p.starts_with("/sweeps/swp-"))
        })
        .await;
    check(ok, "the page after submitting", &url, "/sweeps/swp-...");
    format!("{base}{}", url.as_str().unwrap_or_default())
}

/// Follows the sweep page until the sweep has succeeded: the progress text
/// seen, every distinct one, in order.
async fn follow_to_the_end(b: &Browser) -> Vec<String> {
    let script = "const s = document.getElementById('sweep-status'); \
                  const p = document.querySelector('#sweep-progress .progress-text'); \
                  return s && p ? [s.textContent, p.textContent, window.__notReloaded === true] : null;";
    let mut seen: Vec<String> = Vec::new();
    let start = std::time::Instant::now();
    loop {
        let v = b.eval(script).await;
        if let Some(a) = v.as_array() {
            let line = format!(
                "{} {}",
                a[0].as_str().unwrap_or(""),
                a[1].as_str().unwrap_or("")
            );
            check(
                a[2] == Value::Bool(true),
                "page not reloaded while following",
                &v,
                "true",
            );
            if seen.last() != Some(&line) {
                seen.push(line.clone());
            }
            if line.starts_with("succeeded") || line.starts_with("failed") {
                return seen;
            }
        }
        check(
            start.elapsed() < SWEEP_DEADLINE,
            "sweep end",
            &seen,
            "succeeded within the deadline",
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sweep_submitted_in_the_browser_is_followed_to_its_plot_and_job_page() {
    if !browser_available("browser") {
        return;
    }
    let dir = TempDir::new("browser");
    let server = spawn_server(dir.path(), &[]);
    let base = server.url();
    let b = Browser::start(1200, 1250).await;

    let sweep_url = submit_sweep(&b, &base).await;
    // Set after the sweep page loaded: a reload would clear it.
    b.eval("window.__notReloaded = true; return null;").await;
    let seen = follow_to_the_end(&b).await;
    println!("sweep page states seen, in order: {seen:?}");
    check(
        seen.len() >= 2 && seen[0] != format!("succeeded {POINTS} / {POINTS}"),
        "progress seen on the sweep page",
        &seen,
        "an unfinished state, then the end, without a reload",
    );
    check_eq(
        "the sweep's last state",
        seen.last().cloned().unwrap_or_default(),
        format!("succeeded {POINTS} / {POINTS}"),
    );

    for y in ["velocity", "efficiency"] {
        let (ok, n) = b
            .poll(&markers_script(y), PAGE_DEADLINE, |v| {
                v.as_u64() == Some(POINTS as u64)
            })
            .await;
        check(
            ok,
            &format!("markers in the {y} plot"),
            n,
            &format!("{POINTS}"),
        );
    }
    let rows = b
        .eval("return document.querySelectorAll('#points tbody tr').length;")
        .await;
    check_eq(
        "rows in the points table",
        rows.as_u64(),
        Some(POINTS as u64),
    );
    screenshot(&b, "sweep.png").await;
    csv_download(&b, &sweep_url).await;

    // The list: the sweep and its points, newest first.
    goto(&b, &format!("{base}/")).await;
    let id = sweep_url.rsplit('/').next().unwrap_or_default().to_string();
    let listed = wait_text(
        &b,
        "#sweeps tbody tr:first-child",
        "the newest sweep",
        |t| t.contains("succeeded"),
    )
    .await;
    check(
        listed.contains(&id),
        "the newest sweep listed",
        &listed,
        &id,
    );
    let jobs = b
        .eval("return document.querySelectorAll('#jobs tbody tr').length;")
        .await;
    check_eq("jobs listed", jobs.as_u64(), Some(POINTS as u64));
    screenshot(&b, "list.png").await;
    // A sweep a lab script posts while the list is open appears on it and
    // is followed to its end, without a reload.
    b.eval("window.__notReloaded = true; return null;").await;
    let posted = helpers::submit_sweep(&server, SCRIPT_SWEEP);
    let row = format!("#sweeps tr[data-id=\"{posted}\"]");
    wait_text(&b, &row, "the posted sweep on the open list", |t| {
        t.contains("succeeded") && t.contains("2 / 2")
    })
    .await;
    let still = b.eval("return window.__notReloaded === true;").await;
    check_eq("list page not reloaded", still, Value::Bool(true));
    goto(&b, &sweep_url).await;
    wait_text(&b, "#sweep-status", "sweep status", |t| t == "succeeded").await;

    // One point's job page, reached by its link.
    click(&b, "#points tbody tr:first-child a").await;
    wait_text(&b, "#job-status", "job status", |t| t == "succeeded").await;
    let spec = wait_text(&b, "#job-spec", "job spec", |t| t.contains("\"beads\"")).await;
    check(
        spec.contains("\"beads\": 20"),
        "job spec",
        &spec,
        "beads 20",
    );
    let result = wait_text(&b, "#job-result", "job result", |t| t.contains("velocity")).await;
    check(
        result.contains("efficiency"),
        "job result",
        &result,
        "velocity and efficiency",
    );
    wait_text(&b, "#job-estimate", "error estimate", |t| {
        t.contains("extrapolated") || t.contains("raw")
    })
    .await;
    let (ok, n) = b
        .poll(
            "return document.querySelectorAll('#waveform svg polyline, #waveform svg path').length;",
            PAGE_DEADLINE,
            |v| v.as_u64().is_some_and(|n| n > 0),
        )
        .await;
    check(ok, "waveform curves on the job page", n, "at least one");

    let console = b.console().await;
    let severe = errors(&console);
    check(severe.is_empty(), "browser console errors", &severe, "none");

    // A phone: the sweep page reflows, nothing scrolls sideways.
    b.client
        .set_window_size(390, 844)
        .await
        .unwrap_or_else(|e| panic!("resize to 390x844: {e}"));
    goto(&b, &sweep_url).await;
    b.poll(&markers_script("velocity"), PAGE_DEADLINE, |v| {
        v.as_u64() == Some(POINTS as u64)
    })
    .await;
    no_sideways_scroll(&b, "the sweep page").await;
    screenshot(&b, "sweep-phone.png").await;
    goto(&b, &format!("{base}/")).await;
    wait_text(&b, "#sweeps tbody", "the list on a phone", |t| {
        t.contains("succeeded")
    })
    .await;
    no_sideways_scroll(&b, "the list page").await;
    screenshot(&b, "list-phone.png").await;
    b.client
        .set_window_size(1200, 1250)
        .await
        .unwrap_or_else(|e| panic!("resize back: {e}"));

    // Delete from the sweep page: Cancel is off once the sweep ended, the
    // confirmation is accepted, the page goes back to the list and the
    // API no longer has the sweep.
    goto(&b, &sweep_url).await;
    wait_text(&b, "#sweep-status", "sweep status", |t| t == "succeeded").await;
    let buttons = b
        .eval("return ['cancel-sweep', 'delete-sweep'].map((id) => document.getElementById(id).disabled);")
        .await;
    check_eq(
        "cancel and delete disabled",
        buttons,
        serde_json::json!([true, false]),
    );
    click(&b, "#delete-sweep").await;
    b.client
        .accept_alert()
        .await
        .unwrap_or_else(|e| panic!("accept the delete confirmation: {e}"));
    let (ok, path) = b
        .poll("return location.pathname;", PAGE_DEADLINE, |v| v == "/")
        .await;
    check(ok, "page after delete", path, "/");
    check_eq(
        "GET the deleted sweep",
        server.get(&format!("/v1/sweeps/{id}")).status,
        404,
    );

    // A heave amplitude above 1, sent with Enter: the API's 422 names
    // base.drive.amplitude, and the form shows it beside the amplitude
    // input, which takes the focus.
    goto(&b, &format!("{base}/")).await;
    wait_text(&b, "#form-title", "form", |t| !t.is_empty()).await;
    // Submitted from the keyboard: Enter in the field.
    fill(&b, "amplitude", "2").await;
    b.client
        .find(Locator::Css("#amplitude"))
        .await
        .unwrap_or_else(|e| panic!("find #amplitude: {e}"))
        .send_keys(&Key::Enter)
        .await
        .unwrap_or_else(|e| panic!("press Enter in #amplitude: {e}"));
    let msg = wait_text(&b, "#err-amplitude", "error beside the amplitude", |t| {
        !t.is_empty()
    })
    .await;
    check(
        msg.contains("base.drive.amplitude"),
        "amplitude error",
        &msg,
        "names base.drive.amplitude",
    );
    let invalid = b
        .eval("return document.getElementById('amplitude').getAttribute('aria-invalid');")
        .await;
    check_eq("amplitude aria-invalid", invalid.as_str(), Some("true"));
    let focused = b.eval("return document.activeElement.id;").await;
    check_eq(
        "focus after the refusal",
        focused.as_str(),
        Some("amplitude"),
    );
    let other = b
        .eval("return document.getElementById('err-sp').textContent;")
        .await;
    check_eq("error beside another field", other.as_str(), Some(""));
    // The 422 response itself is logged as a failed load (which also shows
    // that the console log is read); nothing else.
    let console = b.console().await;
    let (refused, unexpected): (Vec<&Value>, Vec<&Value>) = errors(&console)
        .into_iter()
        .partition(|e| e["message"].as_str().is_some_and(|m| m.contains("422")));
    check_eq("the 422 in the console log", refused.len(), 1);
    check(
        unexpected.is_empty(),
        "console errors beyond the 422",
        &unexpected,
        "none",
    );
}

/// Clicks "Download CSV" on the sweep page and reads the file the browser
/// saved: the header and one line per point.
async fn csv_download(b: &Browser, sweep_url: &str) {
    click(b, "#download-csv").await;
    let id = sweep_url.rsplit('/').next().unwrap_or_default();
    let path = b.downloads().join(format!("{id}.csv"));
    let start = std::time::Instant::now();
    while !path.exists() && start.elapsed() < PAGE_DEADLINE {
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let csv = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("the downloaded {}: {e}", path.display()));
    check(
        csv.starts_with("index,job_id,status,sp,"),
        "downloaded CSV header",
        csv.lines().next(),
        "index,job_id,status,sp,...",
    );
    check_eq("downloaded CSV lines", csv.lines().count(), POINTS + 1);
}

/// Whether the page fits the window's width (its tables scroll inside
/// their own boxes).
async fn no_sideways_scroll(b: &Browser, what: &str) {
    let widths = b
        .eval("return [document.documentElement.scrollWidth, window.innerWidth];")
        .await;
    check(
        widths[0].as_u64() <= widths[1].as_u64(),
        &format!("{what}'s width at 390 px (scrollWidth, innerWidth)"),
        &widths,
        "no horizontal scroll",
    );
}

/// Waits for the list page's empty sweep list: the API answered.
async fn empty_list(b: &Browser, what: &str) {
    wait_text(b, "#sweeps", what, |t| t.contains("No sweeps yet")).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_server_with_a_token_gets_it_from_the_prompt() {
    if !browser_available("browser token") {
        return;
    }
    let dir = TempDir::new("browser-token");
    let server = spawn_server(dir.path(), &["--token", "s3cret-token"]);
    let b = Browser::start(1000, 800).await;
    goto(&b, &format!("{}/", server.url())).await;
    let (ok, hidden) = b
        .poll(
            "return document.getElementById('token-prompt').hidden;",
            PAGE_DEADLINE,
            |v| v == &Value::Bool(false),
        )
        .await;
    check(
        ok,
        "token prompt shown",
        hidden,
        "visible after the API's 401",
    );
    fill(&b, "token-input", "s3cret-token").await;
    click(&b, "#token-form button").await;
    empty_list(&b, "the sweep list with the token").await;
    let kept = b
        .eval("return sessionStorage.getItem('filament-token');")
        .await;
    check_eq(
        "token kept for the tab",
        kept.as_str(),
        Some("s3cret-token"),
    );
    // A reload keeps using it: no prompt.
    b.client
        .refresh()
        .await
        .unwrap_or_else(|e| panic!("reload: {e}"));
    empty_list(&b, "the sweep list after a reload").await;
    let hidden = b
        .eval("return document.getElementById('token-prompt').hidden;")
        .await;
    check_eq("token prompt after a reload", hidden, Value::Bool(true));
}
