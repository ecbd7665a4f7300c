//! The HTTP service: a thin axum layer over the simulator core. It
//! validates, queues through the store, and serialises; workers
//! ([`worker`]) claim jobs from the store and run them on the rayon pool;
//! all physics stays in `crate::sim`.

pub mod access;
pub mod csv;
pub mod error;
pub mod jobs;
pub mod model;
pub mod page;
pub mod plots;
pub mod routes;
pub mod store;
pub mod sweep;
pub mod telemetry;
pub mod worker;

pub use access::Access;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use axum::Extension;
use axum::Router;
use jobs::{Limits, Service};
use routes::AppState;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use store::{StoreError, StoreSpec};

/// What `filament serve` is given.
#[derive(Debug, Clone, PartialEq)]
pub struct ServeConfig {
    pub addr: SocketAddr,
    /// Where jobs live: a redb directory (`--data`, the default) or a
    /// PostgreSQL URL (`--store`, `FILAMENT_STORE`).
    pub store: StoreSpec,
    /// Simulation threads in this process; 0 serves the API only.
    pub workers: usize,
    /// How long a claim lasts without a heartbeat.
    pub lease: Duration,
    pub limits: Limits,
    pub access: Access,
    /// How long SIGTERM waits for running jobs before the process exits
    /// (those still running then run again on the next start).
    pub drain: Duration,
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig {
            addr: SocketAddr::from(([127, 0, 0, 1], 8080)),
            store: StoreSpec::Redb(PathBuf::from("filament-data")),
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            lease: worker::DEFAULT_LEASE,
            limits: Limits::default(),
            access: Access::default(),
            drain: Duration::from_secs(30),
        }
    }
}

/// The router over a running service, open to all (tests drive it
/// without a socket).
pub fn app(svc: AppState) -> Router {
    app_with(svc, &Access::default())
}

/// The router with a bearer token and CORS as `access` says, request
/// logs and request metrics (served by its own `/metrics`).
pub fn app_with(svc: AppState, access: &Access) -> Router {
    let limit = svc.limits.max_body_bytes;
    let http = Arc::new(telemetry::HttpMetrics::default());
    let routes = Router::new()
        .route("/healthz", get(routes::health))
        .route("/readyz", get(routes::ready))
        .route("/metrics", get(routes::metrics))
        .route("/openapi.yaml", get(routes::openapi))
        .route("/v1/jobs", post(routes::jobs_create).get(routes::jobs_list))
        .route(
            "/v1/jobs/{id}",
            get(routes::jobs_get).delete(routes::jobs_delete),
        )
        .route("/v1/jobs/{id}/cancel", post(routes::jobs_cancel))
        .route("/v1/jobs/{id}/events", get(routes::jobs_events))
        .route("/v1/jobs/{id}/waveform.svg", get(routes::jobs_waveform))
        .route(
            "/v1/sweeps",
            post(routes::sweeps_create).get(routes::sweeps_list),
        )
        .route(
            "/v1/sweeps/{id}",
            get(routes::sweeps_get).delete(routes::sweeps_delete),
        )
        .route("/v1/sweeps/{id}/cancel", post(routes::sweeps_cancel))
        .route("/v1/sweeps/{id}/plot.svg", get(routes::sweeps_plot))
        .route("/v1/sweeps/{id}/events", get(routes::sweeps_events))
        .route("/v1/theory", get(routes::theory_get))
        .merge(page::router(access.token.is_some()))
        .fallback(routes::not_found)
        .method_not_allowed_fallback(routes::method_not_allowed)
        .layer(DefaultBodyLimit::max(limit))
        .layer(Extension(Arc::clone(&http)))
        .with_state(svc);
    telemetry::wrap(access.wrap(routes), http)
}

/// How long the HTTP server may take to finish open requests once the
/// drain is over (an event stream of a job still running never ends).
const CLOSE_GRACE: Duration = Duration::from_secs(2);

/// Why `filament serve` or `filament worker` could not start or stopped
/// serving; the message is the one line the binary prints.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("--addr {addr}: {source}")]
    Addr {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("runtime: {0}")]
    Runtime(std::io::Error),
    #[error("{0}")]
    Serve(std::io::Error),
}

