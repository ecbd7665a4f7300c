//! The HTTP contract: every route the router serves (read from
//! `src/service/mod.rs`) is described in `openapi.yaml`, every operation
//! there is served, and the responses of a scenario that exercises every
//! operation validate against the schemas `openapi.yaml` gives for their
//! status. The router is driven in-process, without a socket.

use axum::body::Body;
use axum::http::{Request, StatusCode};
use filament::service::jobs::{Limits, Service};
use filament::service::store::RedbStore;
use filament::service::Access;
use serde_json::{json, Value};
use std::sync::Arc;
use tower::ServiceExt;

fn spec_doc() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
        .expect("openapi.yaml is readable");
    serde_norway::from_str(&text).expect("openapi.yaml parses")
}

/// (METHOD, path) pairs the router is built with, read from its source:
/// each `.route(..)` call's arguments, however rustfmt wraps them.
fn served_routes() -> Vec<(String, String)> {
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/service/mod.rs"))
        .expect("router source");
    let mut out = Vec::new();
    for rest in src.split(".route(").skip(1) {
        let args = balanced(rest);
        let path = args.split('"').nth(1).expect("quoted path").to_string();
        for m in ["get", "post", "put", "delete", "patch"] {
            if args.contains(&format!("{m}(routes::")) {
                out.push((m.to_uppercase(), path.clone()));
            }
        }
    }
    out
}

/// The text up to the parenthesis that closes the one opened just before it.
fn balanced(text: &str) -> &str {
    let mut depth = 0usize;
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' if depth == 0 => return &text[..i],
            ')' => depth -= 1,
            _ => {}
        }
    }
    panic!("unclosed .route( call in the router source")
}

fn documented_routes(doc: &Value) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (path, item) in doc["paths"].as_object().expect("paths") {
        for m in ["get", "post", "put", "delete", "patch"] {
            if item.get(m).is_some() {
                out.push((m.to_uppercase(), path.clone()));
            }
        }
    }
    out
}

/// The browser page's routes (`src/service/page/mod.rs`): HTML, a script
/// and a stylesheet for people, not API operations, so they are left out
/// of `openapi.yaml` (and out of schemathesis, which would fuzz nothing
/// there: they take no input and hold no data).
fn page_routes() -> Vec<String> {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/src/service/page/mod.rs"
    ))
    .expect("page router source");
    src.lines()
        .map(str::trim)
        .filter(|l| l.starts_with(".route(\""))
        .map(|l| l.split('"').nth(1).expect("quoted path").to_string())
        .collect()
}

#[tokio::test]
async fn page_routes_are_html_outside_the_api_and_need_no_token() {
    let doc = spec_doc();
    let routes = page_routes();
    assert!(routes.len() >= 5, "page routes: {routes:?}");
    let access = Access {
        token: Some("tok".into()),
        cors_origins: Vec::new(),
    };
    let h = Harness::with(Limits::default(), &access);
    for route in &routes {
        assert!(
            !route.starts_with("/v1/"),
            "{route}: a page route under /v1"
        );
        assert!(
            doc["paths"].get(route).is_none(),
            "{route}: a page route in openapi.yaml"
        );
        let uri = route.replace("{id}", "x-1");
        let req = Request::builder()
            .uri(&uri)
            .body(Body::empty())
            .expect("request");
        let resp = h.app.clone().oneshot(req).await.expect("infallible");
        let ctype = resp
            .headers()
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or_default()
            .to_string();
        assert_eq!(resp.status(), StatusCode::OK, "GET {uri} without the token");
        assert!(
            ["text/html", "text/javascript", "text/css"]
                .iter()
                .any(|t| ctype.starts_with(t)),
            "GET {uri}: {ctype}"
        );
    }
    // Beside the page's paths, the API still wants the token.
    for uri in ["/v1/sweeps", "/jobs/a/b", "/assets/other.js"] {
        let req = Request::builder()
            .uri(uri)
            .body(Body::empty())
            .expect("request");
        let resp = h.app.clone().oneshot(req).await.expect("infallible");
        assert_eq!(resp.status(), StatusCode::UNAUTHORIZED, "GET {uri}");
    }
}

