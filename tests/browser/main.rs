//! The browser page in a real headless Chromium (Debian's `chromium` and
//! `chromium-driver`) against a real `filament serve` child process: a
//! sweep submitted through the form, its progress followed to the end
//! without a reload, its plots with one marker per point (hollow where the
//! value is raw, with its key), a linear x axis for its linear range with
//! 1-2-5 ticks, error bars over their markers with caps wider than them
//! (and "error smaller than the marker" in the key where so), and readable
//! text, its CSV downloaded from a link, a drag-ratio sweep's points told
//! apart on the jobs list by their drag ratio, a point's job page with
//! integers as integers and units and its Result rows in one pair of
//! columns, timestamps with their zone, validation errors beside the field the API names (inside
//! the closed details too, the range's fields, a form-level box for a
//! field with no input), the drive's defaults, a phone-sized window
//! without horizontal scrolling (tables as stacked rows) and a 1280 px one
//! whose tables do not scroll, headings for every column, a cancelled
//! sweep's progress, missing pages with a way back, the lists newest first
//! with "Show more", the token prompt (and the CSV with a token), and a
//! browser console free of errors over whole sessions. The screenshots are
//! kept as artefacts in `target/browser/`: `sweep.png` and `list.png` (a
//! laptop), `sweep-phone.png` and `list-phone.png`.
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

/// A sweep slow enough to cancel while it runs (each point many seconds).
const SLOW_SWEEP: &str = r#"{"base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 60,
  "steps_per_cycle": 200, "cycles": 400, "tolerance": 1e-12}, "vary": {"sp": [4, 5, 6, 7, 8, 9]}}"#;

/// A sweep of the end angle on a log range (torque given by its end
/// angle, three small points): its drive said as varied, its plot's x
/// axis logarithmic.
const ANGLE_SWEEP: &str = r#"{"base": {"drive": {"kind": "torque", "max_angle_deg": 20}, "sp": 3, "beads": 10,
  "steps_per_cycle": 40, "cycles": 20, "error_estimate": false},
  "vary": {"max_angle_deg": {"from": 20, "to": 80, "steps": 3, "scale": "log"}}}"#;

/// A sweep of the drag ratio (three tiny points).
const DRAG_SWEEP: &str = r#"{"base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 2, "beads": 5,
  "steps_per_cycle": 20, "cycles": 2, "error_estimate": false}, "vary": {"drag_ratio": [1, 2, 3]}}"#;

/// A job of a few milliseconds.
const TINY_JOB: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 2, "beads": 5,
  "steps_per_cycle": 20, "cycles": 2, "error_estimate": false}"#;

/// A sweep of one tiny point.
const TINY_SWEEP: &str = r#"{"base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 2, "beads": 5,
  "steps_per_cycle": 20, "cycles": 2, "error_estimate": false}, "vary": {"sp": [2]}}"#;

/// The smallest height, CSS pixels, of a plot's tick label: readable.
const READABLE_TEXT_PX: f64 = 10.0;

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

