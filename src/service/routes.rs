//! HTTP handlers: parse the request, hand the work to [`Service`] on a
//! blocking thread (it touches the store), serialise the answer.

use crate::service::error::{ApiError, ErrorCode};
use crate::service::jobs::{Idempotency, Service, SweepView};
use crate::service::model::{JobRecord, JobStatus, SweepTally};
use crate::service::store::ListOrder;
use crate::service::sweep::SweepInput;
use crate::sim::model::{spec_theory, DriveInput};
use crate::sim::theory::DriveKind;
use crate::sim::{SimError, SpecInput};
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequestParts, Path, Query, State};
use axum::http::request::Parts;
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::{json, Value};
use sha2::Digest;
use std::collections::HashMap;
use std::convert::Infallible;
use std::sync::Arc;
use std::time::Duration;
use tokio_stream::wrappers::ReceiverStream;

pub type AppState = Arc<Service>;

/// Runs store-touching service code off the async workers.
async fn blocking<T: Send + 'static>(
    svc: &AppState,
    f: impl FnOnce(&AppState) -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    let svc = Arc::clone(svc);
    tokio::task::spawn_blocking(move || f(&svc))
        .await
        .map_err(|_| ApiError::new(ErrorCode::Unavailable, "internal task failed"))?
}

/// The service and the `{id}` a path names: what the handlers of one job
/// or sweep start from. A path whose id is not UTF-8 is refused as an
/// `invalid_parameter` on `id`, like any other parameter.
pub struct Named {
    svc: AppState,
    id: String,
}

impl FromRequestParts<AppState> for Named {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, svc: &AppState) -> Result<Self, ApiError> {
        let Path(id) = Path::<String>::from_request_parts(parts, svc)
            .await
            .map_err(|r| ApiError::bad_parameter("id", r.body_text()))?;
        Ok(Named {
            svc: Arc::clone(svc),
            id,
        })
    }
}

impl Named {
    /// `f` of the service and the id, off the async workers.
    async fn run<T: Send + 'static>(
        self,
        f: impl FnOnce(&Service, &str) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let id = self.id;
        blocking(&self.svc, move |s| f(s, &id)).await
    }
}

/// The body's bytes, with every failure (larger than `limit` bytes,
/// unreadable) as ApiError.
fn body_bytes(body: Result<Bytes, BytesRejection>, limit: usize) -> Result<Bytes, ApiError> {
    body.map_err(|r| {
        if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::new(
                ErrorCode::PayloadTooLarge,
                format!(
                    "the request body is larger than the service's limit of {limit} bytes \
                     (--max-body-bytes)"
                ),
            )
        } else {
            ApiError::new(ErrorCode::InvalidJson, r.body_text())
        }
    })
}

/// A JSON body, with every failure (too large, not JSON, wrong shape) as ApiError.
fn parse_json<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    crate::sim::model::parse_json(bytes).map_err(|e| ApiError::from_json(&e))
}

/// Most bytes of an `Idempotency-Key`.
const MAX_KEY_LEN: usize = 255;

/// The request's `Idempotency-Key`, if any, with the hash of its (valid
/// JSON) body: the hash of the JSON value, so that the same body sent with
/// other whitespace is the same body.
fn idempotency(headers: &HeaderMap, body: &[u8]) -> Result<Option<Idempotency>, ApiError> {
    let Some(v) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let key = v
        .to_str()
        .ok()
        .filter(|k| !k.is_empty() && k.len() <= MAX_KEY_LEN)
        .ok_or_else(|| {
            ApiError::bad_parameter(
                "Idempotency-Key",
                format!("must be 1 to {MAX_KEY_LEN} visible ASCII characters"),
            )
        })?;
    let value: Value = parse_json(body)?;
    let canonical = serde_json::to_vec(&value).map_err(|e| ApiError::encoding(&e))?;
    let digest = sha2::Sha256::digest(&canonical);
    Ok(Some(Idempotency {
        key: key.to_string(),
        body_hash: digest.iter().map(|b| format!("{b:02x}")).collect(),
    }))
}

fn created(location: String, body: Value) -> Response {
    (
        StatusCode::ACCEPTED,
        [(header::LOCATION, location)],
        Json(body),
    )
        .into_response()
}

pub async fn health() -> Json<Value> {
    Json(crate::service::telemetry::health())
}

/// Readiness: 200 while the store answers a round-trip, 503 (with
/// `Retry-After`) while it cannot or the process drains. `/healthz` stays
/// liveness: it answers while the process runs, whatever the store.
pub async fn ready(State(svc): State<AppState>) -> Result<Json<Value>, ApiError> {
    blocking(&svc, |s| s.ready()).await?;
    Ok(Json(json!({"status": "ready"})))
}

