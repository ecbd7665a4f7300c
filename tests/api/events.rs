//! Behaviour checked: `GET /v1/jobs/{id}/events` on a job of about a second
//! is a chunked `text/event-stream` with at least one `event: progress`
//! whose data is a JSON progress (fraction in [0, 1], non-decreasing), and
//! it ends with one `event: end` whose data is the job summary with status
//! "succeeded"; the server then closes the stream. For a finished job the
//! stream is the `end` event alone. `GET /v1/sweeps/{id}/events` does the
//! same for a sweep: `progress` events with the points ended of all, never
//! decreasing, then one `end` with every point ended and status
//! "succeeded".

use crate::helpers::*;
use serde_json::Value;
use std::io::{BufRead, BufReader, Read};

/// Three cycles of about 0.4 s each in a release build.
const SECOND: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 400, "steps_per_cycle": 2000, "cycles": 3, "tolerance": 1e-12}"#;

/// (event name, data) pairs of an event stream, read incrementally from
/// the body as the server sends it, block by block, to the stream's end;
/// comments are skipped.
#[track_caller]
fn events(body: impl Read, path: &str) -> Vec<(String, String)> {
    let mut body = BufReader::new(body);
    let mut out = Vec::new();
    let mut name = String::from("message");
    let mut data: Vec<String> = Vec::new();
    let mut any = false;
    let mut line = String::new();
    loop {
        line.clear();
        let n = body.read_line(&mut line).unwrap_or_else(|e| {
            panic!("GET {path}: measured read error {e} after events {out:?}, expected the stream to its end")
        });
        let text = line.trim_end_matches(['\n', '\r']);
        if n == 0 || text.is_empty() {
            // The end of a block (or of the stream).
            if any {
                out.push((name, data.join("\n")));
            }
            name = String::from("message");
            data.clear();
            any = false;
            if n == 0 {
                return out;
            }
        } else if let Some(v) = text.strip_prefix("event:") {
            name = v.trim_start().to_string();
            any = true;
        } else if let Some(v) = text.strip_prefix("data:") {
            data.push(v.strip_prefix(' ').unwrap_or(v).to_string());
            any = true;
        }
    }
}

#[track_caller]
fn stream(server: &Server, path: &str) -> (Response, Vec<(String, String)>) {
    let (r, mut body) = server.open(path, &[("Accept", "text/event-stream")]);
    if r.status != 200 {
        let mut text = String::new();
        let _ = body.read_to_string(&mut text);
        check_eq(&format!("events status (body {text})"), r.status, 200);
    }
    let ct = r.header("content-type").unwrap_or_default();
    check(
        ct.starts_with("text/event-stream"),
        "events content-type",
        ct,
        "text/event-stream",
    );
    let ev = events(body, path);
    (r, ev)
}

#[track_caller]
fn check_end(ev: &[(String, String)], id: &str, what: &str) {
    let (name, data) = ev.last().cloned().unwrap_or_default();
    check_eq(
        &format!("last event of the {what} stream ({ev:?})"),
        name.as_str(),
        "end",
    );
    let end: Value = serde_json::from_str(&data)
        .unwrap_or_else(|e| panic!("end data: measured {data:?} ({e}), expected JSON"));
    check_eq(
        "end event status",
        end["status"].as_str(),
        Some("succeeded"),
    );
    check_eq("end event id", end["id"].as_str(), Some(id));
    check(
        end.get("result").is_none(),
        "result in the end event (a summary)",
        &end,
        "absent",
    );
    let ends = ev.iter().filter(|(n, _)| n == "end").count();
    check_eq(&format!("end events in the {what} stream"), ends, 1);
}

#[test]
fn events_stream_progress_then_end() {
    let dir = TempDir::new("events");
    let server = spawn_server(dir.path(), &[]);
    let id = submit_job(&server, SECOND);
    let (r, ev) = stream(&server, &format!("/v1/jobs/{id}/events"));
    check(
        r.chunked,
        "transfer-encoding of the event stream",
        r.header("transfer-encoding"),
        "chunked",
    );

    let progress: Vec<Value> = ev
        .iter()
        .filter(|(n, _)| n == "progress")
        .map(|(_, d)| {
            serde_json::from_str(d)
                .unwrap_or_else(|e| panic!("progress data: measured {d:?} ({e}), expected JSON"))
        })
        .collect();
    check(!progress.is_empty(), "progress events", &ev, "at least one");
    let mut prev = 0.0;
    for p in &progress {
        let f = p["fraction"].as_f64().unwrap_or(f64::NAN);
        check(
            (0.0..=1.0).contains(&f),
            "progress fraction",
            p,
            "in [0, 1]",
        );
        check(
            f >= prev,
            "progress fraction after the previous one",
            f,
            &format!(">= {prev}"),
        );
        prev = f;
        check_eq("progress max_cycles", p["max_cycles"].as_u64(), Some(3));
    }
    check_end(&ev, &id, "running job's");

    let j = wait_for_job(&server, &id, DEADLINE);
    check_eq(
        "job status after its stream ended",
        j["status"].as_str(),
        Some("succeeded"),
    );
    let (_, ev) = stream(&server, &format!("/v1/jobs/{id}/events"));
    check_eq(&format!("events of a finished job ({ev:?})"), ev.len(), 1);
    check_end(&ev, &id, "finished job's");
}

#[test]
fn sweep_events_stream_points_ended_then_end() {
    let _cpu = cpu_heavy();
    let dir = TempDir::new("sweep-events");
    let server = spawn_server(dir.path(), &[]);
    let sweep = format!(r#"{{"base": {SECOND}, "vary": {{"sp": [3.0, 4.0, 5.0]}}}}"#);
    let id = submit_sweep(&server, &sweep);
    let path = format!("/v1/sweeps/{id}/events");
    let (_, ev) = stream(&server, &path);
    let data: Vec<Value> = ev
        .iter()
        .map(|(_, d)| {
            serde_json::from_str(d)
                .unwrap_or_else(|e| panic!("sweep event data: measured {d:?} ({e}), expected JSON"))
        })
        .collect();
    check(ev.len() >= 2, "sweep events", &ev, "progress, then end");
    let mut prev = 0;
    for (p, (name, _)) in data.iter().zip(&ev) {
        let done = p["progress"]["done"].as_u64().unwrap_or(u64::MAX);
        check(
            done >= prev && done <= 3,
            "points ended",
            p,
            &format!("{prev} to 3"),
        );
        check_eq("total points", p["progress"]["total"].as_u64(), Some(3));
        check_eq("event's sweep id", p["id"].as_str(), Some(id.as_str()));
        let last = name == "end";
        check_eq(
            &format!("an {name} event with {done} of 3 ended"),
            done == 3,
            last,
        );
        prev = done;
    }
    check_eq("first event", ev[0].0.as_str(), "progress");
    check_eq("last event", ev[ev.len() - 1].0.as_str(), "end");
    check_eq(
        "end status",
        data[data.len() - 1]["status"].as_str(),
        Some("succeeded"),
    );

    let (_, ev) = stream(&server, &path);
    check_eq(&format!("events of a finished sweep ({ev:?})"), ev.len(), 1);
    check_eq("its one event", ev[0].0.as_str(), "end");
    let r = server.get("/v1/sweeps/swp-00000000000000000000000000000000/events");
    check_error(&r, 404, "not_found", None);
}
