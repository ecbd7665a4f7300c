//! The browser page: the sweeps and jobs at `/`, a sweep's page at
//! `/sweeps/{id}` and a job's at `/jobs/{id}`, from assets compiled into the
//! binary (nothing is fetched from elsewhere at run time).
//!
//! Invariant: these routes hold no data. One HTML shell serves every page;
//! `app.js` reads the path and draws it from the JSON API, sending the
//! bearer token it was given. So the shell and its assets need no token
//! (the prompt for one must be able to appear), and what they reveal is
//! only the code that every copy of the binary carries.

use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;

const INDEX_HTML: &str = include_str!("assets/index.html");
const APP_JS: &str = include_str!("assets/app.js");
const STYLE_CSS: &str = include_str!("assets/style.css");

/// Scripts, styles and requests from this origin only; inline styles are
/// allowed because the service's SVG plots, inlined in the page, carry
/// presentation attributes.
const CSP: &str = "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; \
                   img-src 'self' data: blob:; connect-src 'self'; frame-ancestors 'none'";

/// The page's routes, merged into the service's router.
pub fn router<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route("/", get(shell))
        .route("/sweeps/{id}", get(shell))
        .route("/jobs/{id}", get(shell))
        .route("/assets/app.js", get(app_js))
        .route("/assets/style.css", get(style_css))
}

/// Whether `path` is one of [`router`]'s: the routes that the token check
/// lets through.
pub fn is_page_path(path: &str) -> bool {
    let one_segment = |rest: &str| !rest.is_empty() && !rest.contains('/');
    match path {
        "/" | "/assets/app.js" | "/assets/style.css" => true,
        p => p
            .strip_prefix("/sweeps/")
            .or_else(|| p.strip_prefix("/jobs/"))
            .is_some_and(one_segment),
    }
}

fn asset(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            // The binary is the page's version: revalidate, so that an
            // upgraded server is not shown with an old script.
            (header::CACHE_CONTROL, "no-cache"),
            (header::CONTENT_SECURITY_POLICY, CSP),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        ],
        body,
    )
        .into_response()
}

async fn shell() -> Response {
    asset("text/html; charset=utf-8", INDEX_HTML)
}

async fn app_js() -> Response {
    asset("text/javascript; charset=utf-8", APP_JS)
}

async fn style_css() -> Response {
    asset("text/css; charset=utf-8", STYLE_CSS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn page_paths_are_exactly_the_routes() {
        for p in ["/", "/sweeps/swp-1", "/jobs/job-1", "/assets/app.js"] {
            assert!(is_page_path(p), "{p}");
        }
        for p in [
            "/v1/jobs",
            "/jobs/",
            "/jobs/a/b",
            "/sweeps/a/events",
            "/assets/other.js",
            "/metrics",
            "/openapi.yaml",
        ] {
            assert!(!is_page_path(p), "{p}");
        }
    }
}