/// The HTTP contract this binary was built with, so that a client (or
/// schemathesis) can read it from the server it talks to.
pub async fn openapi() -> Response {
    (
        [(header::CONTENT_TYPE, "application/yaml")],
        include_str!("../../openapi.yaml"),
    )
        .into_response()
}

/// The service's gauges and counters, then the build and request metrics
/// of this router.
pub async fn metrics(
    State(svc): State<AppState>,
    axum::Extension(http): axum::Extension<Arc<crate::service::telemetry::HttpMetrics>>,
) -> Result<Response, ApiError> {
    let mut text = blocking(&svc, |s| s.metrics()).await?;
    text.push_str(&http.render());
    Ok(([(header::CONTENT_TYPE, "text/plain; version=0.0.4")], text).into_response())
}

pub async fn jobs_create(
    State(svc): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let bytes = body_bytes(body, svc.limits.max_body_bytes)?;
    let spec: SpecInput = parse_json(&bytes)?;
    let idem = idempotency(&headers, &bytes)?;
    let rec = blocking(&svc, move |s| s.submit(spec, idem.as_ref())).await?;
    Ok(created(format!("/v1/jobs/{}", rec.id), job_json(&rec)?))
}

fn job_json(rec: &JobRecord) -> Result<Value, ApiError> {
    to_json(rec)
}

/// A response body as a JSON value; a failure is an error, never null.
fn to_json<T: serde::Serialize>(v: &T) -> Result<Value, ApiError> {
    serde_json::to_value(v).map_err(|e| ApiError::encoding(&e))
}

pub async fn jobs_get(job: Named) -> Result<Json<Value>, ApiError> {
    Ok(Json(job_json(&job.run(Service::job).await?)?))
}

pub async fn jobs_delete(job: Named) -> Result<StatusCode, ApiError> {
    job.run(Service::delete_job).await?;
    Ok(StatusCode::NO_CONTENT)
}

pub async fn sweeps_delete(sweep: Named) -> Result<StatusCode, ApiError> {
    sweep.run(Service::delete_sweep).await?;
    Ok(StatusCode::NO_CONTENT)
}

pub async fn jobs_cancel(job: Named) -> Result<Json<Value>, ApiError> {
    Ok(Json(job_json(&job.run(Service::cancel_job).await?)?))
}

/// A list's query: `status`, `page_size` (1 to 1000, default 100) and
/// `page_token` (the last id of the previous page: `prefix` and 32 hex
/// digits, so a mistyped token is a 400 rather than a silent empty or
/// restarted page), nothing else.
struct ListQuery {
    status: Option<JobStatus>,
    page_size: usize,
    token: Option<String>,
}

fn list_query(q: &HashMap<String, String>, prefix: &str) -> Result<ListQuery, ApiError> {
    for k in q.keys() {
        if !["status", "page_size", "page_token"].contains(&k.as_str()) {
            return Err(ApiError::bad_parameter(
                k,
                format!("unknown query parameter {k}"),
            ));
        }
    }
    let status = q
        .get("status")
        .map(|s| {
            JobStatus::parse(s).ok_or_else(|| {
                ApiError::bad_parameter(
                    "status",
                    format!("must be queued, running, succeeded, failed or cancelled; got {s}"),
                )
            })
        })
        .transpose()?;
    let page_size = match q.get("page_size") {
        Some(v) => v
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=1000).contains(n))
            .ok_or_else(|| {
                ApiError::bad_parameter(
                    "page_size",
                    format!("must be an integer from 1 to 1000; got {v}"),
                )
            })?,
        None => 100,
    };
    let token = q.get("page_token").cloned();
    if let Some(t) = &token {
        let hex = t.strip_prefix(prefix).unwrap_or_default();
        if hex.len() != 32 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(ApiError::bad_parameter(
                "page_token",
                format!("not a token from a previous page's next_page_token; got {t}"),
            ));
        }
    }
    Ok(ListQuery {
        status,
        page_size,
        token,
    })
}

/// `{key: items}`, with `next_page_token` when more remain.
fn page(key: &str, items: Vec<Value>, next: Option<String>) -> Json<Value> {
    let mut body = json!({ key: items });
    if let Some(n) = next {
        body["next_page_token"] = Value::String(n);
    }
    Json(body)
}

