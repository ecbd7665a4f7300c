//! What the service tells its operators: one log line per request
//! (tower-http's TraceLayer: method, path, status, latency, at info), the
//! request counts and latency histogram of `/metrics`, and the build
//! (version and git commit) in `/healthz` and `filament_build_info`.
//!
//! Invariants:
//! - requests are counted by the matched route template (`/v1/jobs/{id}`),
//!   never by the raw path, so that ids cannot grow the label set; a path
//!   that matches no route counts as `unmatched`;
//! - every answer is counted, the 401s of the token check included (the
//!   layer sits outside it);
//! - a poisoned lock loses a sample, never a request.

use axum::extract::{MatchedPath, Request, State};
use axum::http::Response;
use axum::middleware::Next;
use axum::Router;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tower_http::trace::TraceLayer;
use tracing::Span;

/// Upper bounds of the latency histogram's buckets, seconds (+Inf implied).
const BUCKETS: [f64; 10] = [0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 1.0, 5.0];

/// A latency histogram over [`BUCKETS`]: the count, sum and buckets of
/// one series.
#[derive(Debug, Default, Clone)]
pub struct Histogram {
    count: u64,
    sum_seconds: f64,
    /// Per bucket of [`BUCKETS`], not cumulative (rendering sums them).
    buckets: [u64; BUCKETS.len()],
}

impl Histogram {
    pub fn observe(&mut self, latency: Duration) {
        let secs = latency.as_secs_f64();
        self.count += 1;
        self.sum_seconds += secs;
        if let Some(i) = BUCKETS.iter().position(|b| secs <= *b) {
            self.buckets[i] += 1;
        }
    }

    /// The `_bucket` (cumulative), `_sum` and `_count` lines of `name`,
    /// with `labels` (`k="v",...`, or empty) on each.
    fn render(&self, out: &mut String, name: &str, labels: &str) {
        let l = if labels.is_empty() {
            String::new()
        } else {
            format!("{labels},")
        };
        let mut cumulative = 0;
        for (b, n) in BUCKETS.iter().zip(self.buckets) {
            cumulative += n;
            let _ = writeln!(out, "{name}_bucket{{{l}le=\"{b}\"}} {cumulative}");
        }
        let braces = |s: &str| {
            if s.is_empty() {
                String::new()
            } else {
                format!("{{{s}}}")
            }
        };
        let _ = writeln!(
            out,
            "{name}_bucket{{{l}le=\"+Inf\"}} {}\n{name}_sum{} {}\n{name}_count{} {}",
            self.count,
            braces(labels),
            self.sum_seconds,
            braces(labels),
            self.count
        );
    }
}

/// The request metrics of one router.
#[derive(Debug, Default)]
pub struct HttpMetrics {
    /// The count and latency of each (method, route, status).
    series: Mutex<BTreeMap<(String, String, u16), Histogram>>,
}

impl HttpMetrics {
    /// Records one answered request.
    pub fn record(&self, method: &str, route: &str, status: u16, latency: Duration) {
        let Ok(mut m) = self.series.lock() else {
            return;
        };
        m.entry((method.to_string(), route.to_string(), status))
            .or_default()
            .observe(latency);
    }

    /// The build info and request metrics in Prometheus text format.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let commit = crate::version::COMMIT.unwrap_or("unknown");
        let _ = writeln!(
            out,
            "# HELP filament_build_info The running build: crate version and git commit.\n\
             # TYPE filament_build_info gauge\n\
             filament_build_info{{version=\"{}\",commit=\"{}\"}} 1",
            label(crate::version::VERSION),
            label(commit)
        );
        let series = self.series.lock().map(|m| m.clone()).unwrap_or_default();
        out.push_str(
            "# HELP filament_http_requests_total HTTP requests answered, by method, route template and status.\n\
             # TYPE filament_http_requests_total counter\n",
        );
        for ((method, route, status), s) in &series {
            let _ = writeln!(
                out,
                "filament_http_requests_total{{{}}} {}",
                labels(method, route, *status),
                s.count
            );
        }
        out.push_str(
            "# HELP filament_http_request_duration_seconds Time to answer an HTTP request (to its headers), by method, route template and status.\n\
             # TYPE filament_http_request_duration_seconds histogram\n",
        );
        for ((method, route, status), s) in &series {
            s.render(
                &mut out,
                "filament_http_request_duration_seconds",
                &labels(method, route, *status),
            );
        }
        out
    }
}

/// How long the store's writes take, for `/metrics`: each commit (redb:
/// one group commit, from applying its batch to the end of its fsync;
/// PostgreSQL: the COMMIT's round trip, the server's WAL flush included),
/// and each write as its caller waits for it (redb: its wait for the
/// committer and the commit that holds it; PostgreSQL: the whole
/// transaction). A submission's answer waits for one write.
#[derive(Debug, Default)]
pub struct StoreTimings {
    commit: Mutex<Histogram>,
    write: Mutex<Histogram>,
}

impl StoreTimings {
    pub fn commit(&self, took: Duration) {
        if let Ok(mut h) = self.commit.lock() {
            h.observe(took);
        }
    }

    pub fn write(&self, took: Duration) {
        if let Ok(mut h) = self.write.lock() {
            h.observe(took);
        }
    }