/// Resizes the window to `width` x `height` CSS pixels.
async fn resize(b: &Browser, width: u32, height: u32) {
    b.client
        .set_window_size(width, height)
        .await
        .unwrap_or_else(|e| panic!("resize to {width}x{height}: {e}"));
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

/// Asserts that the console has no error since the last read.
async fn no_console_errors(b: &Browser, what: &str) {
    let console = b.console().await;
    let severe = errors(&console);
    check(severe.is_empty(), what, &severe, "no console errors");
}

/// Reads an error the page logs on purpose: the console log is read, so
/// that an empty one means no errors.
async fn console_is_read(b: &Browser) {
    b.eval("console.error('filament-test: console probe'); return null;")
        .await;
    let console = b.console().await;
    let severe = errors(&console);
    check(
        severe.len() == 1
            && severe[0]["message"]
                .as_str()
                .is_some_and(|m| m.contains("console probe")),
        "the console probe in the log",
        &severe,
        "exactly the probe",
    );
}

/// The height, CSS pixels, of the first x tick label of each sweep plot.
async fn plot_text_heights(b: &Browser) -> Vec<f64> {
    let v = b
        .eval(
            "return ['velocity', 'efficiency'].map((y) => { \
               const t = document.querySelector(`#plot-${y} svg text.tick-x`); \
               return t ? t.getBoundingClientRect().height : 0; });",
        )
        .await;
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

async fn readable_plots(b: &Browser, what: &str) {
    let heights = plot_text_heights(b).await;
    check(
        heights.len() == 2 && heights.iter().all(|h| *h >= READABLE_TEXT_PX),
        &format!("plot tick labels' height on {what} (CSS px)"),
        &heights,
        &format!(">= {READABLE_TEXT_PX} in both plots"),
    );
}

/// Every table on the page has a non-empty heading for each column of its
/// rows.
async fn every_column_has_a_heading(b: &Browser, what: &str) {
    let v = b
        .eval(
            "return [...document.querySelectorAll('table')].map((t) => { \
               const heads = [...t.querySelectorAll('thead th')].map((h) => h.textContent.trim()); \
               const cells = [...t.querySelectorAll('tbody tr')].map((r) => r.children.length); \
               return [t.id, heads, cells]; });",
        )
        .await;
    let tables = v.as_array().cloned().unwrap_or_default();
    check(!tables.is_empty(), what, &v, "tables");
    for t in &tables {
        let heads = t[1].as_array().cloned().unwrap_or_default();
        let ok = heads
            .iter()
            .all(|h| h.as_str().is_some_and(|h| !h.is_empty()))
            && t[2]
                .as_array()
                .is_some_and(|c| c.iter().all(|n| n.as_u64() == Some(heads.len() as u64)));
        check(
            ok,
            &format!("{what}: headings of {}", t[0]),
            t,
            "one per column",
        );
    }
}

/// No table of the page scrolls sideways inside its box.
async fn tables_fit(b: &Browser, what: &str) {
    let v = b
        .eval(
            "return [...document.querySelectorAll('.table-wrap')] \
               .map((w) => [w.querySelector('table').id, w.scrollWidth, w.clientWidth]);",
        )
        .await;
    let wraps = v.as_array().cloned().unwrap_or_default();
    check(!wraps.is_empty(), what, &v, "tables");
    for w in &wraps {
        check(
            w[1].as_u64() <= w[2].as_u64(),
            &format!("{what}: {} (scrollWidth, clientWidth)", w[0]),
            w,
            "no sideways scroll",
        );
    }
}

/// On a phone each table row is a stack of cells inside the window, the
/// headings hidden from sight (each cell shows its own).
async fn tables_stacked(b: &Browser, what: &str) {
    let v = b
        .eval(
            "return [...document.querySelectorAll('table')].map((t) => { \
               const cells = [...t.querySelectorAll('tbody tr:first-child td')]; \
               const out = cells.filter((c) => { const r = c.getBoundingClientRect(); \
                 return r.width <= 0 || r.left < 0 || r.right > window.innerWidth + 0.5; }).length; \
               const head = t.querySelector('thead'); \
               return [t.id, cells.length, out, head ? head.getBoundingClientRect().height : 0, \
                 cells.every((c) => c.dataset.label)]; });",
        )
        .await;
    for t in v.as_array().cloned().unwrap_or_default() {
        check(
            t[1].as_u64().unwrap_or(0) > 0
                && t[2].as_u64() == Some(0)
                && t[3].as_f64().unwrap_or(9.0) <= 1.0
                && t[4] == Value::Bool(true),
            &format!(
                "{what}: table {} at 390 px (cells, cells outside, heading height, labelled)",
                t[0]
            ),
            &t,
            "every cell inside the window, headings hidden, each cell labelled",
        );
    }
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
    let (ok, focused) = b
        .poll(
            "return document.activeElement.tagName;",
            PAGE_DEADLINE,
            |v| v == "H1",
        )
        .await;
    check(ok, "focus on the new sweep's page", focused, "its heading");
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
    let id = sweep_url.rsplit('/').next().unwrap_or_default().to_string();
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
    readable_plots(&b, "a laptop").await;
    raw_points_marked(&b, &server, &id).await;
    linear_axis_and_visible_bars(&b).await;
    every_column_has_a_heading(&b, "the sweep page").await;
    // The varied value of a point, an integer here, as an integer.
    let sp = b
        .eval("return document.querySelector('#points tbody tr:first-child td:nth-child(4)').textContent;")
        .await;
    check_eq("the first point's Sp as shown", sp.as_str(), Some("2"));
    timestamp_has_a_zone(&b, "#sweep-created time").await;
    screenshot(&b, "sweep.png").await;
    csv_download(&b, &sweep_url).await;

    // The list: the sweep and its points, newest first.
    goto(&b, &format!("{base}/")).await;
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
    every_column_has_a_heading(&b, "the list page").await;
    varied_drag_ratio_listed(&b, &server).await;
    screenshot(&b, "list.png").await;
    // A 1280 px laptop: the list's tables fit without scrolling sideways.
    resize(&b, 1280, 1000).await;
    tables_fit(&b, "the list page at 1280 px").await;
    resize(&b, 1200, 1250).await;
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
    resize(&b, 1280, 1000).await;
    tables_fit(&b, "the sweep page at 1280 px").await;
    resize(&b, 1200, 1250).await;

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
    // Integers as integers, values with their units.
    let numerics = wait_text(&b, "#job-numerics", "job numerics", |t| t.contains("beads")).await;
    check(
        numerics.contains("beads20steps_per_cycle100dt") && numerics.contains("ξ⊥L⁴/k"),
        "job numerics",
        &numerics,
        "beads 20 and steps_per_cycle 100 as integers, dt with its unit",
    );
    check(
        result.contains("L/cycle"),
        "job result",
        &result,
        "velocity in L/cycle",
    );
    timestamp_has_a_zone(&b, "#job-created time").await;
    // The drive as run, with its units.
    result_rows_aligned(&b).await;
    let drive = wait_text(&b, "#job-drive", "the drive as run", |t| {
        t.contains("heave")
    })
    .await;
    check(
        drive.contains("amplitude h0/L0.1 L")
            && drive.contains("end angle measured")
            && drive.ends_with('°'),
        "the drive as run on the job page",
        &drive,
        "h0 0.1 L and the end angle measured in degrees",
    );

    let console = b.console().await;
    let severe = errors(&console);
    check(severe.is_empty(), "browser console errors", &severe, "none");

    // A sweep or job that is not there: a way back to the list. The API's
    // 404 for it is the only console error.
    for (path, what) in [
        (
            "/sweeps/swp-00000000000000000000000000000000",
            "missing sweep",
        ),
        ("/jobs/job-00000000000000000000000000000000", "missing job"),
    ] {
        goto(&b, &format!("{base}{path}")).await;
        wait_text(&b, "main .notice", what, |t| t.contains("Could not load")).await;
        let back = b
            .eval("const a = document.getElementById('back-link'); return a ? a.getAttribute('href') : null;")
            .await;
        check_eq(&format!("{what}: link back"), back.as_str(), Some("/"));
    }
    let console = b.console().await;
    let severe = errors(&console);
    check(
        severe.len() == 2
            && severe
                .iter()
                .all(|e| e["message"].as_str().is_some_and(|m| m.contains("404"))),
        "console errors on the missing pages",
        &severe,
        "the two 404s",
    );

    // A phone: the sweep page reflows, nothing scrolls sideways.
    resize(&b, 390, 844).await;
    goto(&b, &sweep_url).await;
    b.poll(&markers_script("velocity"), PAGE_DEADLINE, |v| {
        v.as_u64() == Some(POINTS as u64)
    })
    .await;
    no_sideways_scroll(&b, "the sweep page").await;
    tables_stacked(&b, "the sweep page").await;
    readable_plots(&b, "a phone").await;
    screenshot(&b, "sweep-phone.png").await;
    // A point's waveform on a phone: readable text, scrolled inside its
    // card, not the page.
    click(&b, "#points tbody tr:first-child a").await;
    let (ok, h) = b
        .poll(
            "const t = document.querySelector('#waveform svg text.tick-x');              return t ? t.getBoundingClientRect().height : null;",
            PAGE_DEADLINE,
            |v| v.as_f64().is_some(),
        )
        .await;
    check(
        ok && h.as_f64().is_some_and(|h| h >= READABLE_TEXT_PX),
        "the waveform's tick labels on a phone (CSS px)",
        &h,
        &format!(">= {READABLE_TEXT_PX}"),
    );
    no_sideways_scroll(&b, "the job page").await;
    goto(&b, &format!("{base}/")).await;
    wait_text(&b, "#sweeps tbody", "the list on a phone", |t| {
        t.contains("succeeded")
    })
    .await;
    no_sideways_scroll(&b, "the list page").await;
    tables_stacked(&b, "the list page").await;
    screenshot(&b, "list-phone.png").await;
    resize(&b, 1200, 1250).await;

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
    let why = b
        .eval("return document.getElementById('cancel-sweep').title;")
        .await;
    check(
        why.as_str().is_some_and(|t| t.contains("ended")),
        "the disabled Cancel's title",
        &why,
        "says why",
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
    // The refusal came from the API's dry run, a 200: no failed request,
    // so no console error (Chromium logs every non-2xx answer as one).
    no_console_errors(&b, "console errors after the refused amplitude").await;
    console_is_read(&b).await;

    form_defaults_follow_the_drive(&b, &base).await;
    refusals_go_beside_their_fields(&b, &base).await;
    the_hydrodynamics_choice(&b, &base).await;
    no_console_errors(&b, "console errors over the form's refusals").await;
}

/// The drive's amplitude and the varied parameter's range get their
/// defaults when the drive or the varied parameter changes.
async fn form_defaults_follow_the_drive(b: &Browser, base: &str) {
    goto(b, &format!("{base}/")).await;
    wait_text(b, "#form-title", "form", |t| !t.is_empty()).await;
    let state =
        "return ['amplitude', 'from', 'to'].map((id) => document.getElementById(id).value) \
                 .concat([document.getElementById('label-amplitude').textContent]);";
    let steps: [(&str, &str, [&str; 4]); 5] = [
        (
            "drive",
            "torque_angle",
            ["60", "2", "8", "End angle (degrees)"],
        ),
        (
            "vary",
            "amplitude",
            ["60", "15", "90", "End angle (degrees)"],
        ),
        (
            "drive",
            "torque",
            ["1", "0.5", "4", "Torque amplitude B L/k"],
        ),
        ("drive", "heave", ["0.1", "0.02", "0.2", "Amplitude h0/L"]),
        ("vary", "sp", ["0.1", "2", "8", "Amplitude h0/L"]),
    ];
    for (id, value, expected) in steps {
        select(b, id, value).await;
        let (ok, v) = b
            .poll(state, PAGE_DEADLINE, |v| v == &serde_json::json!(expected))
            .await;
        check(
            ok,
            &format!("amplitude, from, to and label after {id} = {value}"),
            &v,
            &format!("{expected:?}"),
        );
    }
}

/// The API's refusals, mapped onto the form: a field inside the closed
/// "Resolution and outputs" (opened, focused), the range's point count and
/// its value list, and a field with no input (the form's own box).
async fn refusals_go_beside_their_fields(b: &Browser, base: &str) {
    goto(b, &format!("{base}/")).await;
    wait_text(b, "#form-title", "form", |t| !t.is_empty()).await;
    // Typed in before the details were closed again.
    b.eval("document.getElementById('beads').value = '1'; return null;")
        .await;
    let open = b
        .eval("return document.querySelector('#sweep-form details').open;")
        .await;
    check_eq("details closed before submitting", open, Value::Bool(false));
    click(b, "#submit-sweep").await;
    let msg = wait_text(b, "#err-beads", "error beside beads", |t| !t.is_empty()).await;
    check(
        msg.contains("base.beads"),
        "beads error",
        &msg,
        "names base.beads",
    );
    let v = b
        .eval("return [document.querySelector('#sweep-form details').open, document.activeElement.id];")
        .await;
    check_eq(
        "details opened, beads focused",
        v,
        serde_json::json!([true, "beads"]),
    );
    b.eval("document.getElementById('beads').value = ''; return null;")
        .await;

    // No points: the API names vary.sp.steps, the "Points" input.
    fill(b, "steps", "0").await;
    refused_beside(b, "steps", "vary.sp.steps", "steps").await;
    // A log range through 0: the API names vary.sp, the values the range
    // generates, not From.
    fill(b, "steps", "4").await;
    fill(b, "from", "-1").await;
    select(b, "scale", "log").await;
    refused_beside(b, "values", "vary.sp", "values").await;

    // A refused field the form has no input for: the form's own box.
    b.eval(
        "showRefusal(document.getElementById('sweep-form'), \
           {code: 'invalid_field', field: 'base.physical.length_um', message: 'must be > 0'}); return null;",
    )
    .await;
    let v = b
        .eval(
            "const e = document.getElementById('err-form'); \
             return [e.textContent, e.getBoundingClientRect().height > 0, document.activeElement.id];",
        )
        .await;
    check_eq(
        "a field without an input",
        v,
        serde_json::json!(["must be > 0 (base.physical.length_um)", true, "err-form"]),
    );
}

/// "Hydrodynamics: local (drag ratio) / RPY (radius)": RPY turns the drag
/// ratio off and the radius on, varies the radius in its place, posts an
/// RPY spec without a drag ratio, and a refused radius is shown beside its
/// input.
async fn the_hydrodynamics_choice(b: &Browser, base: &str) {
    goto(b, &format!("{base}/")).await;
    wait_text(b, "#form-title", "form", |t| !t.is_empty()).await;
    let state =
        "return ['drag_ratio', 'radius'].map((id) => document.getElementById(id).disabled) \
                 .concat([document.querySelector('#vary option[value=radius]').disabled]);";
    check_eq(
        "local: drag ratio on, radius off, radius not variable",
        b.eval(state).await,
        serde_json::json!([false, true, true]),
    );
    select(b, "hydrodynamics", "rpy").await;
    check_eq(
        "RPY: drag ratio off, radius on and variable",
        b.eval(state).await,
        serde_json::json!([true, false, false]),
    );
    select(b, "vary", "radius").await;
    let body = b
        .eval("return sweepBody(document.getElementById('sweep-form'));")
        .await;
    check_eq(
        "the RPY sweep's base hydrodynamics",
        body["base"]["hydrodynamics"].clone(),
        serde_json::json!({"model": "rpy", "radius": 0.01}),
    );
    check(
        body["base"].get("drag_ratio").is_none() && body["vary"]["radius"]["to"] == 0.05,
        "the RPY sweep's body",
        &body,
        "no drag_ratio, vary.radius from 0.01 to 0.05",
    );
    select(b, "vary", "sp").await;
    fill(b, "radius", "0.5").await;
    refused_beside(b, "radius", "base.hydrodynamics.radius", "radius").await;
    select(b, "hydrodynamics", "local").await;
    check_eq(
        "back to local",
        b.eval(state).await,
        serde_json::json!([false, true, true]),
    );
}

/// Submits the form: the API's refusal of `field` is beside `#id` (and
/// not beside From), which has the focus.
async fn refused_beside(b: &Browser, id: &str, field: &str, focused: &str) {
    click(b, "#submit-sweep").await;
    let css = format!("#err-{id}");
    let msg = wait_text(b, &css, &format!("the error beside #{id}"), |t| {
        !t.is_empty()
    })
    .await;
    check(
        msg.ends_with(&format!("({field})")),
        &format!("the error beside #{id}"),
        &msg,
        &format!("names {field}"),
    );
    let v = b
        .eval(
            "return [document.activeElement.id, document.getElementById('err-from').textContent];",
        )
        .await;
    check_eq(
        &format!("focus and From after the refusal of {field}"),
        v,
        serde_json::json!([focused, ""]),
    );
}

/// The points whose reported value is raw are marked in the table, named
/// in its legend, and hollow in both plots.
async fn raw_points_marked(b: &Browser, server: &helpers::Server, id: &str) {
    let view = server.get(&format!("/v1/sweeps/{id}")).json();
    let raw: Vec<Value> = view["rows"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|r| r["reported"] == "raw")
        .map(|r| r["job_id"].clone())
        .collect();
    let marked = b
        .eval(
            "return [...document.querySelectorAll('#points tbody tr')] \
               .filter((r) => r.querySelector('.raw-mark')).map((r) => r.dataset.job);",
        )
        .await;
    check_eq("points marked raw", marked, Value::Array(raw.clone()));
    let legend = b
        .eval("return document.getElementById('points-legend').textContent;")
        .await;
    check(
        legend
            .as_str()
            .is_some_and(|t| t.contains("raw") != raw.is_empty()),
        "the points' legend",
        &legend,
        "explains raw when a point is",
    );
    let hollow = b
        .eval(
            r#"return ['velocity', 'efficiency'].map((y) => [document.querySelectorAll(
                 `#plot-${y} svg g.series[data-name="simulation"] circle.hollow`).length,
                 document.querySelector(`#plot-${y} svg g.legend-below`).textContent.includes('reported raw')]);"#,
        )
        .await;
    check_eq(
        "hollow markers in the plots, and their key under each",
        hollow,
        serde_json::json!([[raw.len(), !raw.is_empty()], [raw.len(), !raw.is_empty()]]),
    );
}

