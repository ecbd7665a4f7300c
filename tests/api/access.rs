//! Behaviour checked: access control. With `--token` (or `FILAMENT_TOKEN`)
//! every route but `/healthz` answers 401 `unauthorized` with
//! `WWW-Authenticate: Bearer` unless the request carries
//! `Authorization: Bearer <token>` (scheme in any case): no header, a wrong
//! token, a prefix of it or it with a byte more are all refused, and a
//! refused POST creates no job; `/healthz` needs no token. Without
//! `--cors-origin` no response has CORS headers (and a preflight is 405);
//! with it, an allowed origin gets `Access-Control-Allow-Origin` (also on a
//! preflight, which carries no token, and on a 401), another origin none.

use crate::helpers::*;
use serde_json::json;

const SMALL: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "steps_per_cycle": 100, "cycles": 10}"#;

#[track_caller]
fn refused(r: &Response, what: &str) {
    check_error(r, 401, "unauthorized", None);
    check_eq(
        &format!("WWW-Authenticate of the 401 ({what})"),
        r.header("www-authenticate"),
        Some("Bearer"),
    );
}

#[test]
fn token_is_required_everywhere_but_healthz() {
    let dir = TempDir::new("token");
    let server = spawn_server(dir.path(), &["--token", "s3cret-token"]);
    let auth = |t: &str| format!("Bearer {t}");

    refused(&server.get("/v1/jobs"), "no Authorization");
    for wrong in ["s3cret-tokeX", "s3cret-toke", "s3cret-token!", ""] {
        let h = auth(wrong);
        refused(
            &server.request("GET", "/v1/jobs", &[("Authorization", &h)], None),
            &format!("token {wrong:?}"),
        );
    }
    refused(
        &server.request(
            "GET",
            "/v1/jobs",
            &[("Authorization", "Basic czNjcmV0LXRva2Vu")],
            None,
        ),
        "Basic scheme",
    );
    refused(&server.post("/v1/jobs", SMALL), "POST without a token");
    refused(&server.get("/metrics"), "/metrics without a token");
    refused(
        &server.get("/v1/theory?drive=heave&sp=4&amplitude=0.01"),
        "/v1/theory",
    );
    refused(&server.get("/nope"), "an unknown route");

    let h = server.get("/healthz");
    check_health(&h, "healthz without a token");

    let good = auth("s3cret-token");
    let list = server.request("GET", "/v1/jobs", &[("Authorization", &good)], None);
    check_eq("GET /v1/jobs with the token", list.status, 200);
    check_eq(
        "jobs after the refused POST",
        &list.json()["jobs"],
        &json!([]),
    );
    let lower = server.request(
        "GET",
        "/metrics",
        &[("Authorization", "bearer s3cret-token")],
        None,
    );
    check_eq("/metrics with scheme `bearer`", lower.status, 200);
    let r = server.request(
        "POST",
        "/v1/jobs",
        &[("Authorization", &good)],
        Some(SMALL.as_bytes()),
    );
    created_id(&r, "jobs");
}

#[test]
fn token_from_the_environment() {
    let dir = TempDir::new("token-env");
    let server = spawn_server_env(dir.path(), &[], &[("FILAMENT_TOKEN", "from-env")]);
    refused(&server.get("/v1/jobs"), "no Authorization");
    let r = server.request(
        "GET",
        "/v1/jobs",
        &[("Authorization", "Bearer from-env")],
        None,
    );
    check_eq("GET /v1/jobs with FILAMENT_TOKEN's token", r.status, 200);
}

#[test]
fn cors_is_off_by_default() {
    let dir = TempDir::new("cors-off");
    let server = spawn_server(dir.path(), &[]);
    let r = server.request("GET", "/v1/jobs", &[("Origin", "http://lab.test")], None);
    check_eq("GET /v1/jobs with an Origin", r.status, 200);
    check_eq(
        "Access-Control-Allow-Origin without --cors-origin",
        r.header("access-control-allow-origin"),
        None,
    );
    let pre = server.request(
        "OPTIONS",
        "/v1/jobs",
        &[
            ("Origin", "http://lab.test"),
            ("Access-Control-Request-Method", "POST"),
        ],
        None,
    );
    check_error(&pre, 405, "method_not_allowed", None);
    check_eq(
        "Access-Control-Allow-Origin of a preflight without --cors-origin",
        pre.header("access-control-allow-origin"),
        None,
    );
}

#[test]
fn cors_for_allowed_origins_only() {
    let dir = TempDir::new("cors-on");
    let server = spawn_server(
        dir.path(),
        &[
            "--cors-origin",
            "http://lab.test,http://other.test",
            "--cors-origin",
            "https://third.test:8443",
            "--token",
            "tok",
        ],
    );
    let auth = ("Authorization", "Bearer tok");
    for origin in ["http://lab.test", "https://third.test:8443"] {
        let r = server.request("GET", "/v1/jobs", &[("Origin", origin), auth], None);
        check_eq(&format!("GET /v1/jobs from {origin}"), r.status, 200);
        check_eq(
            &format!("Access-Control-Allow-Origin for {origin}"),
            r.header("access-control-allow-origin"),
            Some(origin),
        );
    }
    let r = server.request(
        "GET",
        "/v1/jobs",
        &[("Origin", "http://evil.test"), auth],
        None,
    );
    check_eq("GET /v1/jobs from another origin", r.status, 200);
    check_eq(
        "Access-Control-Allow-Origin for http://evil.test",
        r.header("access-control-allow-origin"),
        None,
    );
    // A browser's preflight carries no token.
    let pre = server.request(
        "OPTIONS",
        "/v1/jobs",
        &[
            ("Origin", "http://lab.test"),
            ("Access-Control-Request-Method", "POST"),
            (
                "Access-Control-Request-Headers",
                "authorization,content-type",
            ),
        ],
        None,
    );
    check_eq("status of the preflight", pre.status, 200);
    check_eq(
        "Access-Control-Allow-Origin of the preflight",
        pre.header("access-control-allow-origin"),
        Some("http://lab.test"),
    );
    let allowed = pre
        .header("access-control-allow-headers")
        .unwrap_or_default()
        .to_ascii_lowercase();
    check(
        allowed.contains("authorization") && allowed.contains("content-type"),
        "Access-Control-Allow-Headers of the preflight",
        &allowed,
        "authorization and content-type",
    );
    // A 401 is readable by the page too.
    let r = server.request("GET", "/v1/jobs", &[("Origin", "http://lab.test")], None);
    refused(&r, "from an allowed origin without a token");
    check_eq(
        "Access-Control-Allow-Origin of the 401",
        r.header("access-control-allow-origin"),
        Some("http://lab.test"),
    );
}
