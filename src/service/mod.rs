//! The HTTP service: a thin axum layer over the simulator core. It
//! validates, queues onto the rayon pool, stores and serialises; all
//! physics stays in `crate::sim`.

pub mod access;
pub mod csv;
pub mod error;
pub mod jobs;
pub mod model;
pub mod routes;
pub mod store;
pub mod sweep;

pub use access::Access;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use axum::Router;
use jobs::{Limits, Service};
use routes::AppState;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

/// What `filament serve` is given.
#[derive(Debug, Clone, PartialEq)]
pub struct ServeConfig {
    pub addr: SocketAddr,
    pub data_dir: PathBuf,
    pub workers: usize,
    pub limits: Limits,
    pub access: Access,
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig {
            addr: SocketAddr::from(([127, 0, 0, 1], 8080)),
            data_dir: PathBuf::from("filament-data"),
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            limits: Limits::default(),
            access: Access::default(),
        }
    }
}

/// The router over a running service, open to all (tests drive it
/// without a socket).
pub fn app(svc: AppState) -> Router {
    app_with(svc, &Access::default())
}

/// The router with a bearer token and CORS as `access` says.
pub fn app_with(svc: AppState, access: &Access) -> Router {
    let limit = svc.limits.max_body_bytes;
    let routes = Router::new()
        .route("/healthz", get(routes::health))
        .route("/metrics", get(routes::metrics))
        .route("/v1/jobs", post(routes::jobs_create).get(routes::jobs_list))
        .route("/v1/jobs/{id}", get(routes::jobs_get))
        .route("/v1/jobs/{id}/cancel", post(routes::jobs_cancel))
        .route("/v1/jobs/{id}/events", get(routes::jobs_events))
        .route("/v1/sweeps", post(routes::sweeps_create))
        .route("/v1/sweeps/{id}", get(routes::sweeps_get))
        .route("/v1/sweeps/{id}/cancel", post(routes::sweeps_cancel))
        .route("/v1/theory", get(routes::theory_get))
        .fallback(routes::not_found)
        .method_not_allowed_fallback(routes::method_not_allowed)
        .layer(DefaultBodyLimit::max(limit))
        .with_state(svc);
    access.wrap(routes)
}

/// Opens the store, recovers unfinished jobs and serves until Ctrl-C or
/// SIGTERM. Blocks; builds its own tokio runtime.
pub fn serve(cfg: ServeConfig) -> Result<(), String> {
    let store = store::RedbStore::open(&cfg.data_dir).map_err(|e| e.to_string())?;
    let svc =
        Service::start(Arc::new(store), cfg.workers, cfg.limits).map_err(|e| e.to_string())?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| format!("runtime: {e}"))?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(cfg.addr)
            .await
            .map_err(|e| format!("--addr {}: {e}", cfg.addr))?;
        let local = listener.local_addr().map_err(|e| e.to_string())?;
        eprintln!(
            "filament: listening on http://{local} (data in {}, {} workers)",
            cfg.data_dir.display(),
            cfg.workers
        );
        axum::serve(listener, app_with(svc, &cfg.access))
            .with_graceful_shutdown(shutdown_signal())
            .await
            .map_err(|e| e.to_string())
    })
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    eprintln!("filament: shutting down; unfinished jobs will run again on the next start");
}