/// Jobs oldest first, or newest first with `order=newest` (the page
/// token then continues towards the older ones).
pub async fn jobs_list(
    State(svc): State<AppState>,
    Query(mut q): Query<HashMap<String, String>>,
) -> Result<Json<Value>, ApiError> {
    let order = match q.remove("order").as_deref() {
        None | Some("oldest") => ListOrder::Oldest,
        Some("newest") => ListOrder::Newest,
        Some(other) => {
            return Err(ApiError::bad_parameter(
                "order",
                format!("must be oldest or newest; got {other}"),
            ))
        }
    };
    let l = list_query(&q, "job-")?;
    let (jobs, next) = blocking(&svc, move |s| {
        s.list_jobs(l.status, order, l.page_size, l.token.as_deref())
    })
    .await?;
    Ok(page(
        "jobs",
        jobs.iter()
            .map(JobRecord::list_entry)
            .collect::<Result<_, _>>()
            .map_err(|e| ApiError::encoding(&e))?,
        next,
    ))
}

/// Sweeps newest first, without their rows (`GET /v1/sweeps/{id}` has them).
pub async fn sweeps_list(
    State(svc): State<AppState>,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Json<Value>, ApiError> {
    let l = list_query(&q, "swp-")?;
    let (sweeps, next) = blocking(&svc, move |s| {
        s.list_sweeps(l.status, l.page_size, l.token.as_deref())
    })
    .await?;
    let items = sweeps
        .iter()
        .map(|e| {
            json!({
                "id": e.record.id,
                "status": e.status(),
                "progress": progress_json(&e.tally),
                "counts": counts_json(&e.tally),
                "created_at": e.record.created_at,
                "base": e.record.base,
                "vary": e.record.vary,
            })
        })
        .collect();
    Ok(page("sweeps", items, next))
}

/// A sweep's `progress`: points ended (cancelled ones included) of all.
fn progress_json(t: &SweepTally) -> Value {
    json!({"done": t.done, "total": t.total})
}

/// A sweep's `counts`: its points by status, so that a cancelled sweep
/// can show the points that ran apart from the cancelled ones.
fn counts_json(t: &SweepTally) -> Value {
    let ran = t.succeeded + t.failed;
    json!({
        "queued": t.queued,
        "running": t.total.saturating_sub(t.queued + t.done),
        "succeeded": t.succeeded,
        "failed": t.failed,
        "cancelled": t.done.saturating_sub(ran),
    })
}

/// What one look at a job or sweep found for its event stream: a
/// `progress` event to send and keep watching, or the final `end` event.
enum Tick {
    Progress(String),
    End(String),
}

/// A record that cannot be encoded is an error, not an empty event.
fn job_tick(rec: &JobRecord) -> Result<Tick, ApiError> {
    let encoding = |e: serde_json::Error| ApiError::encoding(&e);
    Ok(if rec.status.is_final() {
        Tick::End(rec.summary().map_err(encoding)?.to_string())
    } else {
        Tick::Progress(serde_json::to_string(&rec.progress).map_err(encoding)?)
    })
}

/// A sweep's progress as its event stream sends it: the status and the
/// counts of `GET /v1/sweeps/{id}`, without the rows.
fn sweep_tick(view: &SweepView) -> Tick {
    let status = view.status();
    let data = json!({
        "id": view.record.id,
        "status": status,
        "progress": progress_json(&view.tally()),
        "counts": counts_json(&view.tally()),
    })
    .to_string();
    if status.is_final() {
        Tick::End(data)
    } else {
        Tick::Progress(data)
    }
}

/// Server-sent events from `look` (called on a blocking thread): one
/// `progress` event per look until one says `end`, which is sent last.
/// `look` runs once before the response, so that a missing id is a 404.
async fn event_stream(
    svc: AppState,
    look: impl Fn(&AppState) -> Result<Tick, ApiError> + Clone + Send + Sync + 'static,
) -> Result<Response, ApiError> {
    let first = blocking(&svc, look.clone()).await?;
    let (tx, rx) = tokio::sync::mpsc::channel::<Result<Event, Infallible>>(16);
    // Woken by the store's change signals (NOTIFY with PostgreSQL), with
    // polling as the fallback.
    let mut changed = svc.store().signals().subscribe();
    tokio::spawn(async move {
        let mut tick = first;
        loop {
            let data = match tick {
                Tick::End(data) => {
                    let _ = tx.send(Ok(Event::default().event("end").data(data))).await;
                    return;
                }
                Tick::Progress(data) => data,
            };
            if tx
                .send(Ok(Event::default().event("progress").data(data)))
                .await
                .is_err()
            {
                return; // the client went away
            }
            let _ = tokio::time::timeout(Duration::from_millis(250), changed.changed()).await;
            match blocking(&svc, look.clone()).await {
                Ok(t) => tick = t,
                Err(_) => return,
            }
        }
    });
    Ok(Sse::new(ReceiverStream::new(rx))
        .keep_alive(KeepAlive::default())
        .into_response())
}

/// Server-sent progress events until the job ends.
pub async fn jobs_events(job: Named) -> Result<Response, ApiError> {
    let Named { svc, id } = job;
    event_stream(svc, move |s| s.job(&id).and_then(|r| job_tick(&r))).await
}

/// Server-sent progress events of a sweep (points ended of all) until
/// every point has ended: what the browser page follows.
pub async fn sweeps_events(sweep: Named) -> Result<Response, ApiError> {
    let Named { svc, id } = sweep;
    event_stream(svc, move |s| s.sweep(&id).map(|v| sweep_tick(&v))).await
}

/// Queues a sweep; with `dry_run=true`, only says (200) whether it would
/// be accepted, and if not the error a submission would get, so that a
/// form can check its fields without a failed request.
pub async fn sweeps_create(
    State(svc): State<AppState>,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let dry_run = match q.get("dry_run").map(String::as_str) {
        None | Some("false") => false,
        Some("true") => true,
        Some(other) => {
            return Err(ApiError::bad_parameter(
                "dry_run",
                format!("must be true or false; got {other}"),
            ))
        }
    };
    let bytes = body_bytes(body, svc.limits.max_body_bytes)?;
    if dry_run {
        let checked = match parse_json::<SweepInput>(&bytes) {
            Ok(input) => blocking(&svc, move |s| s.check_sweep(&input)).await,
            Err(e) => Err(e),
        };
        return Ok(Json(match checked {
            Ok(points) => json!({"valid": true, "points": points.len()}),
            Err(e) => json!({"valid": false, "error": e.body()}),
        })
        .into_response());
    }
    let input: SweepInput = parse_json(&bytes)?;
    let idem = idempotency(&headers, &bytes)?;
    let view = blocking(&svc, move |s| s.submit_sweep(input, idem.as_ref())).await?;
    Ok(created(
        format!("/v1/sweeps/{}", view.record.id),
        sweep_json(&view)?,
    ))
}

fn wants_csv(q: &HashMap<String, String>, headers: &HeaderMap) -> Result<bool, ApiError> {
    match q.get("format").map(String::as_str) {
        Some("csv") => Ok(true),
        Some("json") => Ok(false),
        Some(other) => Err(ApiError::bad_parameter(
            "format",
            format!("must be json or csv; got {other}"),
        )),
        None => Ok(headers
            .get(header::ACCEPT)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|a| a.contains("text/csv"))),
    }
}

