//! The browser page: the sweeps and jobs at `/`, a sweep's page at
//! `/sweeps/{id}` and a job's at `/jobs/{id}`, from assets compiled into the
//! binary (nothing is fetched from elsewhere at run time).
//!
//! Invariant: these routes hold no data. One HTML shell serves every page;
//! `app.js` reads the path and draws it from the JSON API, sending the
//! bearer token it was given. So the shell and its assets need no token
//! (the prompt for one must be able to appear), and what they reveal is
//! only the code that every copy of the binary carries, and whether this
//! server wants a token (which any 401 says too): the shell's
//! `<meta name="filament-token">`, so that the page asks for the token
//! before its first request instead of after a refused one.

use axum::body::Bytes;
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

/// The placeholder in `index.html` for whether the server wants a token.
const TOKEN_MARK: &str = "{{token}}";

/// The page's routes, merged into the service's router; `token_required`
/// when the API wants a bearer token.
pub fn router<S: Clone + Send + Sync + 'static>(token_required: bool) -> Router<S> {
    let html = Bytes::from(shell_html(token_required));
    let shell = move || {
        let html = html.clone();
        async move { asset("text/html; charset=utf-8", html) }
    };
    Router::new()
        .route("/", get(shell.clone()))
        .route("/sweeps/{id}", get(shell.clone()))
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

/// The HTML shell, saying whether the API wants a token.
fn shell_html(token_required: bool) -> String {
    INDEX_HTML.replace(TOKEN_MARK, if token_required { "required" } else { "none" })
}

fn asset(content_type: &'static str, body: impl IntoResponse) -> Response {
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
    fn the_shell_says_whether_a_token_is_needed() {
        assert!(INDEX_HTML.contains(TOKEN_MARK));
        for (needed, says) in [(true, "required"), (false, "none")] {
            let html = shell_html(needed);
            assert!(!html.contains(TOKEN_MARK), "{needed}");
            assert!(
                html.contains(&format!(r#"<meta name="filament-token" content="{says}">"#)),
                "{needed}"
            );
        }
    }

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
