//! Behaviour checked: the API finds and tells. `GET /openapi.yaml` serves
//! the repository's contract byte for byte as YAML, behind the token like
//! every route but `/healthz`. `GET /v1/sweeps` lists sweeps newest first
//! without their rows, with the status and progress `GET /v1/sweeps/{id}`
//! has, filters by that status and pages by `page_token`.

use crate::helpers::*;
use serde_json::{json, Value};

const SMALL: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "steps_per_cycle": 100, "cycles": 10}"#;

/// Fails when it starts: the step is above the paper integrator's bound.
const FAILS: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.5}, "sp": 4.0, "beads": 40, "integrator": "paper", "steps_per_cycle": 4, "error_estimate": false}"#;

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