pub async fn sweeps_get(
    sweep: Named,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let csv = wants_csv(&q, &headers)?;
    let view = sweep.run(Service::sweep).await?;
    if csv {
        Ok((
            [(header::CONTENT_TYPE, "text/csv; charset=utf-8")],
            crate::service::csv::sweep_csv(&view)?,
        )
            .into_response())
    } else {
        Ok(Json(sweep_json(&view)?).into_response())
    }
}

fn svg(body: String) -> Response {
    ([(header::CONTENT_TYPE, "image/svg+xml")], body).into_response()
}

/// The job's stroboscopic snapshots as SVG (the job must ask for `outputs.waveform`).
pub async fn jobs_waveform(job: Named) -> Result<Response, ApiError> {
    let rec = job.run(Service::job).await?;
    Ok(svg(crate::service::plots::waveform_svg(&rec)?))
}

/// A sweep's velocity or efficiency as SVG, the linear theory drawn over a sweep in Sp.
pub async fn sweeps_plot(
    sweep: Named,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Response, ApiError> {
    if let Some(k) = q.keys().find(|k| k.as_str() != "y") {
        return Err(ApiError::bad_parameter(
            k,
            format!("unknown query parameter {k}"),
        ));
    }
    let y = q.get("y").cloned().unwrap_or_else(|| "velocity".into());
    let view = sweep.run(Service::sweep).await?;
    Ok(svg(crate::service::plots::sweep_svg(&view, &y)?))
}

pub async fn sweeps_cancel(sweep: Named) -> Result<Json<Value>, ApiError> {
    Ok(Json(sweep_json(&sweep.run(Service::cancel_sweep).await?)?))
}

fn sweep_json(view: &SweepView) -> Result<Value, ApiError> {
    let rows = to_json(&crate::service::csv::sweep_rows(view))?;
    Ok(json!({
        "id": view.record.id,
        "status": view.status(),
        "progress": progress_json(&view.tally()),
        "counts": counts_json(&view.tally()),
        "created_at": view.record.created_at,
        "base": view.record.base,
        "vary": view.record.vary,
        "rows": rows,
    }))
}

fn number(q: &HashMap<String, String>, name: &str) -> Result<Option<f64>, ApiError> {
    q.get(name)
        .map(|v| {
            v.parse::<f64>()
                .map_err(|_| ApiError::bad_parameter(name, format!("must be a number; got {v}")))
        })
        .transpose()
}

pub async fn theory_get(Query(q): Query<HashMap<String, String>>) -> Result<Json<Value>, ApiError> {
    for k in q.keys() {
        let known = [
            "drive",
            "sp",
            "amplitude",
            "max_angle_deg",
            "drag_ratio",
            "model",
            "radius",
        ];
        if !known.contains(&k.as_str()) {
            return Err(ApiError::bad_parameter(
                k,
                format!("unknown query parameter {k}"),
            ));
        }
    }
    theory_is_local(&q)?;
    let kind = match q.get("drive").map(String::as_str) {
        Some("heave") => DriveKind::Heave,
        Some("torque") => DriveKind::Torque,
        Some(other) => {
            return Err(ApiError::bad_parameter(
                "drive",
                format!("must be heave or torque; got {other}"),
            ))
        }
        None => {
            return Err(ApiError::bad_parameter(
                "drive",
                "is required (heave or torque)",
            ))
        }
    };
    let sp = number(&q, "sp")?.ok_or_else(|| ApiError::bad_parameter("sp", "is required"))?;
    let drive = match (kind, number(&q, "amplitude")?, number(&q, "max_angle_deg")?) {
        (_, Some(_), Some(_)) => {
            return Err(ApiError::bad_parameter(
                "amplitude",
                "give amplitude or max_angle_deg, not both",
            ))
        }
        (DriveKind::Heave, None, Some(_)) => {
            return Err(ApiError::bad_parameter(
                "max_angle_deg",
                "only for drive=torque",
            ))
        }
        (_, None, None) => return Err(ApiError::bad_parameter("amplitude", "is required")),
        (DriveKind::Heave, Some(amplitude), None) => DriveInput::Heave { amplitude },
        (DriveKind::Torque, amplitude, max_angle_deg) => DriveInput::Torque {
            amplitude,
            max_angle_deg,
        },
    };
    let t = spec_theory(&drive, sp, number(&q, "drag_ratio")?).map_err(theory_error)?;
    Ok(Json(to_json(&t)?))
}

/// The linear theory is local drag's only: `model=rpy` (or a `radius`)
/// is refused, naming the local counterpart when the radius is given.
fn theory_is_local(q: &HashMap<String, String>) -> Result<(), ApiError> {
    let radius = number(q, "radius")?;
    match q.get("model").map(String::as_str) {
        None | Some("local") if radius.is_none() => Ok(()),
        None | Some("local" | "rpy") => {
            let counterpart =
                match radius.filter(|a| *a > 0.0 && *a <= crate::sim::model::MAX_RPY_RADIUS) {
                    Some(a) => format!(
                        "; the local counterpart of radius {a} has drag_ratio {:.4}",
                        crate::sim::drag::rpy::local_drag_ratio(a)
                    ),
                    None => String::new(),
                };
            Err(ApiError::new(
                ErrorCode::InvalidField,
                format!(
                    "the linear theory is local drag's only (resistive force theory); submit \
                     the RPY model as a job with \"hydrodynamics\": {{\"model\": \"rpy\", \
                     \"radius\": A}}{counterpart}"
                ),
            )
            .with_field("model"))
        }
        Some(other) => Err(ApiError::bad_parameter(
            "model",
            format!("must be local or rpy; got {other}"),
        )),
    }
}

/// A theory input out of range (the job spec's rules) or one the theory
/// cannot solve, as 422 naming the parameter once.
fn theory_error(e: SimError) -> ApiError {
    use crate::sim::theory::TheoryError;
    match e {
        SimError::Spec(s) => ApiError::from(s),
        SimError::Theory(t) => {
            let field = match &t {
                TheoryError::Invalid { field, .. } => *field,
                TheoryError::Singular { .. } => "sp",
            };
            ApiError::new(ErrorCode::InvalidField, t.message()).with_field(field)
        }
        other => ApiError::new(ErrorCode::InvalidField, other.to_string()),
    }
}

pub async fn not_found() -> ApiError {
    ApiError::new(ErrorCode::NotFound, "no such route")
}

pub async fn method_not_allowed() -> ApiError {
    ApiError::new(
        ErrorCode::MethodNotAllowed,
        "method not allowed on this route",
    )
}