#[test]
fn every_served_route_is_documented_and_every_documented_route_is_served() {
    let doc = spec_doc();
    let served = served_routes();
    let documented = documented_routes(&doc);
    assert!(
        served.len() >= 11,
        "found only {} routes in the router source",
        served.len()
    );
    for r in &served {
        assert!(
            documented.contains(r),
            "{r:?} is served but not in openapi.yaml"
        );
    }
    for r in &documented {
        assert!(
            served.contains(r),
            "{r:?} is in openapi.yaml but not served"
        );
    }
}

/// Follows a local `$ref` ("#/a/b/c").
fn resolve<'a>(doc: &'a Value, v: &'a Value) -> &'a Value {
    match v.get("$ref").and_then(Value::as_str) {
        Some(r) => {
            let target = r
                .trim_start_matches("#/")
                .split('/')
                .fold(doc, |node, key| &node[key]);
            assert!(!target.is_null(), "unresolved $ref {r}");
            resolve(doc, target)
        }
        None => v,
    }
}

/// A small validator for the OpenAPI 3.0 schema subset the contract uses.
fn validate(doc: &Value, schema: &Value, v: &Value, path: &str, errs: &mut Vec<String>) {
    let s = resolve(doc, schema);
    if v.is_null() {
        if s.get("nullable") != Some(&Value::Bool(true)) {
            errs.push(format!("{path}: null where the schema allows none"));
        }
        return;
    }
    for key in ["allOf"] {
        if let Some(list) = s.get(key).and_then(Value::as_array) {
            for sub in list {
                validate(doc, sub, v, path, errs);
            }
        }
    }
    for key in ["oneOf", "anyOf"] {
        if let Some(list) = s.get(key).and_then(Value::as_array) {
            let ok = list
                .iter()
                .filter(|sub| {
                    let mut e = Vec::new();
                    validate(doc, sub, v, path, &mut e);
                    e.is_empty()
                })
                .count();
            if ok == 0 || (key == "oneOf" && ok > 1) {
                errs.push(format!("{path}: {ok} branches of {key} match {v}"));
            }
        }
    }
    if let Some(e) = s.get("enum").and_then(Value::as_array) {
        if !e.contains(v) {
            errs.push(format!("{path}: {v} not in enum {e:?}"));
        }
    }
    match s.get("type").and_then(Value::as_str) {
        Some("object") => check_object(doc, s, v, path, errs),
        Some("array") => match v.as_array() {
            Some(items) => {
                if let Some(item) = s.get("items") {
                    for (i, x) in items.iter().enumerate() {
                        validate(doc, item, x, &format!("{path}[{i}]"), errs);
                    }
                }
            }
            None => errs.push(format!("{path}: expected an array, got {v}")),
        },
        Some("string") if !v.is_string() => {
            errs.push(format!("{path}: expected a string, got {v}"))
        }
        Some("boolean") if !v.is_boolean() => {
            errs.push(format!("{path}: expected a boolean, got {v}"))
        }
        Some("integer") if !(v.is_i64() || v.is_u64()) => {
            errs.push(format!("{path}: expected an integer, got {v}"))
        }
        Some("number") | Some("integer") => check_number(s, v, path, errs),
        // An untyped schema with object keywords (e.g. a `required`-only
        // branch of a oneOf) constrains objects only.
        None if v.is_object() && (s.get("required").is_some() || s.get("properties").is_some()) => {
            check_object(doc, s, v, path, errs)
        }
        _ => {}
    }
}

fn check_number(s: &Value, v: &Value, path: &str, errs: &mut Vec<String>) {
    let Some(x) = v.as_f64() else {
        errs.push(format!("{path}: expected a number, got {v}"));
        return;
    };
    let excl = |k: &str| s.get(k) == Some(&Value::Bool(true));
    if let Some(m) = s.get("minimum").and_then(Value::as_f64) {
        if x < m || (excl("exclusiveMinimum") && x <= m) {
            errs.push(format!("{path}: {x} below minimum {m}"));
        }
    }
    if let Some(m) = s.get("maximum").and_then(Value::as_f64) {
        if x > m || (excl("exclusiveMaximum") && x >= m) {
            errs.push(format!("{path}: {x} above maximum {m}"));
        }
    }
}

