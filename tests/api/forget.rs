//! Behaviour checked: the API finds and tells. `GET /openapi.yaml` serves
//! the repository's contract byte for byte as YAML, behind the token like
//! every route but `/healthz`. `GET /v1/sweeps` lists sweeps newest first
//! without their rows, with the status and progress `GET /v1/sweeps/{id}`
//! has, filters by that status and pages by `page_token`. `DELETE` of an
//! ended job or sweep is 204 and it is gone (404 after, gone from the
//! lists, a sweep's points with it); 409 `conflict` while it is queued or
//! running, saying to cancel first; 409 for a sweep's point, saying to
//! delete the sweep, and, while the sweep runs, to cancel it first; once a
//! sweep's cancel is under way, neither 409 asks for a cancel again; 404
//! for an unknown id. An `Idempotency-Key` sent
//! again with the same body (whitespace aside) answers 202 with the same
//! job or sweep and creates nothing; with another body 422
//! `idempotency_mismatch`; a key per route.

use crate::helpers::*;
use serde_json::{json, Value};

const SMALL: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "steps_per_cycle": 100, "cycles": 10}"#;

/// Fails in its first steps: a torque of 1e4 k/L at 4 steps per cycle does
/// not converge.
const FAILS: &str = r#"{"drive": {"kind": "torque", "amplitude": 10000}, "sp": 4.0, "beads": 100, "steps_per_cycle": 4, "cycles": 3, "error_estimate": false}"#;

fn sweep_of(base: &str) -> String {
    let base: Value = serde_json::from_str(base).expect("spec JSON");
    json!({"base": base, "vary": {"sp": [3, 4]}}).to_string()
}