/// A linear Sp range on the page: its markers equally apart, its x ticks
/// 1, 2 or 5 times a power of ten apart; each error bar over its marker,
/// caps wider than it, and the key under the plot saying "error smaller
/// than the marker" exactly when a bar is.
async fn linear_axis_and_visible_bars(b: &Browser) {
    let v = b
        .eval(
            r#"return ['velocity', 'efficiency'].map((y) => {
                 const svg = document.querySelector(`#plot-${y} svg`);
                 const circles = [...svg.querySelectorAll('g.series[data-name="simulation"] circle')];
                 const bars = [...svg.querySelectorAll('path.error-bar')];
                 const after = bars.length > 0 && bars.every((p) => circles.every((c) =>
                   c.compareDocumentPosition(p) & Node.DOCUMENT_POSITION_FOLLOWING));
                 const nums = (p) => p.getAttribute('d').split(/[A-Za-z,]/).filter((t) => t).map(Number);
                 const within = bars.filter((p, i) => { const n = nums(p);
                   return Math.abs(n[1] - n[2]) / 2 <= Number(circles[i].getAttribute('r')); }).length;
                 return {
                   x: circles.map((c) => Number(c.getAttribute('cx'))),
                   ticks: [...svg.querySelectorAll('text.tick-x')].map((t) => Number(t.textContent)),
                   caps: bars.map((p, i) => { const n = nums(p); return n[0] - n[3] > Number(circles[i].getAttribute('r')); }),
                   after, within,
                   key: svg.querySelector('g.legend-below').textContent,
                 };
               });"#,
        )
        .await;
    for (plot, y) in v
        .as_array()
        .into_iter()
        .flatten()
        .zip(["velocity", "efficiency"])
    {
        let nums = |k: &str| -> Vec<f64> {
            plot[k]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(Value::as_f64)
                .collect()
        };
        let (x, ticks) = (nums("x"), nums("ticks"));
        let even = |v: &[f64], tol: f64| {
            v.len() >= 3
                && v.windows(3)
                    .all(|w| ((w[2] - w[1]) - (w[1] - w[0])).abs() < tol)
        };
        check(
            x.len() == POINTS && even(&x, 1.5),
            &format!("the {y} plot's markers of Sp 2 to 5, linear"),
            &x,
            "equally apart: a linear x axis",
        );
        let step = ticks.get(1).zip(ticks.first()).map_or(0.0, |(b, a)| b - a);
        let mantissa = step / 10f64.powf(step.log10().floor());
        check(
            even(&ticks, 1e-9) && [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9),
            &format!("the {y} plot's x ticks"),
            &ticks,
            "equally apart by 1, 2 or 5 times a power of ten",
        );
        let caps = plot["caps"].as_array().cloned().unwrap_or_default();
        check(
            caps.len() == POINTS
                && caps.iter().all(|c| c == &Value::Bool(true))
                && plot["after"] == Value::Bool(true),
            &format!("the {y} plot's error bars"),
            plot,
            "one per point, drawn after the markers, caps wider than the marker",
        );
        let key = plot["key"].as_str().unwrap_or_default();
        check_eq(
            &format!("the {y} plot's key says where the error is smaller than the marker ({key})"),
            key.contains("error smaller than the marker"),
            plot["within"].as_u64().unwrap_or(0) > 0,
        );
    }
}