fn check_object(doc: &Value, s: &Value, v: &Value, path: &str, errs: &mut Vec<String>) {
    let Some(obj) = v.as_object() else {
        errs.push(format!("{path}: expected an object, got {v}"));
        return;
    };
    let props = s.get("properties").and_then(Value::as_object);
    for r in s
        .get("required")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        let key = r.as_str().unwrap_or_default();
        if !obj.contains_key(key) {
            errs.push(format!("{path}: missing required {key}"));
        }
    }
    for (k, x) in obj {
        match props.and_then(|p| p.get(k)) {
            Some(sub) => validate(doc, sub, x, &format!("{path}.{k}"), errs),
            None => match s.get("additionalProperties") {
                Some(Value::Bool(false)) => errs.push(format!("{path}: unexpected property {k}")),
                Some(sub @ Value::Object(_)) => validate(doc, sub, x, &format!("{path}.{k}"), errs),
                _ => {}
            },
        }
    }
}

/// The schema of a JSON response, by route template, method and status.
fn response_schema<'a>(
    doc: &'a Value,
    route: &str,
    method: &str,
    status: u16,
) -> Option<&'a Value> {
    let op = &doc["paths"][route][method];
    assert!(!op.is_null(), "{method} {route} missing from openapi.yaml");
    let responses = &op["responses"];
    let resp = responses
        .get(status.to_string())
        .or_else(|| responses.get(format!("{}XX", status / 100)))
        .or_else(|| responses.get("default"))
        .unwrap_or_else(|| panic!("{method} {route}: status {status} not documented"));
    let resp = resolve(doc, resp);
    resp.get("content")
        .and_then(|c| c.get("application/json"))
        .and_then(|m| m.get("schema"))
}

struct Harness {
    app: axum::Router,
    svc: Arc<Service>,
    doc: Value,
    checked: Vec<String>,
    _dir: TempDir,
}

struct TempDir(std::path::PathBuf);
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

impl Harness {
    fn new() -> Self {
        Harness::with(Limits::default(), &Access::default())
    }

