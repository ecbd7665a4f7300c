//! Who may call the service: an optional bearer token (every route but
//! `/healthz`, `/readyz` and the browser page's, which hold no data: `page`) and optional CORS for named browser origins. Both are off
//! unless `filament serve` is given `--token` (or `FILAMENT_TOKEN`) and
//! `--cors-origin`; the default bind address is loopback either way.

use crate::service::error::{ApiError, ErrorCode};
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::Router;
use std::sync::Arc;
use std::time::Duration;
use tower_http::cors::{AllowOrigin, CorsLayer};

/// The access rules of one server.
#[derive(Clone, PartialEq, Default)]
pub struct Access {
    /// The bearer token every request but `/healthz` and `/readyz` must carry.
    pub token: Option<String>,
    /// Origins a browser may call from (`*` for any); empty: no CORS.
    pub cors_origins: Vec<String>,
}

impl std::fmt::Debug for Access {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Access")
            .field("token", &self.token.as_ref().map(|_| "(set)"))
            .field("cors_origins", &self.cors_origins)
            .finish()
    }
}

/// An entry of a `--cors-origin` value that is not `*` or
/// `scheme://host[:port]`; clap's message adds the flag and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("not an origin like http://localhost:3000 or *: {origin}")]
pub struct OriginError {
    /// The entry, trimmed.
    pub origin: String,
}

/// Splits a `--cors-origin` value (one origin or a comma list) and checks
/// that each is `*` or `scheme://host[:port]` (no path, no trailing slash:
/// what a browser sends in `Origin`).
pub fn parse_origins(text: &str) -> Result<Vec<String>, OriginError> {
    text.split(',')
        .map(str::trim)
        .filter(|o| !o.is_empty())
        .map(|o| {
            let rest = o
                .strip_prefix("http://")
                .or_else(|| o.strip_prefix("https://"));
            let ok = o == "*"
                || rest.is_some_and(|r| !r.is_empty() && !r.contains('/'))
                    && HeaderValue::from_str(o).is_ok();
            if ok {
                Ok(o.to_string())
            } else {
                Err(OriginError {
                    origin: o.to_string(),
                })
            }
        })
        .collect()
}

impl Access {
    /// `router` behind the token check and the CORS layer (outermost, so
    /// that preflights, which carry no token, and 401s get CORS headers).
    pub fn wrap(&self, router: Router) -> Router {
        let mut r = router;
        if let Some(t) = &self.token {
            let token: Arc<[u8]> = t.as_bytes().into();
            r = r.layer(axum::middleware::from_fn_with_state(token, require_token));
        }
        if !self.cors_origins.is_empty() {
            r = r.layer(self.cors());
        }
        r
    }

    fn cors(&self) -> CorsLayer {
        let origins = if self.cors_origins.iter().any(|o| o == "*") {
            AllowOrigin::any()
        } else {
            AllowOrigin::list(
                self.cors_origins
                    .iter()
                    .filter_map(|o| HeaderValue::from_str(o).ok()),
            )
        };
        CorsLayer::new()
            .allow_origin(origins)
            .allow_methods([Method::GET, Method::POST, Method::DELETE])
            .allow_headers([
                header::AUTHORIZATION,
                header::CONTENT_TYPE,
                header::ACCEPT,
                header::HeaderName::from_static("idempotency-key"),
            ])
            .expose_headers([
                header::LOCATION,
                header::RETRY_AFTER,
                header::WWW_AUTHENTICATE,
            ])
            .max_age(Duration::from_secs(600))
    }
}

/// Whether `given` equals `expected`, in a time that depends only on the
/// length of `expected`: every byte is compared (xor, accumulated), and a
/// length difference fails the same way, with no early exit.
pub fn tokens_match(given: &[u8], expected: &[u8]) -> bool {
    let mut diff = given.len() ^ expected.len();
    for (i, e) in expected.iter().enumerate() {
        let g = given.get(i).copied().unwrap_or(0);
        diff |= usize::from(g ^ e);
    }
    std::hint::black_box(diff) == 0
}

/// The credentials of `Authorization: Bearer <token>` (scheme in any case).
fn bearer(headers: &HeaderMap) -> Option<&[u8]> {
    let v = headers.get(header::AUTHORIZATION)?.as_bytes();
    let space = v.iter().position(|&b| b == b' ')?;
    let (scheme, rest) = v.split_at(space);
    if !scheme.eq_ignore_ascii_case(b"bearer") {
        return None;
    }
    let start = rest.iter().position(|&b| b != b' ')?;
    Some(&rest[start..])
}

async fn require_token(State(token): State<Arc<[u8]>>, req: Request, next: Next) -> Response {
    let ok = bearer(req.headers()).is_some_and(|given| tokens_match(given, &token));
    let path = req.uri().path();
    if ok || path == "/healthz" || path == "/readyz" || crate::service::page::is_page_path(path) {
        return next.run(req).await;
    }
    let mut resp = ApiError::new(
        ErrorCode::Unauthorized,
        "missing or invalid bearer token: send Authorization: Bearer <token>",
    )
    .into_response();
    resp.headers_mut()
        .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_match_only_when_equal() {
        assert!(tokens_match(b"s3cret", b"s3cret"));
        assert!(!tokens_match(b"s3creT", b"s3cret"));
        assert!(!tokens_match(b"s3cre", b"s3cret"));
        assert!(!tokens_match(b"s3crett", b"s3cret"));
        assert!(!tokens_match(b"", b"s3cret"));
        // A prefix padded with the NUL bytes that stand in for missing ones.
        assert!(!tokens_match(b"s3cret\0", b"s3cret"));
    }

    #[test]
    fn bearer_scheme_is_case_insensitive() {
        let mut h = HeaderMap::new();
        h.insert(
            header::AUTHORIZATION,
            HeaderValue::from_static("bearer  abc"),
        );
        assert_eq!(bearer(&h), Some(&b"abc"[..]));
        h.insert(header::AUTHORIZATION, HeaderValue::from_static("Basic abc"));
        assert_eq!(bearer(&h), None);
        h.insert(header::AUTHORIZATION, HeaderValue::from_static("Bearer"));
        assert_eq!(bearer(&h), None);
    }

    #[test]
    fn origins_are_checked() {
        assert_eq!(
            parse_origins("http://a.test, https://b.test:8443").unwrap(),
            vec!["http://a.test", "https://b.test:8443"]
        );
        assert_eq!(parse_origins("*").unwrap(), vec!["*"]);
        assert_eq!(
            parse_origins("http://a.test, a.test"),
            Err(OriginError {
                origin: "a.test".into()
            })
        );
        assert!(parse_origins("http://a.test/").is_err());
        assert!(parse_origins("http://").is_err());
    }
}