/// A sweep of the drag ratio on the list page: each point's row shows its
/// own drag ratio, not only the drive and Sp they share.
async fn varied_drag_ratio_listed(b: &Browser, server: &helpers::Server) {
    let id = helpers::submit_sweep(server, DRAG_SWEEP);
    helpers::wait_for_sweep(server, &id, SWEEP_DEADLINE);
    let script = format!(
        r#"const heads = [...document.querySelectorAll('#jobs thead th')].map((h) => h.textContent);
           const col = heads.indexOf('drag ratio');
           const rows = [...document.querySelectorAll('#jobs tbody tr')]
             .filter((r) => r.querySelector('a[href="/sweeps/{id}"]'));
           return col < 0 ? null : rows.map((r) => r.children[col].textContent).sort();"#
    );
    let (ok, shown) = b
        .poll(&script, PAGE_DEADLINE, |v| {
            v.as_array().is_some_and(|a| a.len() == 3)
        })
        .await;
    check(
        ok && shown == serde_json::json!(["1", "2", "3"]),
        "the drag-ratio sweep's points on the jobs list",
        &shown,
        "their drag ratios 1, 2 and 3 in the drag ratio column",
    );
}

/// The job page's Result block: the drive's rows and the averages' rows
/// share their columns (labels and values start at the same x).
async fn result_rows_aligned(b: &Browser) {
    let script = r#"const left = (css) => [...document.querySelectorAll(css)]
                        .map((e) => Math.round(e.getBoundingClientRect().left));
                      const dd = [...left('#job-drive dd'), ...left('#job-drive + dl dd')];
                      const dt = [...left('#job-drive dt'), ...left('#job-drive + dl dt')];
                      return dd.length > 3 ? [new Set(dd).size, new Set(dt).size, dd.length] : null;"#;
    let (ok, v) = b.poll(script, PAGE_DEADLINE, |v| !v.is_null()).await;
    check(
        ok && v[0] == 1 && v[1] == 1,
        "the Result block's rows (distinct left edges of values, of labels; rows)",
        &v,
        "one left edge for every value and one for every label",
    );
}
/// A shown time says its zone: "2026-12-17 09:11:05 UTC" (local time and
/// zone name) or "...Z".
async fn timestamp_has_a_zone(b: &Browser, css: &str) {
    let v = b
        .eval(&format!(
            "const t = document.querySelector({css:?}); return t ? [t.textContent, t.getAttribute('datetime')] : null;"
        ))
        .await;
    let text = v[0].as_str().unwrap_or_default();
    let zone = text.split_whitespace().nth(2).unwrap_or_default();
    check(
        (text.ends_with('Z') || zone.chars().any(|c| c.is_ascii_alphabetic()))
            && v[1].as_str().is_some_and(|d| d.ends_with('Z')),
        &format!("the time {css}"),
        &v,
        "a time with its zone",
    );
}