    fn with(limits: Limits, access: &Access) -> Self {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("filament-openapi-{}-{k}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let store = RedbStore::open(&dir).expect("store");
        let svc = Service::start(Arc::new(store), 2, limits).expect("service");
        Harness {
            app: filament::service::app_with(Arc::clone(&svc), access),
            svc,
            doc: spec_doc(),
            checked: Vec::new(),
            _dir: TempDir(dir),
        }
    }

    /// Sends a request and validates the JSON answer against the contract.
    async fn call(
        &mut self,
        method: &str,
        uri: &str,
        route: &str,
        body: Option<Value>,
    ) -> (u16, Value, String) {
        self.call_with(method, uri, route, body, &[]).await
    }

    /// [`Harness::call`] with extra request headers.
    async fn call_with(
        &mut self,
        method: &str,
        uri: &str,
        route: &str,
        body: Option<Value>,
        headers: &[(&str, &str)],
    ) -> (u16, Value, String) {
        let mut req = Request::builder().method(method).uri(uri);
        for (k, v) in headers {
            req = req.header(*k, *v);
        }
        let req = req
            .body(body.map_or(Body::empty(), |b| Body::from(b.to_string())))
            .expect("request");
        let resp = self.app.clone().oneshot(req).await.expect("infallible");
        let status = resp.status().as_u16();
        let ctype = resp
            .headers()
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or_default()
            .to_string();
        let bytes = axum::body::to_bytes(resp.into_body(), 1 << 26)
            .await
            .expect("body");
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let m = method.to_lowercase();
        let schema = response_schema(&self.doc, route, &m, status).cloned();
        let value = if ctype.starts_with("application/json") {
            let v: Value = serde_json::from_str(&text).expect("JSON body");
            let schema = schema.unwrap_or_else(|| {
                panic!("{method} {route} {status}: JSON answer but no JSON schema documented")
            });
            let mut errs = Vec::new();
            validate(&self.doc, &schema, &v, "$", &mut errs);
            assert!(
                errs.is_empty(),
                "{method} {uri} -> {status} does not match openapi.yaml:\n{}\nbody: {text}",
                errs.join("\n")
            );
            v
        } else {
            Value::Null
        };
        self.checked.push(format!("{method} {route} {status}"));
        (status, value, text)
    }

    async fn wait_job(&mut self, id: &str) -> Value {
        for _ in 0..600 {
            let (_, v, _) = self
                .call("GET", &format!("/v1/jobs/{id}"), "/v1/jobs/{id}", None)
                .await;
            if ["succeeded", "failed", "cancelled"]
                .contains(&v["status"].as_str().unwrap_or_default())
            {
                return v;
            }
            tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        }
        panic!("job {id} did not finish in 30 s");
    }
}

/// A job that runs until it is cancelled.
fn long_spec() -> Value {
    json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 200,
           "steps_per_cycle": 2000, "cycles": 100000, "tolerance": 1e-12})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn responses_of_every_operation_match_the_contract() {
    let mut h = Harness::new();
    let spec = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30,
                      "steps_per_cycle": 100, "cycles": 10,
                      "outputs": {"waveform": {"snapshots": 4}, "time_series": {"samples_per_cycle": 5}}});
    let (s, job, _) = h
        .call("POST", "/v1/jobs", "/v1/jobs", Some(spec.clone()))
        .await;
    assert_eq!(s, 202);
    let id = job["id"].as_str().expect("id").to_string();
    let done = h.wait_job(&id).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    h.call(
        "GET",
        "/v1/jobs?status=succeeded&page_size=1",
        "/v1/jobs",
        None,
    )
    .await;
    let (s, _, _) = h
        .call(
            "POST",
            &format!("/v1/jobs/{id}/cancel"),
            "/v1/jobs/{id}/cancel",
            None,
        )
        .await;
    assert_eq!(s, 409);
    let (s, _, text) = h
        .call(
            "GET",
            &format!("/v1/jobs/{id}/events"),
            "/v1/jobs/{id}/events",
            None,
        )
        .await;
    assert!(s == 200 && text.contains("event: end"), "{s}: {text}");
    let (s, _, svg) = h
        .call(
            "GET",
            &format!("/v1/jobs/{id}/waveform.svg"),
            "/v1/jobs/{id}/waveform.svg",
            None,
        )
        .await;
    assert!(s == 200 && svg.ends_with("</svg>\n"), "{s}: {svg}");
    assert_eq!(
        svg.matches("class=\"series\"").count(),
        4,
        "four snapshots: {svg}"
    );
    let (s, _, _) = h
        .call("GET", "/v1/jobs/job-nope", "/v1/jobs/{id}", None)
        .await;
    assert_eq!(s, 404);
    // A long job, cancelled while it runs.
    let (_, lj, _) = h
        .call("POST", "/v1/jobs", "/v1/jobs", Some(long_spec()))
        .await;
    let lid = lj["id"].as_str().expect("id").to_string();
    let (s, _, _) = h
        .call(
            "POST",
            &format!("/v1/jobs/{lid}/cancel"),
            "/v1/jobs/{id}/cancel",
            None,
        )
        .await;
    assert_eq!(s, 200);
    assert_eq!(h.wait_job(&lid).await["status"], "cancelled");
    let sweep = json!({"base": {"drive": {"kind": "torque", "max_angle_deg": 30.0}, "sp": 3.0, "beads": 20, "steps_per_cycle": 60},
                       "vary": {"sp": [2.0, 3.0]}});
    let (s, sw, _) = h
        .call("POST", "/v1/sweeps", "/v1/sweeps", Some(sweep))
        .await;
    assert_eq!(s, 202);
    let sid = sw["id"].as_str().expect("id").to_string();
    for _ in 0..600 {
        let (_, v, _) = h
            .call("GET", &format!("/v1/sweeps/{sid}"), "/v1/sweeps/{id}", None)
            .await;
        if v["status"] == "succeeded" {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    let (s, _, text) = h
        .call(
            "GET",
            &format!("/v1/sweeps/{sid}/events"),
            "/v1/sweeps/{id}/events",
            None,
        )
        .await;
    assert!(s == 200 && text.starts_with("event: end\n"), "{s}: {text}");
    let data = text
        .lines()
        .find_map(|l| l.strip_prefix("data: "))
        .expect("the end event's data");
    let end: Value = serde_json::from_str(data).expect("JSON data");
    let mut errs = Vec::new();
    let schema = json!({"$ref": "#/components/schemas/SweepProgress"});
    validate(&h.doc, &schema, &end, "$", &mut errs);
    assert!(errs.is_empty(), "sweep end event {end}: {errs:?}");
    assert_eq!(end["progress"], json!({"done": 2, "total": 2}), "{end}");
    let (s, _, csv) = h
        .call(
            "GET",
            &format!("/v1/sweeps/{sid}?format=csv"),
            "/v1/sweeps/{id}",
            None,
        )
        .await;
    assert!(s == 200 && csv.lines().count() == 3, "{csv}");
    let (s, _, svg) = h
        .call(
            "GET",
            &format!("/v1/sweeps/{sid}/plot.svg?y=efficiency"),
            "/v1/sweeps/{id}/plot.svg",
            None,
        )
        .await;
    assert!(
        s == 200 && svg.starts_with("<svg") && svg.contains("linear theory"),
        "{s}: {svg}"
    );
    assert_eq!(
        filament::plot::points_of(&svg, "simulation"),
        Some(2),
        "{svg}"
    );
    let (s, _, _) = h
        .call(
            "GET",
            &format!("/v1/sweeps/{sid}/plot.svg?y=power"),
            "/v1/sweeps/{id}/plot.svg",
            None,
        )
        .await;
    assert_eq!(s, 400);
    let (s, _, _) = h
        .call(
            "POST",
            &format!("/v1/sweeps/{sid}/cancel"),
            "/v1/sweeps/{id}/cancel",
            None,
        )
        .await;
    assert_eq!(s, 409);
    let (s, _, _) = h
        .call(
            "GET",
            "/v1/theory?drive=heave&sp=4&amplitude=0.01",
            "/v1/theory",
            None,
        )
        .await;
    assert_eq!(s, 200);
    let (s, _, _) = h
        .call(
            "GET",
            "/v1/theory?drive=torque&sp=4&max_angle_deg=60",
            "/v1/theory",
            None,
        )
        .await;
    assert_eq!(s, 200);
    let (s, _, _) = h
        .call("GET", "/v1/theory?drive=heave", "/v1/theory", None)
        .await;
    assert_eq!(s, 400);
    let (s, _, _) = h
        .call(
            "GET",
            "/v1/theory?drive=heave&sp=-1&amplitude=0.1",
            "/v1/theory",
            None,
        )
        .await;
    assert_eq!(s, 422);
    // Rejections.
    let (s, _, _) = h
        .call(
            "POST",
            "/v1/jobs",
            "/v1/jobs",
            Some(json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "color": 1})),
        )
        .await;
    assert_eq!(s, 422);
    let (s, _, _) = h
        .call(
            "POST",
            "/v1/sweeps",
            "/v1/sweeps",
            Some(json!({"base": spec, "vary": {"sp": [1.0, -2.0]}})),
        )
        .await;
    assert_eq!(s, 422);
    let (s, _, _) = h
        .call("GET", "/v1/jobs?page_size=0", "/v1/jobs", None)
        .await;
    assert_eq!(s, 400);
    let (s, _, _) = h.call("GET", "/healthz", "/healthz", None).await;
    assert_eq!(s, 200);
    let (s, v, _) = h.call("GET", "/readyz", "/readyz", None).await;
    assert_eq!((s, v["status"].as_str()), (200, Some("ready")), "{v}");
    let (s, v, _) = h
        .call("GET", "/v1/sweeps?page_size=1", "/v1/sweeps", None)
        .await;
    assert!(
        s == 200 && v["sweeps"].as_array().is_some_and(|a| a.len() == 1),
        "{v}"
    );
    let (s, _, _) = h
        .call("GET", "/v1/sweeps?status=done", "/v1/sweeps", None)
        .await;
    assert_eq!(s, 400);
    let (s, _, yaml) = h.call("GET", "/openapi.yaml", "/openapi.yaml", None).await;
    assert!(
        s == 200 && serde_norway::from_str::<Value>(&yaml).ok() == Some(h.doc.clone()),
        "GET /openapi.yaml -> {s}: not the contract"
    );
    let (s, _, m) = h.call("GET", "/metrics", "/metrics", None).await;
    assert!(
        s == 200 && m.contains("filament_jobs{status=\"succeeded\"} 3"),
        "{m}"
    );
    // A keyed retry, its mismatch and a bad key (no job is created: the
    // 202 answers with the first job, which is `id`'s kind of small job).
    let mut keyed = Vec::new();
    for body in [
        spec.clone(),
        spec.clone(),
        json!({"drive": {"kind": "heave", "amplitude": 0.2}, "sp": 4.0}),
    ] {
        let (s, v, _) = h
            .call_with(
                "POST",
                "/v1/jobs",
                "/v1/jobs",
                Some(body),
                &[("Idempotency-Key", "k1")],
            )
            .await;
        keyed.push((s, v["id"].clone()));
    }
    assert_eq!(keyed[0].0, 202);
    assert_eq!(keyed[1], keyed[0], "the same key and body");
    assert_eq!(keyed[2].0, 422, "another body");
    let long_key = "k".repeat(300);
    let (s, _, _) = h
        .call_with(
            "POST",
            "/v1/sweeps",
            "/v1/sweeps",
            Some(json!({})),
            &[("Idempotency-Key", &long_key)],
        )
        .await;
    assert_eq!(s, 422, "the body is checked first");
    let kid = keyed[0].1.as_str().expect("id").to_string();
    h.wait_job(&kid).await;
    let (s, _, _) = h
        .call("DELETE", &format!("/v1/jobs/{kid}"), "/v1/jobs/{id}", None)
        .await;
    assert_eq!(s, 204);
    // Deletes last: the metrics above count what they remove.
    let point = sw["rows"][0]["job_id"].as_str().expect("point").to_string();
    let (s, _, _) = h
        .call(
            "DELETE",
            &format!("/v1/jobs/{point}"),
            "/v1/jobs/{id}",
            None,
        )
        .await;
    assert_eq!(s, 409, "a sweep's point");
    let (_, lj, _) = h
        .call("POST", "/v1/jobs", "/v1/jobs", Some(long_spec()))
        .await;
    let lid = lj["id"].as_str().expect("id").to_string();
    let (s, _, _) = h
        .call("DELETE", &format!("/v1/jobs/{lid}"), "/v1/jobs/{id}", None)
        .await;
    assert_eq!(s, 409, "a queued or running job");
    h.call(
        "POST",
        &format!("/v1/jobs/{lid}/cancel"),
        "/v1/jobs/{id}/cancel",
        None,
    )
    .await;
    for (uri, route) in [
        (format!("/v1/jobs/{id}"), "/v1/jobs/{id}"),
        (format!("/v1/sweeps/{sid}"), "/v1/sweeps/{id}"),
    ] {
        let (s, _, body) = h.call("DELETE", &uri, route, None).await;
        assert!(s == 204 && body.is_empty(), "DELETE {uri}: {s} {body}");
        let (s, _, _) = h.call("DELETE", &uri, route, None).await;
        assert_eq!(s, 404, "DELETE {uri} again");
    }
    eprintln!("{} responses checked against openapi.yaml", h.checked.len());
    assert!(h.checked.len() >= 20);
}

