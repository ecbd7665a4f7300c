//! Behaviour checked: a job's life over HTTP. `POST /v1/jobs` answers 202
//! with `Location: /v1/jobs/{id}` and status "queued"; polling shows it
//! reach "succeeded" with created_at <= started_at <= finished_at and
//! progress.fraction == 1; its result is bit-identical (every number's text)
//! to what `filament run` prints for the same spec, `numerics.run_time_s`
//! (and any nested `run_time_s`, a wall-clock timing) aside. `GET /v1/jobs`
//! lists jobs, filters by status and pages with `page_size` /
//! `next_page_token`; `page_size=0` is 400 `invalid_parameter` naming
//! `page_size`.

use crate::helpers::*;
use serde_json::Value;

const SPEC: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "steps_per_cycle": 100, "cycles": 30}"#;

#[test]
fn job_runs_to_success_and_matches_the_cli() {
    let dir = TempDir::new("lifecycle");
    let server = spawn_server(dir.path(), &[]);

    let r = server.post("/v1/jobs", SPEC);
    let id = created_id(&r, "jobs");
    let posted = r.json();
    check_eq(
        "status in the 202 body",
        posted["status"].as_str(),
        Some("queued"),
    );
    check_eq(
        "spec in the 202 body",
        &posted["spec"],
        &serde_json::from_str::<serde_json::Value>(SPEC).expect("spec json"),
    );

    let job = wait_for_job(&server, &id, DEADLINE);
    check_eq("final status", job["status"].as_str(), Some("succeeded"));
    let ts = |k: &str| {
        job[k]
            .as_str()
            .unwrap_or_else(|| panic!("{k}: measured {}, expected an RFC 3339 string", job[k]))
            .to_string()
    };
    let (created, started, finished) = (ts("created_at"), ts("started_at"), ts("finished_at"));
    check(
        created <= started && started <= finished,
        "created_at <= started_at <= finished_at",
        (&created, &started, &finished),
        "non-decreasing timestamps",
    );
    check_eq(
        "progress.fraction of a succeeded job",
        job["progress"]["fraction"].as_f64(),
        Some(1.0),
    );

    // The result against `filament run` on the same spec, number texts exact.
    let served = server.get(&format!("/v1/jobs/{id}")).json();
    let mut result = served.at(&["result"]).clone();
    let mut cli: Value = serde_json::from_str(&cli_run(SPEC)).expect("filament run prints JSON");
    // Wall-clock timings: numerics.run_time_s, and any nested run_time_s.
    result.remove_everywhere("run_time_s");
    cli.remove_everywhere("run_time_s");
    let diffs = result.differences(&cli);
    check(
        diffs.is_empty(),
        &format!(
            "job result (cycle_averages, cycles and the rest, without run_time_s) \
             served over HTTP vs printed by `filament run` for the same spec: {} difference(s), \
             as \"path: served vs CLI\"",
            diffs.len()
        ),
        &diffs,
        "none (bit-identical JSON values)",
    );
}

fn ids(list: &serde_json::Value) -> Vec<String> {
    list["jobs"]
        .as_array()
        .unwrap_or_else(|| panic!("job list: measured {list}, expected {{\"jobs\": [...]}}"))
        .iter()
        .map(|j| j["id"].as_str().unwrap_or_default().to_string())
        .collect()
}

#[test]
fn list_filters_by_status_and_pages() {
    let dir = TempDir::new("list");
    let server = spawn_server(dir.path(), &[]);
    let first = submit_job(&server, SPEC);
    let job = wait_for_job(&server, &first, DEADLINE);
    check_eq(
        "first job's status",
        job["status"].as_str(),
        Some("succeeded"),
    );

    let all = server.get("/v1/jobs");
    check_eq("GET /v1/jobs status", all.status, 200);
    check_eq("ids in GET /v1/jobs", ids(&all.json()), vec![first.clone()]);
    let summary = &all.json()["jobs"][0];
    check_eq(
        "status in the listing",
        summary["status"].as_str(),
        Some("succeeded"),
    );
    check_eq(
        "spec in the listing (as GET /v1/jobs/{id} has it)",
        &summary["spec"],
        &job["spec"],
    );
    check(
        summary.get("result").is_none(),
        "result in the listing",
        summary,
        "absent",
    );

    let ok = server.get("/v1/jobs?status=succeeded");
    check_eq("GET ?status=succeeded status", ok.status, 200);
    check_eq(
        "ids with status=succeeded",
        ids(&ok.json()),
        vec![first.clone()],
    );
    let queued = server.get("/v1/jobs?status=queued");
    check_eq("GET ?status=queued status", queued.status, 200);
    check_eq(
        "ids with status=queued",
        ids(&queued.json()),
        Vec::<String>::new(),
    );

    let second = submit_job(&server, SPEC);
    wait_for_job(&server, &second, DEADLINE);
    let p1 = server.get("/v1/jobs?page_size=1");
    check_eq("GET ?page_size=1 status", p1.status, 200);
    let p1 = p1.json();
    check_eq("ids on page 1 of size 1", ids(&p1), vec![first.clone()]);
    let token = p1["next_page_token"]
        .as_str()
        .unwrap_or_else(|| panic!("page 1: measured {p1}, expected a next_page_token"))
        .to_string();
    let p2 = server.get(&format!("/v1/jobs?page_size=1&page_token={token}"));
    check_eq("GET page 2 status", p2.status, 200);
    let p2 = p2.json();
    check_eq("ids on page 2 of size 1", ids(&p2), vec![second.clone()]);
    check(
        p2.get("next_page_token").is_none(),
        "next_page_token on the last page",
        &p2,
        "absent",
    );

    let bad = server.get("/v1/jobs?page_size=0");
    check_error(&bad, 400, "invalid_parameter", Some("page_size"));
}