/// Opens the store (a redb store requeues the jobs a previous process left
/// running) and serves until Ctrl-C or SIGTERM, then drains: new
/// submissions get 503 while running jobs get up to `cfg.drain` to finish
/// (a second signal cuts the wait short); what is still running then goes
/// back to the queue. Blocks; builds its own tokio runtime.
pub fn serve(cfg: ServeConfig) -> Result<(), ServiceError> {
    let store = store::open(&cfg.store)?;
    // Bound and announced before the workers start: the "listening" line
    // stays the first on stderr (scripts and tests read the port from it),
    // ahead of any job a restarted worker picks up at once.
    let bound = cfg.addr;
    let addr = move |source| ServiceError::Addr {
        addr: bound,
        source,
    };
    let std_listener = std::net::TcpListener::bind(cfg.addr).map_err(addr)?;
    std_listener.set_nonblocking(true).map_err(addr)?;
    let local = std_listener.local_addr().map_err(ServiceError::Serve)?;
    eprintln!(
        "filament: listening on http://{local} ({}, {} workers)",
        cfg.store.display(),
        cfg.workers
    );
    let svc = Service::start_with(store, cfg.workers, cfg.lease, cfg.limits)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(ServiceError::Runtime)?;
    let result = rt.block_on(async move {
        let listener = tokio::net::TcpListener::from_std(std_listener).map_err(addr)?;
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let app = app_with(Arc::clone(&svc), &cfg.access);
        let server = tokio::spawn(async move {
            axum::serve(listener, app)
                .with_graceful_shutdown(async move {
                    let _ = stopped.await;
                })
                .await
        });
        shutdown_signal().await;
        drain(&svc, cfg.drain).await;
        let _ = stop.send(());
        match tokio::time::timeout(CLOSE_GRACE, server).await {
            Ok(Ok(r)) => r.map_err(ServiceError::Serve),
            // Requests still open (event streams) are dropped.
            Ok(Err(_)) | Err(_) => Ok(()),
        }
    });
    // Leave blocking store reads behind rather than wait for them.
    rt.shutdown_timeout(Duration::from_millis(500));
    result
}

/// Stops intake and waits, at most `bound` or until a second signal, for
/// the running jobs to end; gives back to the queue those that do not.
async fn drain(svc: &Arc<Service>, bound: Duration) {
    svc.begin_drain();
    let running = svc.running_count();
    tracing::info!(
        "draining: new submissions get 503; waiting up to {} s for {running} running jobs",
        bound.as_secs()
    );
    wait_for(|| svc.running_count() == 0, bound).await;
    let s = Arc::clone(svc);
    let left = release(move || s.release_unfinished()).await;
    if left == 0 {
        tracing::info!("shutting down; every running job finished; queued jobs stay queued");
    } else {
        tracing::warn!(
            "shutting down; {left} unfinished jobs went back to the queue and will run again"
        );
    }
}

/// Polls `done` until it holds, `bound` passes or a second signal comes.
async fn wait_for(done: impl Fn() -> bool, bound: Duration) {
    let start = Instant::now();
    let wait = async {
        while !done() && start.elapsed() < bound {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    };
    tokio::select! {
        _ = wait => {},
        _ = shutdown_signal() => {},
    }
}

/// Runs a store-touching release off the async threads.
async fn release(f: impl FnOnce() -> usize + Send + 'static) -> usize {
    tokio::task::spawn_blocking(f).await.unwrap_or(0)
}

/// `filament worker`: workers with no HTTP, until SIGTERM or Ctrl-C; then
/// they claim nothing more, running jobs get up to `cfg.drain` to finish
/// and the rest go back to the queue. Blocks.
pub fn run_workers(cfg: worker::WorkerConfig) -> Result<(), ServiceError> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(ServiceError::Runtime)?;
    let store = store::open(&cfg.store)?;
    let workers = worker::Workers::start(
        Arc::clone(&store),
        cfg.workers,
        cfg.lease,
        Arc::new(std::sync::atomic::AtomicU64::new(0)),
    )?;
    eprintln!(
        "filament: worker running ({}, {} workers, lease {} s)",
        cfg.store.display(),
        cfg.workers,
        cfg.lease.as_secs_f64()
    );
    let workers = Arc::new(workers);
    rt.block_on(async {
        shutdown_signal().await;
        workers.begin_drain();
        eprintln!(
            "filament: draining: waiting up to {} s for {} running jobs",
            cfg.drain.as_secs(),
            workers.running()
        );
        wait_for(|| workers.running() == 0, cfg.drain).await;
        let w = Arc::clone(&workers);
        let left = release(move || w.release_all()).await;
        eprintln!("filament: worker stopped; {left} unfinished jobs went back to the queue");
    });
    rt.shutdown_timeout(Duration::from_millis(500));
    Ok(())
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
}
