//! Simulation workers: each claims a job from the store, runs it on its
//! rayon thread and commits the outcome while its claim holds.
//!
//! Invariants:
//! - a worker holds at most one claim; `--workers N` runs at most N jobs;
//! - every claim this process holds is heartbeaten about every
//!   [`HEARTBEAT`] by one thread, whatever a cycle's length, with the job's
//!   progress; a heartbeat that finds the claim gone stops the job (its
//!   result is never written), one that finds a cancel request stops it
//!   within a cycle (the cancel also arrives at once through
//!   [`Signals`](crate::service::store::Signals));
//! - a job's outcome is committed with `finish`, fenced by the claim's
//!   attempt number; while the store is unreachable the worker retries
//!   (paused) and keeps the lease alive;
//! - once [`Workers::begin_drain`] has returned no worker claims again;
//!   [`Workers::release_all`] gives the running jobs back to the queue.
//!
//! Simulation runs only on the rayon pool, never on tokio's threads. The
//! pool's threads run below every other thread of the process
//! ([`SIM_PRIORITY`]): while every worker is busy, a request, a commit or
//! a heartbeat still gets a core at once. Priority changes when a thread
//! runs, never what it computes: results are the same bits.

use crate::provenance::now_rfc3339;
use crate::service::model::{JobError, JobRecord, JobStatus, Progress};
use crate::service::store::{Claim, Local, Store, StoreError};
use crate::sim::estimate::Parallel;
use crate::sim::{solve, Estimated, Scene, SimError};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How often running jobs' leases are renewed and their progress stored.
pub const HEARTBEAT: Duration = Duration::from_millis(500);

/// How long an idle worker sleeps when no signal wakes it (the fallback
/// poll, for a missed notification or an expired lease elsewhere).
const IDLE_POLL: Duration = Duration::from_secs(1);

/// How long a worker waits before retrying an unreachable store.
const RETRY: Duration = Duration::from_secs(1);

/// The default lease: a worker that dies loses its jobs to others after
/// this long.
pub const DEFAULT_LEASE: Duration = Duration::from_secs(5);

/// How the simulation threads are scheduled, for the logs and the docs.
pub const SIM_PRIORITY: &str = "SCHED_BATCH, niceness 19";

/// Puts the calling thread, a simulation thread, at [`SIM_PRIORITY`]:
/// below every thread at the default priority (the HTTP runtime, the
/// store's committer, the heartbeat), whose wake-ups then preempt it at
/// once, and treated as CPU-bound (SCHED_BATCH: it never preempts another
/// thread on waking). On Linux only (elsewhere nothing is changed); a
/// failure is logged and the thread runs at the priority it has.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    {
        use thread_priority::{
            set_thread_priority_and_policy, thread_native_id, NormalThreadSchedulePolicy,
            ThreadPriority, ThreadSchedulePolicy,
        };
        // Min is niceness 19 for the normal policies; a thread may always
        // lower itself, so no privilege is needed.
        if let Err(e) = set_thread_priority_and_policy(
            thread_native_id(),
            ThreadPriority::Min,
            ThreadSchedulePolicy::Normal(NormalThreadSchedulePolicy::Batch),
        ) {
            tracing::warn!(error = ?e, "could not lower the simulation thread's priority ({SIM_PRIORITY}); it runs at the default");
        }
    }
}

/// What `filament worker` is given.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerConfig {
    pub store: crate::service::store::StoreSpec,
    pub workers: usize,
    pub lease: Duration,
    /// How long SIGTERM waits for running jobs before giving them back.
    pub drain: Duration,
}

impl Default for WorkerConfig {
    fn default() -> Self {
        WorkerConfig {
            store: crate::service::store::StoreSpec::Redb("filament-data".into()),
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            lease: DEFAULT_LEASE,
            drain: Duration::from_secs(30),
        }
    }
}

struct Ctx {
    store: Arc<dyn Store>,
    lease: Duration,
    draining: AtomicBool,
    /// Set when the process is gone for good: the heartbeat thread ends.
    stopped: AtomicBool,
    cycles_total: Arc<AtomicU64>,
    owner: String,
}

/// A set of worker threads over one store.
pub struct Workers {
    ctx: Arc<Ctx>,
    _pool: Option<rayon::ThreadPool>,
}

