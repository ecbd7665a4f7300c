//! Behaviour checked: `/readyz` is readiness, `/healthz` liveness.
//!
//! - On redb, with a token: `/readyz` answers 200 `{"status": "ready"}`
//!   without the token, like `/healthz`.
//! - On a PostgreSQL of its own (skipped with a printed line when
//!   PostgreSQL is not installed, unless FILAMENT_REQUIRE_PG is set): 200
//!   while the database runs; once it is stopped, 503 `unavailable` with
//!   `Retry-After`, each answer within 5 s, while `/healthz` still answers
//!   200 and a read answers 503 (never a 500); once the database is started
//!   again, 200 by itself within 20 s, with no restart of the server.

use crate::helpers::*;
use crate::pg;
use std::time::{Duration, Instant};

#[test]
fn readyz_needs_no_token() {
    let dir = TempDir::new("ready-token");
    let server = spawn_server_env(
        dir.path(),
        &["--workers", "0"],
        &[("FILAMENT_TOKEN", "s3cret")],
    );
    let r = server.get("/readyz");
    check_eq("GET /readyz without the token", r.status, 200);
    check_eq("readyz body", r.json()["status"].as_str(), Some("ready"));
    check_eq(
        "GET /v1/jobs without the token",
        server.get("/v1/jobs").status,
        401,
    );
}

#[test]
fn readyz_follows_postgresql_down_and_back() {
    let Some(cluster) = pg::own_cluster("readyz_follows_postgresql_down_and_back") else {
        return;
    };
    let url = cluster.new_database("ready");
    let server = crate::scale::serve_api_only(&url);
    let r = server.get("/readyz");
    check_eq("GET /readyz with PostgreSQL up", r.status, 200);
    check_eq("readyz body", r.json()["status"].as_str(), Some("ready"));

    cluster.stop_fast();
    for i in 0..3 {
        let t = Instant::now();
        let r = server.get("/readyz");
        let took = t.elapsed();
        check_error(&r, 503, "unavailable", None);
        check(
            r.header("retry-after")
                .is_some_and(|v| v.parse::<u64>().is_ok()),
            &format!("Retry-After of /readyz number {i} while PostgreSQL is down"),
            r.header("retry-after"),
            "whole seconds",
        );
        check(
            took < Duration::from_secs(5),
            "time to answer /readyz while PostgreSQL is down",
            took,
            "< 5 s",
        );
        check_health(&server.get("/healthz"), "healthz while PostgreSQL is down");
        check_error(&server.get("/v1/jobs"), 503, "unavailable", None);
    }

    cluster.start();
    let back = Instant::now();
    let mut last = 0;
    while back.elapsed() < Duration::from_secs(20) {
        last = server.get("/readyz").status;
        if last == 200 {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    check_eq(
        "GET /readyz once PostgreSQL is back (within 20 s)",
        last,
        200,
    );
    println!(
        "readyz: 200 again {:.2} s after PostgreSQL accepted connections",
        back.elapsed().as_secs_f64()
    );
    check_eq(
        "GET /v1/jobs once PostgreSQL is back",
        server.get("/v1/jobs").status,
        200,
    );
}