/// Clicks "Download CSV" on the sweep page and reads the file the browser
/// saved: the header and one line per point.
async fn csv_download(b: &Browser, sweep_url: &str) {
    // A link (focusable, Enter follows it), not a button.
    let link = b
        .eval(
            "const a = document.getElementById('download-csv'); \
             return [a.tagName, a.hasAttribute('download'), a.getAttribute('href')];",
        )
        .await;
    check(
        link[0] == "A"
            && link[1] == Value::Bool(true)
            && link[2].as_str().is_some_and(|h| h.ends_with("?format=csv")),
        "the CSV download",
        &link,
        "a link with download and the CSV's href",
    );
    click(b, "#download-csv").await;
    let id = sweep_url.rsplit('/').next().unwrap_or_default();
    let path = b.downloads().join(format!("{id}.csv"));
    let csv = finished_download(&path).await;
    check(
        csv.starts_with("index,job_id,status,sp,"),
        "downloaded CSV header",
        csv.lines().next(),
        "index,job_id,status,sp,...",
    );
    check_eq("downloaded CSV lines", csv.lines().count(), POINTS + 1);
}

/// The text of a finished download at `path`. Chromium reserves the
/// target name with an empty file at once and writes into a
/// `.crdownload` beside it, renamed over the target at the end: the file
/// existing says nothing, so wait until it has text and no partial file
/// is left.
async fn finished_download(path: &std::path::Path) -> String {
    let partial = |dir: &std::path::Path| {
        std::fs::read_dir(dir).is_ok_and(|entries| {
            entries
                .flatten()
                .any(|e| e.path().extension().is_some_and(|x| x == "crdownload"))
        })
    };
    let dir = path.parent().unwrap_or(path);
    let start = std::time::Instant::now();
    loop {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        if (!text.is_empty() && !partial(dir)) || start.elapsed() > PAGE_DEADLINE {
            return text;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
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

/// The token prompt is shown alone, saying `message`, and lined up with
/// the main column (main's box less its padding).
async fn token_prompt_alone(b: &Browser, what: &str, message: &str) {
    let v = b
        .eval(
            "const p = document.getElementById('token-prompt'); const m = document.getElementById('main');              const r = p.getBoundingClientRect(); const w = document.documentElement.clientWidth;              const pad = parseFloat(getComputedStyle(m).paddingLeft);              const left = (w - Math.min(1200, w)) / 2 + pad;              return [p.hidden, m.hidden || m.getBoundingClientRect().height === 0,                document.getElementById('token-error').textContent,                Math.abs(r.left - left) < 1 && Math.abs(r.right - (w - left)) < 1, [r.left, r.right, left, w]];",
        )
        .await;
    check(
        v[0] == Value::Bool(false)
            && v[1] == Value::Bool(true)
            && v[2].as_str() == Some(message)
            && v[3] == Value::Bool(true),
        &format!("the token prompt {what} (hidden, page hidden, message, aligned)"),
        &v,
        &format!("the prompt alone, saying {message:?}, lined up with the main column"),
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
    token_prompt_alone(&b, "before any token", "").await;
    // A wrong token: refused, and still only the prompt (the page drawn
    // from the refused requests stays hidden).
    fill(&b, "token-input", "wrong-token").await;
    click(&b, "#token-form button").await;
    wait_text(&b, "#token-error", "the refused token", |t| {
        t == "That token was refused."
    })
    .await;
    token_prompt_alone(&b, "after a wrong token", "That token was refused.").await;
    // The refused requests are the only console errors (401s).
    let console = b.console().await;
    let severe = errors(&console);
    check(
        !severe.is_empty()
            && severe
                .iter()
                .all(|e| e["message"].as_str().is_some_and(|m| m.contains("401"))),
        "console errors after the wrong token",
        &severe,
        "only the refused requests' 401s",
    );
    fill(&b, "token-input", "s3cret-token").await;
    click(&b, "#token-form button").await;
    empty_list(&b, "the sweep list with the token").await;
    let shown = b
        .eval("return [document.getElementById('main').hidden, document.getElementById('token-prompt').hidden];")
        .await;
    check_eq(
        "the page, not the prompt, once the token is accepted",
        shown,
        serde_json::json!([false, true]),
    );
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

    // The CSV link with the token (fetched with the bearer header).
    let auth = [("Authorization", "Bearer s3cret-token")];
    let r = server.request("POST", "/v1/sweeps", &auth, Some(TINY_SWEEP.as_bytes()));
    let id = helpers::created_id(&r, "sweeps");
    let sweep_url = format!("{}/sweeps/{id}", server.url());
    goto(&b, &sweep_url).await;
    wait_text(&b, "#sweep-status", "the sweep with the token", |t| {
        !t.is_empty()
    })
    .await;
    let path = b.downloads().join(format!("{id}.csv"));
    click(&b, "#download-csv").await;
    let csv = finished_download(&path).await;
    check(
        csv.starts_with("index,job_id,status,sp,") && csv.lines().count() == 2,
        "the CSV downloaded with the token",
        &csv,
        "the header and one point",
    );

    // The prompt came before any request: no refused one in the console.
    no_console_errors(&b, "console errors over the token session").await;
    console_is_read(&b).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancelled_sweep_shows_what_it_finished() {
    if !browser_available("browser cancel") {
        return;
    }
    let dir = TempDir::new("browser-cancel");
    let server = spawn_server(dir.path(), &[]);
    let b = Browser::start(1200, 1000).await;
    let id = helpers::submit_sweep(&server, SLOW_SWEEP);
    goto(&b, &format!("{}/sweeps/{id}", server.url())).await;
    wait_text(&b, "#sweep-status", "the slow sweep running", |t| {
        t == "running"
    })
    .await;
    running_job_shows_its_cycle(&b, &server, &id).await;
    goto(&b, &format!("{}/sweeps/{id}", server.url())).await;
    wait_text(&b, "#sweep-status", "the slow sweep still running", |t| {
        t == "running"
    })
    .await;
    // Cancel asks first; the test accepts.
    click(&b, "#cancel-sweep").await;
    b.client
        .accept_alert()
        .await
        .unwrap_or_else(|e| panic!("accept the cancel confirmation: {e}"));
    wait_text(&b, "#sweep-status", "the sweep cancelled", |t| {
        t == "cancelled"
    })
    .await;
    let view = server.get(&format!("/v1/sweeps/{id}")).json();
    let count = |k: &str| view["counts"][k].as_u64().unwrap_or(u64::MAX);
    let ran = count("succeeded") + count("failed");
    let cancelled = count("cancelled");
    check(
        cancelled > 0
            && ran + cancelled == 6
            && view["progress"] == serde_json::json!({"done": 6, "total": 6}),
        "the API's progress and counts",
        &view,
        "some points cancelled, every point ended",
    );
    let script = "const p = document.getElementById('sweep-progress'); \
                  return [p.querySelector('.progress-text').textContent, \
                    p.querySelector('progress').value, p.querySelector('.progress-note').textContent];";
    let expected = serde_json::json!([format!("{ran} / 6"), ran, format!("{cancelled} cancelled")]);
    let (ok, shown) = b.poll(script, PAGE_DEADLINE, |v| v == &expected).await;
    check(
        ok,
        "the cancelled sweep's progress",
        &shown,
        &expected.to_string(),
    );
    // The list says the same.
    goto(&b, &format!("{}/", server.url())).await;
    let row = format!("#sweeps tr[data-id=\"{id}\"]");
    let listed = wait_text(&b, &row, "the cancelled sweep listed", |t| {
        t.contains("cancelled")
    })
    .await;
    check(
        listed.contains(&format!("{ran} / 6"))
            && listed.contains(&format!("{cancelled} cancelled")),
        "the cancelled sweep listed",
        &listed,
        &format!("{ran} / 6 and {cancelled} cancelled"),
    );
    no_console_errors(&b, "console errors over the cancel").await;

    angle_sweep_is_said_as_varied(&b, &server).await;
    no_console_errors(&b, "console errors over the end-angle sweep").await;
}

/// A running point's job page: "running · cycle N" under an indeterminate
/// bar, no percentage (the API's fraction is of the most cycles allowed).
async fn running_job_shows_its_cycle(b: &Browser, server: &helpers::Server, id: &str) {
    let start = std::time::Instant::now();
    let job = loop {
        let view = server.get(&format!("/v1/sweeps/{id}")).json();
        let running = view["rows"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|r| r["status"] == "running")
            .and_then(|r| r["job_id"].as_str().map(String::from));
        if let Some(job) = running {
            break job;
        }
        check(
            start.elapsed() < PAGE_DEADLINE,
            "a running point of the slow sweep",
            &view,
            "one running",
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    goto(b, &format!("{}/jobs/{job}", server.url())).await;
    let script = "const p = document.getElementById('job-progress');                   return p ? [p.querySelector('.progress-text').textContent,                     p.querySelector('progress').position, p.querySelector('progress').hidden] : null;";
    let (ok, v) = b
        .poll(script, PAGE_DEADLINE, |v| {
            v[0].as_str().is_some_and(|t| {
                t.strip_prefix("running · cycle ")
                    .is_some_and(|n| n.parse::<u64>().is_ok_and(|n| n > 0))
            })
        })
        .await;
    check(
        ok && v[1].as_f64() == Some(-1.0) && v[2] == Value::Bool(false),
        "a running job's progress (text, bar position, bar hidden)",
        &v,
        "running · cycle N under an indeterminate bar",
    );
}

/// A sweep of the end angle over a log range: the drive says the angle is
/// varied (not the base's first value), the plot's x axis is logarithmic
/// (the log-spaced points equally apart), and a point's job page shows the
/// torque amplitude the search found and whether the angle matched.
async fn angle_sweep_is_said_as_varied(b: &Browser, server: &helpers::Server) {
    let id = helpers::submit_sweep(server, ANGLE_SWEEP);
    goto(b, &format!("{}/sweeps/{id}", server.url())).await;
    let drive = wait_text(b, "#sweep-drive", "the end-angle sweep's drive", |t| {
        !t.is_empty()
    })
    .await;
    check_eq(
        "the end-angle sweep's drive",
        drive.as_str(),
        "torque, end angle varied 20–80°",
    );
    let (ok, status) = b
        .poll(
            "const s = document.getElementById('sweep-status'); return s ? s.textContent : null;",
            SWEEP_DEADLINE,
            |v| {
                v.as_str()
                    .is_some_and(|t| ["succeeded", "failed"].contains(&t))
            },
        )
        .await;
    check(ok, "the end-angle sweep's end", &status, "ended");
    let script = r#"const c = [...document.querySelectorAll('#plot-velocity svg g.series[data-name="simulation"] circle')]
                      .map((c) => Number(c.getAttribute('cx'))); return c;"#;
    let (ok, cx) = b
        .poll(script, PAGE_DEADLINE, |v| {
            v.as_array().is_some_and(|a| a.len() == 3)
        })
        .await;
    let x: Vec<f64> = cx
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(Value::as_f64)
        .collect();
    check(
        ok && x.len() == 3 && ((x[1] - x[0]) - (x[2] - x[1])).abs() < 1.0 && x[1] > x[0],
        "the end-angle plot's markers (x positions)",
        &cx,
        "20, 40, 80 degrees equally apart: a log x axis",
    );
    click(b, "#points tbody tr:first-child a").await;
    let drive = wait_text(b, "#job-drive", "the angle point's drive as run", |t| {
        t.contains("torque")
    })
    .await;
    check(
        drive.contains("torque amplitude B L/k")
            && drive.contains(" k/L")
            && drive.contains("end angle measured")
            && drive.contains('°')
            && drive.contains("end angle matched")
            && drive.contains("amplitude corrections"),
        "the angle point's drive as run",
        &drive,
        "B in k/L, the angle measured in degrees, matched and corrections",
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_lists_are_newest_first_and_offer_more() {
    if !browser_available("browser lists") {
        return;
    }
    let dir = TempDir::new("browser-lists");
    let server = spawn_server(dir.path(), &[]);
    let first_sweep = helpers::submit_sweep(&server, TINY_SWEEP);
    let jobs: Vec<String> = (0..53)
        .map(|_| helpers::submit_job(&server, TINY_JOB))
        .collect();
    let last_sweep = helpers::submit_sweep(&server, TINY_SWEEP);
    // 53 jobs and the two sweeps' points.
    let total = 55;

    // The API: newest first, paged towards the older ones.
    let page = server.get("/v1/jobs?order=newest&page_size=2").json();
    let ids = |p: &Value| -> Vec<String> {
        p["jobs"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|j| j["id"].as_str().map(String::from))
            .collect()
    };
    let next = page["next_page_token"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    let page2 = server
        .get(&format!(
            "/v1/jobs?order=newest&page_size=2&page_token={next}"
        ))
        .json();
    let oldest = server.get("/v1/jobs?page_size=1000").json();
    let mut newest: Vec<String> = ids(&oldest);
    newest.reverse();
    check_eq(
        "GET /v1/jobs?order=newest, two pages",
        [ids(&page), ids(&page2)].concat(),
        newest[..4].to_vec(),
    );
    check(
        newest[1] == jobs[52],
        "the newest job but the last sweep's point",
        &newest,
        &jobs[52],
    );

    let b = Browser::start(1200, 1000).await;
    goto(&b, &format!("{}/", server.url())).await;
    let (ok, n) = b
        .poll(
            "return document.querySelectorAll('#jobs tbody tr').length;",
            PAGE_DEADLINE,
            |v| v.as_u64() == Some(50),
        )
        .await;
    check(ok, "jobs shown at first", n, "50");
    let v = b
        .eval(
            "return [document.querySelector('#jobs tbody tr').dataset.id, \
               document.querySelector('#sweeps tbody tr').dataset.id, \
               document.getElementById('jobs-count').textContent, !!document.getElementById('more-jobs')];",
        )
        .await;
    check_eq(
        "the newest job first",
        v[0].as_str(),
        Some(newest[0].as_str()),
    );
    check_eq(
        "the newest sweep first",
        v[1].as_str(),
        Some(last_sweep.as_str()),
    );
    check(
        v[2].as_str()
            .is_some_and(|t| t.contains("older ones remain"))
            && v[3] == Value::Bool(true),
        "the cut jobs list",
        &v,
        "says older ones remain and offers more",
    );
    // "Show more" from the keyboard: all of them, the focus on the first
    // one it brought.
    b.client
        .find(Locator::Css("#more-jobs"))
        .await
        .unwrap_or_else(|e| panic!("find #more-jobs: {e}"))
        .send_keys(&Key::Enter)
        .await
        .unwrap_or_else(|e| panic!("press Enter on #more-jobs: {e}"));
    let (ok, n) = b
        .poll(
            "return document.querySelectorAll('#jobs tbody tr').length;",
            PAGE_DEADLINE,
            |v| v.as_u64() == Some(total),
        )
        .await;
    check(ok, "jobs shown after Show more", n, &total.to_string());
    let v = b
        .eval(
            "return [document.getElementById('jobs-count').textContent, !!document.getElementById('more-jobs'), \
               document.activeElement.getAttribute('href'), \
               [...document.querySelectorAll('#jobs tbody tr')].map((r) => r.dataset.id)];",
        )
        .await;
    check_eq("the jobs' count", v[0].as_str(), Some("55 jobs."));
    check_eq("no more to show", v[1].clone(), Value::Bool(false));
    check_eq(
        "focus after Show more",
        v[2].as_str(),
        Some(format!("/jobs/{}", newest[50]).as_str()),
    );
    check_eq(
        "every job, newest first",
        v[3].clone(),
        serde_json::json!(newest),
    );
    // The next poll of the list keeps them all.
    tokio::time::sleep(Duration::from_millis(3500)).await;
    let n = b
        .eval("return document.querySelectorAll('#jobs tbody tr').length;")
        .await;
    check_eq("jobs shown after a poll", n.as_u64(), Some(total));
    let sweeps = b
        .eval("return [...document.querySelectorAll('#sweeps tbody tr')].map((r) => r.dataset.id);")
        .await;
    check_eq(
        "sweeps, newest first",
        sweeps,
        serde_json::json!([last_sweep, first_sweep]),
    );
    no_console_errors(&b, "console errors over the lists").await;
}