impl Workers {
    /// Starts `n` workers (none if `n` is 0) and the heartbeat thread;
    /// `cycles_total` counts simulated cycles.
    pub fn start(
        store: Arc<dyn Store>,
        n: usize,
        lease: Duration,
        cycles_total: Arc<AtomicU64>,
    ) -> Result<Workers, StoreError> {
        let owner = format!(
            "{}-{}-{}",
            hostname(),
            std::process::id(),
            uuid::Uuid::now_v7().simple()
        );
        let ctx = Arc::new(Ctx {
            store,
            lease,
            draining: AtomicBool::new(false),
            stopped: AtomicBool::new(false),
            cycles_total,
            owner,
        });
        if n == 0 {
            return Ok(Workers { ctx, _pool: None });
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .thread_name(|i| format!("filament-sim-{i}"))
            .start_handler(|_| lower_priority())
            .build()
            .map_err(|e| StoreError::Backend(e.to_string()))?;
        for i in 0..n {
            let ctx = Arc::clone(&ctx);
            pool.spawn(move || work(&ctx, i));
        }
        let beat = Arc::clone(&ctx);
        std::thread::Builder::new()
            .name("filament-heartbeat".into())
            .spawn(move || heartbeat(&beat))
            .map_err(|e| StoreError::Backend(e.to_string()))?;
        Ok(Workers {
            ctx,
            _pool: Some(pool),
        })
    }

    /// From its return on, no worker claims a job.
    pub fn begin_drain(&self) {
        self.ctx.draining.store(true, Ordering::SeqCst);
        self.ctx.store.signals().work();
    }

    /// Jobs running in this process.
    pub fn running(&self) -> usize {
        self.ctx.store.signals().local_count()
    }

    /// Gives every job still running here back to the queue (fenced: one
    /// that ended meanwhile is left as it ended) and stops them; the count
    /// given back.
    pub fn release_all(&self) -> usize {
        let signals = self.ctx.store.signals();
        let mut n = 0;
        for (id, local) in signals.locals() {
            local.lost.store(true, Ordering::SeqCst);
            match self.ctx.store.release(local.held(&id)) {
                Ok(true) => {
                    tracing::info!(job = %id, "job returned to the queue");
                    n += 1;
                }
                Ok(false) => {}
                Err(e) => {
                    tracing::warn!(job = %id, error = %e, "could not return the job to the queue; its lease will expire")
                }
            }
        }
        n
    }
}

impl Drop for Workers {
    fn drop(&mut self) {
        self.ctx.draining.store(true, Ordering::SeqCst);
        self.ctx.stopped.store(true, Ordering::SeqCst);
    }
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "host".into())
}

/// One worker's loop: claim, run, repeat, until the drain.
fn work(ctx: &Ctx, index: usize) {
    let owner = format!("{}-{index}", ctx.owner);
    let signals = ctx.store.signals();
    let mut paused = false;
    while !ctx.draining.load(Ordering::SeqCst) {
        match ctx.store.claim(&owner, ctx.lease) {
            Ok(claimed) => {
                if paused {
                    tracing::info!("store reachable again: worker resumed");
                    eprintln!("filament: store reachable again; worker resumed");
                    paused = false;
                }
                match claimed {
                    Some(claim) => run(ctx, claim),
                    None => signals.wait_for_work(IDLE_POLL),
                }
            }
            Err(e) => {
                if !paused {
                    tracing::warn!(error = %e, "store unavailable: worker paused");
                    eprintln!("filament: {e}; worker paused");
                }
                paused = true;
                std::thread::sleep(RETRY);
            }
        }
    }
}

/// Renews the lease of every job running here, every [`HEARTBEAT`].
fn heartbeat(ctx: &Ctx) {
    let signals = ctx.store.signals();
    while !ctx.stopped.load(Ordering::SeqCst) {
        std::thread::sleep(HEARTBEAT);
        for (id, local) in signals.locals() {
            if local.lost.load(Ordering::SeqCst) {
                continue;
            }
            let progress = *local.progress.lock().unwrap_or_else(|p| p.into_inner());
            match ctx.store.heartbeat(local.held(&id), progress, ctx.lease) {
                Ok(beat) => {
                    if !beat.held {
                        if local.finishing.load(Ordering::SeqCst) {
                            // Most likely the job's own commit, just made;
                            // `commit` warns if the claim was really lost.
                            tracing::debug!(job = %id, attempt = local.attempt, "heartbeat after the outcome was stored");
                        } else {
                            tracing::warn!(job = %id, attempt = local.attempt, "claim lost: the job is stopped here");
                        }
                        local.lost.store(true, Ordering::SeqCst);
                    }
                    if beat.cancel_requested {
                        local.cancel.store(true, Ordering::SeqCst);
                    }
                }
                // The store is away: the job goes on, and its outcome waits
                // for the store (or its lease expires and it runs elsewhere).
                Err(e) => tracing::warn!(job = %id, error = %e, "heartbeat failed"),
            }
        }
    }
}