#[tokio::test]
async fn malformed_bodies_and_unknown_routes_answer_json() {
    let mut h = Harness::new();
    let req = Request::builder()
        .method("POST")
        .uri("/v1/jobs")
        .body(Body::from("{nope"))
        .expect("request");
    let resp = h.app.clone().oneshot(req).await.expect("infallible");
    assert_eq!(resp.status(), StatusCode::BAD_REQUEST);
    for (method, uri) in [("GET", "/nope"), ("DELETE", "/v1/jobs")] {
        let req = Request::builder()
            .method(method)
            .uri(uri)
            .body(Body::empty())
            .expect("request");
        let resp = h.app.clone().oneshot(req).await.expect("infallible");
        let status = resp.status();
        let bytes = axum::body::to_bytes(resp.into_body(), 1 << 20)
            .await
            .expect("body");
        let v: Value = serde_json::from_slice(&bytes).expect("JSON error body");
        assert!(
            v["error"]["code"].is_string() && v["error"]["message"].is_string(),
            "{method} {uri} -> {status}: {v}"
        );
    }
    let (s, _, _) = h.call("GET", "/healthz", "/healthz", None).await;
    assert_eq!(s, 200);
}

/// Every example in `api/` is accepted and runs to success: the examples
/// and the contract stay honest together.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_example_in_api_succeeds() {
    let mut h = Harness::new();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/api");
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .expect("api/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    names.sort();
    assert!(
        names.len() >= 5,
        "expected the api/ examples, found {names:?}"
    );
    for path in names {
        let body: Value = serde_json::from_str(&std::fs::read_to_string(&path).expect("read"))
            .expect("example is JSON");
        let name = path.display().to_string();
        if body.get("base").is_some() {
            let (s, v, text) = h.call("POST", "/v1/sweeps", "/v1/sweeps", Some(body)).await;
            assert_eq!(s, 202, "{name}: {text}");
            let id = v["id"].as_str().expect("id").to_string();
            let mut last = Value::Null;
            for _ in 0..1200 {
                let (_, v, _) = h
                    .call("GET", &format!("/v1/sweeps/{id}"), "/v1/sweeps/{id}", None)
                    .await;
                last = v;
                if last["progress"]["done"] == last["progress"]["total"] {
                    break;
                }
                tokio::time::sleep(std::time::Duration::from_millis(50)).await;
            }
            assert_eq!(last["status"], "succeeded", "{name}: {last}");
        } else {
            let (s, v, text) = h.call("POST", "/v1/jobs", "/v1/jobs", Some(body)).await;
            assert_eq!(s, 202, "{name}: {text}");
            let id = v["id"].as_str().expect("id").to_string();
            let done = h.wait_job(&id).await;
            assert_eq!(done["status"], "succeeded", "{name}: {done}");
        }
    }
}