    /// Both histograms in Prometheus text format.
    pub fn render(&self) -> String {
        let mut out = String::new();
        for (name, help, h) in [
            (
                "filament_store_commit_seconds",
                "Time of one commit of the store, its fsync included.",
                &self.commit,
            ),
            (
                "filament_store_write_seconds",
                "Time a caller waits for one write of the store: its wait for the commit and the commit.",
                &self.write,
            ),
        ] {
            let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} histogram");
            let h = h.lock().map(|h| h.clone()).unwrap_or_default();
            h.render(&mut out, name, "");
        }
        out
    }
}

/// A Prometheus label value, escaped.
fn label(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

fn labels(method: &str, route: &str, status: u16) -> String {
    format!(
        "method=\"{}\",route=\"{}\",status=\"{status}\"",
        label(method),
        label(route)
    )
}

/// The body of `/healthz`: status, version and, when known, the commit.
pub fn health() -> Value {
    let mut h = json!({"status": "ok", "version": crate::version::VERSION});
    if let Some(c) = crate::version::COMMIT {
        h["commit"] = json!(c);
    }
    h
}

/// The route a request matched, or `unmatched`.
fn route_of(req: &Request) -> String {
    req.extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |m| m.as_str().to_string())
}

async fn track(
    State(metrics): State<Arc<HttpMetrics>>,
    req: Request,
    next: Next,
) -> Response<axum::body::Body> {
    let (method, route) = (req.method().to_string(), route_of(&req));
    let start = Instant::now();
    let res = next.run(req).await;
    metrics.record(&method, &route, res.status().as_u16(), start.elapsed());
    res
}

/// `router` with request metrics into `metrics` and one info line per
/// request. Added after routing (`Router::layer`), so the matched route
/// is known; outside the token check, so refusals are counted and logged.
pub fn wrap(router: Router, metrics: Arc<HttpMetrics>) -> Router {
    let trace = TraceLayer::new_for_http()
        .make_span_with(|req: &Request| {
            tracing::info_span!(
                "request",
                method = %req.method(),
                path = %req.uri().path(),
                route = %route_of(req),
            )
        })
        .on_request(())
        .on_response(
            |res: &Response<axum::body::Body>, latency: Duration, _span: &Span| {
                tracing::info!(
                    status = res.status().as_u16(),
                    // Microsecond resolution is all a reader needs.
                    latency_ms = (latency.as_secs_f64() * 1e6).round() / 1e3,
                    "answered"
                );
            },
        )
        // A 5xx is already one line with its status; no second line.
        .on_failure(());
    router
        .layer(axum::middleware::from_fn_with_state(metrics, track))
        .layer(trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_is_cumulative_and_counts_match() {
        let m = HttpMetrics::default();
        m.record("GET", "/v1/jobs/{id}", 404, Duration::from_micros(500));
        m.record("GET", "/v1/jobs/{id}", 404, Duration::from_millis(30));
        m.record("GET", "/v1/jobs/{id}", 404, Duration::from_secs(9));
        let text = m.render();
        let l = r#"method="GET",route="/v1/jobs/{id}",status="404""#;
        for (line, expected) in [
            (format!("filament_http_requests_total{{{l}}}"), "3"),
            (
                format!("filament_http_request_duration_seconds_bucket{{{l},le=\"0.001\"}}"),
                "1",
            ),
            (
                format!("filament_http_request_duration_seconds_bucket{{{l},le=\"0.05\"}}"),
                "2",
            ),
            (
                format!("filament_http_request_duration_seconds_bucket{{{l},le=\"5\"}}"),
                "2",
            ),
            (
                format!("filament_http_request_duration_seconds_bucket{{{l},le=\"+Inf\"}}"),
                "3",
            ),
            (
                format!("filament_http_request_duration_seconds_count{{{l}}}"),
                "3",
            ),
        ] {
            let found = text
                .lines()
                .find_map(|t| t.strip_prefix(&line).map(str::trim));
            assert_eq!(found, Some(expected), "{line} in\n{text}");
        }
        assert!(text.contains("filament_build_info{version=\""), "{text}");
    }

    #[test]
    fn store_timings_render_two_unlabelled_histograms() {
        let t = StoreTimings::default();
        t.commit(Duration::from_micros(800));
        t.write(Duration::from_micros(800));
        t.write(Duration::from_millis(40));
        let text = t.render();
        for (line, expected) in [
            ("filament_store_commit_seconds_bucket{le=\"0.001\"}", "1"),
            ("filament_store_commit_seconds_count", "1"),
            ("filament_store_write_seconds_bucket{le=\"0.001\"}", "1"),
            ("filament_store_write_seconds_bucket{le=\"0.05\"}", "2"),
            ("filament_store_write_seconds_bucket{le=\"+Inf\"}", "2"),
            ("filament_store_write_seconds_count", "2"),
        ] {
            let found = text
                .lines()
                .find_map(|t| t.strip_prefix(line).map(str::trim));
            assert_eq!(found, Some(expected), "{line} in\n{text}");
        }
        assert!(
            text.contains("# TYPE filament_store_commit_seconds histogram"),
            "{text}"
        );
    }
}