fn listed_ids(v: &Value) -> Vec<String> {
    v["sweeps"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s["id"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn sweeps_are_listed_newest_first_filtered_and_paged() {
    let dir = TempDir::new("sweep-list");
    let server = spawn_server(dir.path(), &[]);
    let ok = submit_sweep(&server, &sweep_of(SMALL));
    let ok_view = wait_for_sweep(&server, &ok, DEADLINE);
    let failed = submit_sweep(&server, &sweep_of(FAILS));
    wait_for_sweep(&server, &failed, DEADLINE);

    let all = server.get("/v1/sweeps");
    check_eq("GET /v1/sweeps status", all.status, 200);
    let all = all.json();
    check_eq(
        "ids, newest first",
        listed_ids(&all),
        vec![failed.clone(), ok.clone()],
    );
    let first = &all["sweeps"][1];
    for key in ["status", "progress", "created_at", "base", "vary"] {
        check_eq(
            &format!("{key} of a listed sweep vs GET /v1/sweeps/{{id}}"),
            &first[key],
            &ok_view[key],
        );
    }
    check(
        first.get("rows").is_none(),
        "rows of a listed sweep",
        first,
        "absent",
    );
    check_eq(
        "status of the failed sweep",
        all["sweeps"][0]["status"].as_str(),
        Some("failed"),
    );

    let only = server.get("/v1/sweeps?status=failed").json();
    check_eq(
        "ids with status=failed",
        listed_ids(&only),
        vec![failed.clone()],
    );
    let none = server.get("/v1/sweeps?status=running").json();
    check_eq(
        "ids with status=running",
        listed_ids(&none),
        Vec::<String>::new(),
    );

    let p1 = server.get("/v1/sweeps?page_size=1").json();
    check_eq(
        "ids on page 1 of size 1",
        listed_ids(&p1),
        vec![failed.clone()],
    );
    let token = p1["next_page_token"]
        .as_str()
        .unwrap_or_else(|| panic!("page 1: measured {p1}, expected a next_page_token"))
        .to_string();
    let p2 = server
        .get(&format!("/v1/sweeps?page_size=1&page_token={token}"))
        .json();
    check_eq("ids on page 2 of size 1", listed_ids(&p2), vec![ok.clone()]);
    check(
        p2.get("next_page_token").is_none(),
        "next_page_token on the last page",
        &p2,
        "absent",
    );

    check_error(
        &server.get("/v1/sweeps?page_size=0"),
        400,
        "invalid_parameter",
        Some("page_size"),
    );
    check_error(
        &server.get("/v1/sweeps?status=done"),
        400,
        "invalid_parameter",
        Some("status"),
    );
    check_error(
        &server.get("/v1/sweeps?color=red"),
        400,
        "invalid_parameter",
        Some("color"),
    );
    // A mistyped token is refused, not taken as an empty or a first page.
    for path in [
        "/v1/sweeps?page_size=1&page_token=garbage",
        "/v1/jobs?page_token=garbage",
        "/v1/jobs?page_token=swp-0193c1b2e4f17b4d8e3f6a7b8c9d0e13",
    ] {
        check_error(
            &server.get(path),
            400,
            "invalid_parameter",
            Some("page_token"),
        );
    }
}

#[test]
fn openapi_yaml_is_served_behind_the_token() {
    let dir = TempDir::new("openapi");
    let server = spawn_server(dir.path(), &["--token", "t0ken"]);
    check_error(&server.get("/openapi.yaml"), 401, "unauthorized", None);
    let r = server.request(
        "GET",
        "/openapi.yaml",
        &[("Authorization", "Bearer t0ken")],
        None,
    );
    check_eq("GET /openapi.yaml status", r.status, 200);
    let ct = r.header("content-type").unwrap_or_default();
    check(
        ct.contains("yaml"),
        "content-type of /openapi.yaml",
        ct,
        "application/yaml",
    );
    let file = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
        .expect("openapi.yaml is readable");
    check(
        r.text() == file,
        "body of /openapi.yaml",
        r.text().len(),
        "the file's text",
    );
}

#[test]
fn ended_jobs_and_sweeps_are_deleted_running_ones_refused() {
    let _cpu = cpu_heavy();
    let dir = TempDir::new("delete");
    let server = spawn_server(dir.path(), &["--workers", "1"]);
    let done = submit_job(&server, SMALL);
    wait_for_job(&server, &done, DEADLINE);
    let sweep = submit_sweep(&server, &sweep_of(SMALL));
    let view = wait_for_sweep(&server, &sweep, DEADLINE);
    let points: Vec<String> = view["rows"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|r| r["job_id"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    check_eq("points of the sweep", points.len(), 2);

    // One worker: the first long job runs, the second waits in the queue.
    let running = submit_job(&server, crate::cancel::LONG);
    let queued = submit_job(&server, crate::cancel::LONG);
    poll_until(
        &server,
        &format!("/v1/jobs/{running}"),
        DEADLINE,
        "the first long job running",
        |j| j["status"] == "running",
    );
    for (id, status) in [(&running, "running"), (&queued, "queued")] {
        let r = server.request("DELETE", &format!("/v1/jobs/{id}"), &[], None);
        let e = check_error(&r, 409, "conflict", None);
        let msg = e["message"].as_str().unwrap_or_default();
        check(
            msg.contains(status) && msg.contains("cancel"),
            &format!("message of the 409 for a {status} job"),
            msg,
            "its status and to cancel first",
        );
        check_eq(
            &format!("the {status} job after the refused DELETE"),
            server.get(&format!("/v1/jobs/{id}")).status,
            200,
        );
    }

    let r = server.request("DELETE", &format!("/v1/jobs/{}", points[0]), &[], None);
    let e = check_error(&r, 409, "conflict", None);
    let msg = e["message"].as_str().unwrap_or_default();
    check(
        msg.contains(&sweep) && msg.contains("DELETE /v1/sweeps/"),
        "message of the 409 for a sweep's point",
        msg,
        "to delete its sweep",
    );

    let r = server.request("DELETE", &format!("/v1/jobs/{done}"), &[], None);
    check_eq("DELETE of an ended job", r.status, 204);
    check_eq("its body", r.body.len(), 0);
    check_error(
        &server.get(&format!("/v1/jobs/{done}")),
        404,
        "not_found",
        None,
    );
    let r = server.request("DELETE", &format!("/v1/jobs/{done}"), &[], None);
    check_error(&r, 404, "not_found", None);

    let r = server.request("DELETE", &format!("/v1/sweeps/{sweep}"), &[], None);
    check_eq("DELETE of an ended sweep", r.status, 204);
    check_error(
        &server.get(&format!("/v1/sweeps/{sweep}")),
        404,
        "not_found",
        None,
    );
    for p in &points {
        check_error(
            &server.get(&format!("/v1/jobs/{p}")),
            404,
            "not_found",
            None,
        );
    }
    check_eq(
        "GET /v1/sweeps after the delete",
        listed_ids(&server.get("/v1/sweeps").json()),
        Vec::<String>::new(),
    );
    let left: Vec<String> = server.get("/v1/jobs").json()["jobs"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|j| j["id"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    check_eq("jobs left", left, vec![running.clone(), queued.clone()]);
    check_error(
        &server.request("DELETE", "/v1/sweeps/swp-none", &[], None),
        404,
        "not_found",
        None,
    );

    // A running sweep is refused too, and deleted once cancelled.
    let long_sweep = submit_sweep(&server, &sweep_of(crate::cancel::LONG));
    let r = server.request("DELETE", &format!("/v1/sweeps/{long_sweep}"), &[], None);
    let e = check_error(&r, 409, "conflict", None);
    check(
        e["message"].as_str().is_some_and(|m| m.contains("cancel")),
        "message of the 409 for an unfinished sweep",
        &e,
        "to cancel first",
    );
    for id in [&running, &queued] {
        server.post(&format!("/v1/jobs/{id}/cancel"), "");
    }
    server.post(&format!("/v1/sweeps/{long_sweep}/cancel"), "");
    wait_for_sweep(&server, &long_sweep, DEADLINE);
    let r = server.request("DELETE", &format!("/v1/sweeps/{long_sweep}"), &[], None);
    check_eq("DELETE of the cancelled sweep", r.status, 204);
    wait_for_job(&server, &running, DEADLINE);
    let r = server.request("DELETE", &format!("/v1/jobs/{running}"), &[], None);
    check_eq("DELETE of the cancelled job", r.status, 204);
}

/// A point of about a second a cycle (1000 beads): still running a moment
/// after its sweep's cancel.
const SLOW: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 8.0, "beads": 1000, "steps_per_cycle": 2000, "cycles": 1000, "tolerance": 1e-9}"#;

/// The message of the 409 a DELETE of `path` gets.
#[track_caller]
fn refused_delete(server: &Server, path: &str) -> String {
    let r = server.request("DELETE", path, &[], None);
    let e = check_error(&r, 409, "conflict", None);
    e["message"].as_str().unwrap_or_default().to_string()
}

#[test]
fn a_409_never_suggests_a_delete_that_would_be_refused() {
    let _cpu = cpu_heavy();
    let dir = TempDir::new("delete-advice");
    let server = spawn_server(dir.path(), &["--workers", "1"]);
    let sweep = submit_sweep(&server, &sweep_of(SLOW));
    let view = poll_until(
        &server,
        &format!("/v1/sweeps/{sweep}"),
        DEADLINE,
        "the sweep's first point running",
        |v| v["rows"][0]["status"] == "running",
    );
    let point = view["rows"][0]["job_id"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    let cancel = format!("cancel it first (POST /v1/sweeps/{sweep}/cancel)");
    for path in [format!("/v1/jobs/{point}"), format!("/v1/sweeps/{sweep}")] {
        let msg = refused_delete(&server, &path);
        check(
            msg.contains(&cancel) && !msg.contains("which has ended"),
            &format!("409 of DELETE {path} while the sweep runs"),
            &msg,
            &format!("{cancel:?} before any delete"),
        );
    }
    server.post(&format!("/v1/sweeps/{sweep}/cancel"), "");
    for path in [format!("/v1/jobs/{point}"), format!("/v1/sweeps/{sweep}")] {
        let msg = refused_delete(&server, &path);
        check(
            msg.contains("its cancel is under way") && !msg.contains("cancel it first"),
            &format!("409 of DELETE {path} while the sweep's cancel is under way"),
            &msg,
            "to wait for the running point, not to cancel again",
        );
    }
    wait_for_sweep(&server, &sweep, DEADLINE);
    let msg = refused_delete(&server, &format!("/v1/jobs/{point}"));
    check(
        msg.contains(&format!(
            "which has ended: delete the sweep (DELETE /v1/sweeps/{sweep})"
        )),
        "409 of DELETE of an ended sweep's point",
        &msg,
        "to delete the sweep",
    );
    let r = server.request("DELETE", &format!("/v1/sweeps/{sweep}"), &[], None);
    check_eq("the DELETE the 409 suggested", r.status, 204);
}

fn keyed_post(server: &Server, path: &str, key: &str, body: &str) -> Response {
    server.request(
        "POST",
        path,
        &[
            ("Idempotency-Key", key),
            ("Content-Type", "application/json"),
        ],
        Some(body.as_bytes()),
    )
}

fn count(server: &Server, list: &str) -> usize {
    let v = server.get(&format!("/v1/{list}?page_size=1000")).json();
    v[list].as_array().map_or(0, Vec::len)
}

#[test]
fn an_idempotency_key_returns_the_same_resource() {
    let dir = TempDir::new("idempotency");
    let server = spawn_server(dir.path(), &[]);
    let first = keyed_post(&server, "/v1/jobs", "retry-1", SMALL);
    let id = created_id(&first, "jobs");
    let spaced = SMALL.replace(", ", " ,  ");
    for (what, body) in [
        ("the same body", SMALL),
        ("the same body, respaced", &spaced),
    ] {
        let again = keyed_post(&server, "/v1/jobs", "retry-1", body);
        check_eq(&format!("status of a retry with {what}"), again.status, 202);
        check_eq(
            &format!("id of a retry with {what}"),
            again.json()["id"].as_str(),
            Some(id.as_str()),
        );
        check_eq(
            &format!("Location of a retry with {what}"),
            again.header("location"),
            first.header("location"),
        );
    }
    check_eq(
        "jobs after three keyed submissions",
        count(&server, "jobs"),
        1,
    );
    let other = SMALL.replace("\"sp\": 4.0", "\"sp\": 5.0");
    let r = keyed_post(&server, "/v1/jobs", "retry-1", &other);
    check_error(&r, 422, "idempotency_mismatch", Some("Idempotency-Key"));
    check_eq("jobs after a mismatched retry", count(&server, "jobs"), 1);
    let second = created_id(&keyed_post(&server, "/v1/jobs", "retry-2", SMALL), "jobs");
    check(
        second != id,
        "a new key makes a new job",
        &second,
        "another id",
    );
    let unkeyed = created_id(&server.post("/v1/jobs", SMALL), "jobs");
    check(
        unkeyed != id,
        "no key makes a new job",
        &unkeyed,
        "another id",
    );
    check_eq("jobs in the end", count(&server, "jobs"), 3);

    let sweep = sweep_of(SMALL);
    let s1 = created_id(
        &keyed_post(&server, "/v1/sweeps", "retry-1", &sweep),
        "sweeps",
    );
    let again = keyed_post(&server, "/v1/sweeps", "retry-1", &sweep);
    check_eq("status of a sweep retry", again.status, 202);
    check_eq(
        "id of a sweep retry",
        again.json()["id"].as_str(),
        Some(s1.as_str()),
    );
    check_eq("sweeps after a keyed retry", count(&server, "sweeps"), 1);
    check_eq(
        "jobs with the sweep's two points",
        count(&server, "jobs"),
        5,
    );
    let r = keyed_post(
        &server,
        "/v1/sweeps",
        "retry-1",
        &sweep_of(crate::cancel::LONG),
    );
    check_error(&r, 422, "idempotency_mismatch", Some("Idempotency-Key"));

    let long_key = "k".repeat(256);
    let r = keyed_post(&server, "/v1/jobs", &long_key, SMALL);
    check_error(&r, 400, "invalid_parameter", Some("Idempotency-Key"));
    check_eq("jobs after a refused key", count(&server, "jobs"), 5);
}