/// The answers the hardening adds (401 without the token, 422 `too_costly`
/// for a job and a sweep, 503 while draining) match the contract too.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn access_and_limit_answers_match_the_contract() {
    let limits = Limits {
        max_cost: 1e6,
        ..Limits::default()
    };
    let access = Access {
        token: Some("tok".into()),
        cors_origins: Vec::new(),
    };
    let mut h = Harness::with(limits, &access);
    let auth = [("authorization", "Bearer tok")];
    for (method, route) in [
        ("GET", "/v1/jobs"),
        ("GET", "/metrics"),
        ("GET", "/v1/theory"),
        ("POST", "/v1/jobs"),
        ("POST", "/v1/sweeps"),
    ] {
        let (s, v, _) = h.call(method, route, route, None).await;
        assert_eq!(
            (s, v["error"]["code"].as_str()),
            (401, Some("unauthorized"))
        );
    }
    let (s, _, _) = h.call("GET", "/healthz", "/healthz", None).await;
    assert_eq!(s, 200);
    let (s, _, _) = h.call("GET", "/readyz", "/readyz", None).await;
    assert_eq!(s, 200, "/readyz needs no token");
    let costly = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 100,
                        "steps_per_cycle": 100, "cycles": 101});
    let (s, v, _) = h
        .call_with("POST", "/v1/jobs", "/v1/jobs", Some(costly.clone()), &auth)
        .await;
    assert_eq!(
        (s, v["error"]["code"].as_str()),
        (422, Some("too_costly")),
        "{v}"
    );
    let (s, v, _) = h
        .call_with(
            "POST",
            "/v1/sweeps",
            "/v1/sweeps",
            Some(json!({"base": costly, "vary": {"sp": [2.0, 3.0]}})),
            &auth,
        )
        .await;
    assert_eq!(
        (s, v["error"]["code"].as_str()),
        (422, Some("too_costly")),
        "{v}"
    );
    h.svc.begin_drain();
    let small = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30,
                       "steps_per_cycle": 100, "cycles": 10});
    let (s, v, _) = h
        .call_with("POST", "/v1/jobs", "/v1/jobs", Some(small), &auth)
        .await;
    assert_eq!(
        (s, v["error"]["code"].as_str()),
        (503, Some("unavailable")),
        "{v}"
    );
    assert_eq!(h.checked.len(), 10);
}