/// Runs one claimed job and commits its outcome.
fn run(ctx: &Ctx, claim: Claim) {
    let Claim {
        job: mut rec,
        attempt,
    } = claim;
    let started = Instant::now();
    tracing::info!(job = %rec.id, attempt, "job started");
    if attempt > 1 {
        tracing::info!(job = %rec.id, attempt, "job reclaimed: an earlier claim's lease expired or it was given back");
    }
    let signals = ctx.store.signals();
    let local = signals.start_local(&rec.id, attempt, rec.progress);
    match Scene::from_input(&rec.spec) {
        Ok(scene) => simulate(ctx, &local, &mut rec, &scene),
        // Valid when submitted; a newer version may reject it.
        Err(e) => fail(&mut rec, "invalid_field", e.to_string(), None),
    }
    rec.finished_at = Some(now_rfc3339());
    local.finishing.store(true, Ordering::SeqCst);
    commit(ctx, &local, &rec, started);
    signals.end_local(&rec.id);
}

fn simulate(ctx: &Ctx, local: &Local, rec: &mut JobRecord, scene: &Scene) {
    let stop = || local.cancel.load(Ordering::Relaxed) || local.lost.load(Ordering::Relaxed);
    let monitor = |p: &crate::sim::run::Progress| {
        ctx.cycles_total.fetch_add(1, Ordering::Relaxed);
        if !p.companion {
            *local.progress.lock().unwrap_or_else(|p| p.into_inner()) = Progress {
                fraction: p.cycles_done as f64 / p.max_cycles.max(1) as f64,
                cycles_done: p.cycles_done,
                max_cycles: p.max_cycles,
            };
        }
        !stop()
    };
    // Companion runs go one after another: the pool's threads are the
    // workers, and a join would run more jobs than --workers at once.
    // A panic in the simulator fails this job instead of the process.
    let outcome = catch_unwind(AssertUnwindSafe(|| solve(scene, &monitor, Parallel::No)));
    rec.progress = *local.progress.lock().unwrap_or_else(|p| p.into_inner());
    rec.cancel_requested = local.cancel.load(Ordering::Relaxed);
    match outcome {
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            tracing::error!(job = %rec.id, "simulator panicked: {what}");
            let message = format!("the simulator failed unexpectedly: {what}");
            fail(rec, "internal", message, None);
        }
        Ok(Ok(result)) => match reads_back(&result) {
            Ok(()) => {
                rec.status = JobStatus::Succeeded;
                rec.progress.fraction = 1.0;
                rec.result = Some(result);
            }
            // Never a result that cannot be read again (JSON has no NaN:
            // it would be stored as null): such a job failed.
            Err(e) => {
                tracing::error!(job = %rec.id, "result not storable: {e}");
                fail(
                    rec,
                    "internal",
                    format!("the result could not be stored: {e}"),
                    None,
                );
            }
        },
        Ok(Err(SimError::Cancelled { .. })) => rec.status = JobStatus::Cancelled,
        Ok(Err(e)) => fail(rec, e.code(), e.to_string(), e.time()),
    }
}

/// Whether `result` is read back from its JSON as itself, as the store
/// will read it.
fn reads_back(result: &Estimated) -> Result<(), serde_json::Error> {
    let back: Estimated = serde_json::from_slice(&serde_json::to_vec(result)?)?;
    if back == *result {
        Ok(())
    } else {
        Err(serde::de::Error::custom(
            "a value changed on its way through JSON",
        ))
    }
}

/// Marks the job failed with its error's code, message and simulated time.
fn fail(rec: &mut JobRecord, code: &str, message: String, t: Option<f64>) {
    rec.status = JobStatus::Failed;
    rec.error = Some(JobError {
        code: code.into(),
        message,
        t,
    });
}

/// Commits the outcome while the claim holds, retrying while the store is
/// unreachable (the heartbeat keeps the lease meanwhile).
fn commit(ctx: &Ctx, local: &Local, rec: &JobRecord, started: Instant) {
    let token = local.held(&rec.id);
    let attempt = token.attempt;
    let mut paused = false;
    loop {
        if local.lost.load(Ordering::SeqCst) {
            tracing::info!(job = %rec.id, attempt, "claim lost; outcome dropped");
            return;
        }
        match ctx.store.finish(token, rec) {
            Ok(true) => {
                let secs = started.elapsed().as_secs_f64();
                match rec.status {
                    JobStatus::Failed => {
                        tracing::warn!(job = %rec.id, attempt, run_seconds = secs, code = rec.error.as_ref().map_or("", |e| e.code.as_str()), "job failed")
                    }
                    s => {
                        tracing::info!(job = %rec.id, attempt, run_seconds = secs, status = s.as_str(), "job finished")
                    }
                }
                return;
            }
            Ok(false) => {
                tracing::warn!(job = %rec.id, attempt, "claim lost before the outcome was stored; outcome dropped");
                return;
            }
            Err(e) => {
                if !paused {
                    eprintln!("filament: {e}; job {} waits to be stored", rec.id);
                }
                paused = true;
                if ctx.stopped.load(Ordering::SeqCst) {
                    return;
                }
                std::thread::sleep(RETRY);
            }
        }
    }
}
