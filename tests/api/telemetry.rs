//! Behaviour checked: what the service tells its operators. Every request
//! is one info line on stderr naming its method, path, status and latency;
//! `/metrics` counts requests by method, matched route template (never the
//! raw path: two ids make one series) and status, with a latency histogram
//! whose `+Inf` bucket equals the count, and names the build in
//! `filament_build_info`; `/healthz` gives the same version. With
//! `--log-format json` each request line is one JSON object. The store's
//! commits and writes are timed there too: after a submission, the
//! `filament_store_commit_seconds` and `filament_store_write_seconds`
//! histograms count at least one each, their `+Inf` bucket equal to
//! their count.

use crate::helpers::*;

/// The value of the metric line starting with `name` (labels included).
fn metric(text: &str, name: &str) -> Option<f64> {
    text.lines().find_map(|l| {
        l.strip_prefix(name)
            .and_then(|rest| rest.trim().parse::<f64>().ok())
    })
}

#[test]
fn requests_are_logged_and_counted_by_route() {
    let dir = TempDir::new("telemetry");
    let server = spawn_server(dir.path(), &[]);
    check_eq(
        "GET /v1/jobs/job-a",
        server.get("/v1/jobs/job-a").status,
        404,
    );
    check_eq(
        "GET /v1/jobs/job-b",
        server.get("/v1/jobs/job-b").status,
        404,
    );
    check_eq("GET /healthz", server.get("/healthz").status, 200);
    let m = server.get("/metrics");
    check_eq("GET /metrics", m.status, 200);
    let text = m.text();

    let jobs = r#"method="GET",route="/v1/jobs/{id}",status="404""#;
    check_eq(
        "requests to /v1/jobs/{id} answered 404",
        metric(&text, &format!("filament_http_requests_total{{{jobs}}}")),
        Some(2.0),
    );
    check_eq(
        "their histogram's +Inf bucket",
        metric(
            &text,
            &format!("filament_http_request_duration_seconds_bucket{{{jobs},le=\"+Inf\"}}"),
        ),
        Some(2.0),
    );
    check(
        !text.contains("job-a"),
        "metrics label by route template",
        &text,
        "no raw id job-a in any label",
    );
    let health = server.get("/healthz").json();
    let version = health["version"].as_str().unwrap_or("").to_string();
    check_eq(
        "healthz version",
        version.as_str(),
        env!("CARGO_PKG_VERSION"),
    );
    let info = format!("filament_build_info{{version=\"{version}\",commit=\"");
    check(
        text.lines()
            .any(|l| l.starts_with(&info) && l.ends_with("} 1")),
        "filament_build_info",
        &text,
        &format!("a line starting {info}"),
    );

    // The log lines arrive asynchronously: give them a moment.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
    let line = loop {
        let found = server.log().into_iter().find(|l| {
            l.contains("INFO")
                && l.contains("method=GET")
                && l.contains("path=/v1/jobs/job-b")
                && l.contains("status=404")
                && l.contains("latency_ms=")
        });
        if found.is_some() || std::time::Instant::now() > deadline {
            break found;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    check(
        line.is_some(),
        "request log",
        server.log(),
        "one INFO line with method=GET, path=/v1/jobs/job-b, status=404 and latency_ms",
    );
}

#[test]
fn store_commits_and_writes_are_timed() {
    let dir = TempDir::new("telemetry-store");
    let server = spawn_server(dir.path(), &[]);
    submit_job(
        &server,
        r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 20, "steps_per_cycle": 50, "cycles": 5, "error_estimate": false}"#,
    );
    let text = server.get("/metrics").text();
    for name in [
        "filament_store_commit_seconds",
        "filament_store_write_seconds",
    ] {
        let count = metric(&text, &format!("{name}_count"));
        check(
            count.is_some_and(|n| n >= 1.0),
            &format!("{name}_count after one submission"),
            count,
            "at least 1",
        );
        check_eq(
            &format!("{name}_bucket{{le=\"+Inf\"}}"),
            metric(&text, &format!("{name}_bucket{{le=\"+Inf\"}}")),
            count,
        );
        let sum = metric(&text, &format!("{name}_sum"));
        check(
            sum.is_some_and(|s| s >= 0.0),
            &format!("{name}_sum"),
            sum,
            "a number of seconds, not below 0",
        );
    }
}

/// With `--log-format json` every request line is one JSON object naming
/// the method, path, status and latency.
#[test]
fn json_logs_are_one_object_per_request() {
    let dir = TempDir::new("telemetry-json");
    let server = spawn_server(dir.path(), &["--log-format", "json"]);
    check_eq("GET /healthz", server.get("/healthz").status, 200);
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
    let found = loop {
        let found = server.log().into_iter().find_map(|l| {
            let v: serde_json::Value = serde_json::from_str(&l).ok()?;
            (v["span"]["path"] == "/healthz").then_some(v)
        });
        if found.is_some() || std::time::Instant::now() > deadline {
            break found;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let v = found.unwrap_or_default();
    check(
        v["level"] == "INFO"
            && v["span"]["method"] == "GET"
            && v["fields"]["status"] == 200
            && v["fields"]["latency_ms"].is_number(),
        "JSON request line",
        (&v, server.log()),
        "level INFO, span.method GET, fields.status 200, a number fields.latency_ms",
    );
}
