//! Job lifecycle: validate, store, queue onto the rayon pool, run, store.
//!
//! Invariants:
//! - every status change is committed to the store before it is visible;
//! - a job's transitions (start, cancel, finish) happen under the `live`
//!   lock, so a cancel never overwrites a finished result and a job is
//!   never both finished and queued;
//! - simulation runs only on the rayon pool, never on tokio's threads;
//! - after a restart, jobs that were queued or running are queued again
//!   (in creation order) and finished ones are served as they were;
//! - once [`Service::begin_drain`] has returned, no submission is accepted
//!   and no queued job starts: running jobs finish (or are left "running"
//!   in the store, to run again on the next start).

use crate::service::error::ApiError;
use crate::service::model::{
    new_id, now_rfc3339, JobError, JobRecord, JobStatus, Progress, SweepPoint, SweepRecord,
};
use crate::service::store::{Store, StoreError};
use crate::service::sweep::{expand, SweepInput};
use crate::sim::estimate::Parallel;
use crate::sim::model::DriveInput;
use crate::sim::{solve, Scene, SimError, SpecInput};
use axum::http::StatusCode;
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

/// Limits on what one request may ask of the service.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most jobs waiting in the queue; beyond it a submission gets 429.
    pub max_queue: usize,
    /// Most points in one sweep.
    pub max_sweep_points: usize,
    /// Largest request body, bytes.
    pub max_body_bytes: usize,
    /// Largest estimated cost beads x steps_per_cycle x cycles of one job
    /// (or of each sweep point), in bead-steps; above it 422 `too_costly`.
    pub max_cost: f64,
    /// Largest time-series samples_per_cycle x cycles of one job (the
    /// simulator's own limit, 1e6, applies too).
    pub max_samples: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_queue: 10_000,
            max_sweep_points: 2_000,
            max_body_bytes: 1 << 20,
            max_cost: 1e11,
            max_samples: 1e6,
        }
    }
}

impl Limits {
    /// Checks a validated scene against the cost and sample caps; `prefix`
    /// is put before the field's name (`base.` for a sweep point).
    pub fn check(&self, scene: &Scene, prefix: &str) -> Result<(), ApiError> {
        let cost = scene.beads as f64 * scene.steps_per_cycle as f64 * scene.cycles as f64;
        if cost > self.max_cost {
            let mut e = ApiError::from(crate::sim::SpecError::new(
                &format!("{prefix}beads"),
                format!(
                    "the estimated cost beads x steps_per_cycle x cycles = {} x {} x {} = {cost:e} \
                     bead-steps is above the service's cap of {:e} (--max-cost); lower beads, \
                     steps_per_cycle or cycles",
                    scene.beads, scene.steps_per_cycle, scene.cycles, self.max_cost
                ),
            ));
            e.code = "too_costly";
            return Err(e);
        }
        if let Some(ts) = &scene.outputs.time_series {
            let samples = ts.samples_per_cycle as f64 * scene.cycles as f64;
            if samples > self.max_samples {
                return Err(ApiError::from(crate::sim::SpecError::new(
                    &format!("{prefix}outputs.time_series.samples_per_cycle"),
                    format!(
                        "samples_per_cycle x cycles = {} x {} = {samples:e} is above the \
                         service's cap of {:e} (--max-samples)",
                        ts.samples_per_cycle, scene.cycles, self.max_samples
                    ),
                )));
            }
        }
        Ok(())
    }
}

/// A job that is queued or running in this process.
struct Live {
    status: JobStatus,
    progress: Progress,
    cancel: Arc<AtomicBool>,
}

/// The service's state, shared by the handlers and the workers.
pub struct Service {
    store: Arc<dyn Store>,
    pool: rayon::ThreadPool,
    live: Mutex<HashMap<String, Live>>,
    /// Held from the queue check to the enqueue of a submission, so that
    /// concurrent submissions cannot overfill the queue and a drain never
    /// starts half-way through one.
    intake: Mutex<()>,
    /// Set by [`Service::begin_drain`]: refuse submissions, start no job.
    draining: AtomicBool,
    cycles_total: AtomicU64,
    pub limits: Limits,
}

/// A sweep with its points' current state.
pub struct SweepView {
    pub record: SweepRecord,
    pub jobs: Vec<JobRecord>,
}

impl SweepView {
    /// Derived status of the whole sweep.
    pub fn status(&self) -> JobStatus {
        let done = self.jobs.iter().filter(|j| j.status.is_final()).count();
        let all = |s: JobStatus| self.jobs.iter().all(|j| j.status == s);
        if all(JobStatus::Succeeded) {
            JobStatus::Succeeded
        } else if done == self.jobs.len() {
            if self.record.cancel_requested {
                JobStatus::Cancelled
            } else if self.jobs.iter().any(|j| j.status == JobStatus::Failed) {
                JobStatus::Failed
            } else {
                JobStatus::Cancelled
            }
        } else if all(JobStatus::Queued) {
            JobStatus::Queued
        } else {
            JobStatus::Running
        }
    }

    pub fn done(&self) -> usize {
        self.jobs.iter().filter(|j| j.status.is_final()).count()
    }
}

fn log(e: &StoreError) {
    eprintln!("filament: {e}");
}

impl Service {
    /// A service over `store` with `workers` simulation threads; recovers
    /// the jobs a previous process left queued or running.
    pub fn start(
        store: Arc<dyn Store>,
        workers: usize,
        limits: Limits,
    ) -> Result<Arc<Self>, StoreError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(workers.max(1))
            .thread_name(|i| format!("filament-sim-{i}"))
            .build()
            .map_err(|e| StoreError::Backend(e.to_string()))?;
        let svc = Arc::new(Service {
            store,
            pool,
            live: Mutex::new(HashMap::new()),
            intake: Mutex::new(()),
            draining: AtomicBool::new(false),
            cycles_total: AtomicU64::new(0),
            limits,
        });
        svc.recover()?;
        Ok(svc)
    }

    fn live(&self) -> MutexGuard<'_, HashMap<String, Live>> {
        // A worker that panicked mid-update leaves plain data behind: go on.
        self.live.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn intake(&self) -> Result<MutexGuard<'_, ()>, ApiError> {
        let guard = self.intake.lock().unwrap_or_else(|p| p.into_inner());
        if self.draining.load(Ordering::SeqCst) {
            let mut e = ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "unavailable",
                "the service is shutting down and accepts no new jobs; retry once it is back",
            );
            e.retry_after = Some(5);
            return Err(e);
        }
        Ok(guard)
    }

    /// Stops intake: from its return on, submissions get 503 and queued
    /// jobs stay queued (in the store too, so the next start runs them).
    pub fn begin_drain(&self) {
        let _guard = self.intake.lock().unwrap_or_else(|p| p.into_inner());
        self.draining.store(true, Ordering::SeqCst);
    }

    /// Jobs a worker is running now.
    pub fn running_count(&self) -> usize {
        self.live()
            .values()
            .filter(|l| l.status == JobStatus::Running)
            .count()
    }

    fn recover(self: &Arc<Self>) -> Result<(), StoreError> {
        for mut rec in self.store.list_jobs()? {
            if rec.status.is_final() {
                continue;
            }
            if rec.cancel_requested {
                rec.status = JobStatus::Cancelled;
                rec.finished_at = Some(now_rfc3339());
                self.store.put_job(&rec)?;
                continue;
            }
            match Scene::from_input(&rec.spec) {
                Ok(scene) => {
                    rec.status = JobStatus::Queued;
                    rec.started_at = None;
                    rec.progress = Progress {
                        fraction: 0.0,
                        cycles_done: 0,
                        max_cycles: scene.cycles,
                    };
                    self.store.put_job(&rec)?;
                    self.enqueue(rec, scene);
                }
                Err(e) => {
                    rec.status = JobStatus::Failed;
                    rec.error = Some(JobError {
                        code: "invalid_field".into(),
                        message: e.to_string(),
                        t: None,
                    });
                    self.store.put_job(&rec)?;
                }
            }
        }
        Ok(())
    }

    /// Jobs waiting for a worker.
    pub fn queue_length(&self) -> usize {
        self.live()
            .values()
            .filter(|l| l.status == JobStatus::Queued)
            .count()
    }

    fn check_queue(&self, adding: usize) -> Result<(), ApiError> {
        let queued = self.queue_length();
        if queued + adding > self.limits.max_queue {
            let mut e = ApiError::new(
                StatusCode::TOO_MANY_REQUESTS,
                "queue_full",
                format!(
                    "the queue holds {queued} jobs and takes at most {}; retry later",
                    self.limits.max_queue
                ),
            );
            e.retry_after = Some(5);
            return Err(e);
        }
        Ok(())
    }

    /// Validates, stores and queues a job.
    pub fn submit(self: &Arc<Self>, spec: SpecInput) -> Result<JobRecord, ApiError> {
        let scene = Scene::from_input(&spec)?;
        self.limits.check(&scene, "")?;
        let _intake = self.intake()?;
        self.check_queue(1)?;
        let rec = JobRecord::new(spec, scene.cycles, None);
        self.store.put_job(&rec)?;
        self.enqueue(rec.clone(), scene);
        Ok(rec)
    }

    /// Validates, stores and queues every point of a sweep.
    pub fn submit_sweep(self: &Arc<Self>, input: SweepInput) -> Result<SweepView, ApiError> {
        let points = expand(&input, self.limits.max_sweep_points).map_err(|e| {
            let too_many = e.field == "vary" && e.message.contains("points");
            let mut a = ApiError::from(e);
            if too_many {
                a.code = "too_many_points";
            }
            a
        })?;
        if points.len() > self.limits.max_queue {
            let mut e = ApiError::from(crate::sim::SpecError::new(
                "vary",
                format!(
                    "the sweep has {} points but the queue takes at most {}",
                    points.len(),
                    self.limits.max_queue
                ),
            ));
            e.code = "too_many_points";
            return Err(e);
        }
        for p in &points {
            self.limits.check(&p.scene, "base.")?;
        }
        let _intake = self.intake()?;
        self.check_queue(points.len())?;
        let id = new_id("swp-");
        let jobs: Vec<JobRecord> = points
            .iter()
            .map(|p| JobRecord::new(p.spec.clone(), p.scene.cycles, Some(id.clone())))
            .collect();
        let record = SweepRecord {
            id,
            created_at: now_rfc3339(),
            base: input.base.clone(),
            vary: serde_json::to_value(&input.vary).unwrap_or_default(),
            points: points
                .iter()
                .zip(&jobs)
                .map(|(p, j)| SweepPoint {
                    job_id: j.id.clone(),
                    sp: p.scene.sp,
                    amplitude: drive_amplitude(&p.spec.drive),
                    max_angle_deg: drive_angle(&p.spec.drive),
                    drag_ratio: p.scene.drag_ratio,
                })
                .collect(),
            cancel_requested: false,
        };
        // Points first: a sweep is never visible with jobs missing.
        self.store.put_jobs(&jobs)?;
        self.store.put_sweep(&record)?;
        for (job, point) in jobs.iter().zip(points) {
            self.enqueue(job.clone(), point.scene);
        }
        Ok(SweepView { record, jobs })
    }

    fn enqueue(self: &Arc<Self>, rec: JobRecord, scene: Scene) {
        self.live().insert(
            rec.id.clone(),
            Live {
                status: JobStatus::Queued,
                progress: rec.progress,
                cancel: Arc::new(AtomicBool::new(false)),
            },
        );
        let svc = Arc::clone(self);
        self.pool.spawn_fifo(move || svc.execute(rec, scene));
    }

    /// Runs one job on the calling (rayon) thread.
    fn execute(&self, mut rec: JobRecord, scene: Scene) {
        let cancel = {
            let mut live = self.live();
            let Some(l) = live.get_mut(&rec.id) else {
                return; // cancelled while queued
            };
            if self.draining.load(Ordering::SeqCst) {
                return; // stays queued, here and in the store
            }
            rec.status = JobStatus::Running;
            rec.started_at = Some(now_rfc3339());
            // Shown running only once the store says so.
            match self.store.put_job(&rec) {
                Ok(()) => l.status = JobStatus::Running,
                Err(e) => log(&e),
            }
            l.cancel.clone()
        };
        let id = rec.id.clone();
        let monitor = |p: &crate::sim::run::Progress| {
            self.cycles_total.fetch_add(1, Ordering::Relaxed);
            if p.companion {
                return !cancel.load(Ordering::Relaxed);
            }
            if let Some(l) = self.live().get_mut(&id) {
                l.progress = Progress {
                    fraction: p.cycles_done as f64 / p.max_cycles.max(1) as f64,
                    cycles_done: p.cycles_done,
                    max_cycles: p.max_cycles,
                };
            }
            !cancel.load(Ordering::Relaxed)
        };
        // Companion runs go one after another: the pool's threads are the
        // service's workers, and a join would let a waiting worker pick up
        // another queued job and run more jobs than --workers at once.
        // A panic in the simulator fails this job instead of aborting the
        // process (rayon aborts on a panic in a spawned task).
        let outcome = catch_unwind(AssertUnwindSafe(|| solve(&scene, &monitor, Parallel::No)));
        let mut live = self.live();
        if let Some(l) = live.get(&rec.id) {
            rec.progress = l.progress;
            rec.cancel_requested = l.cancel.load(Ordering::Relaxed);
        }
        rec.finished_at = Some(now_rfc3339());
        match outcome {
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                eprintln!("filament: job {} panicked: {what}", rec.id);
                rec.status = JobStatus::Failed;
                rec.error = Some(JobError {
                    code: "internal".into(),
                    message: format!("the simulator failed unexpectedly: {what}"),
                    t: None,
                });
            }
            Ok(Ok(result)) => {
                rec.status = JobStatus::Succeeded;
                rec.progress.fraction = 1.0;
                rec.result = Some(serde_json::to_value(&result).unwrap_or_default());
            }
            Ok(Err(SimError::Cancelled { .. })) => rec.status = JobStatus::Cancelled,
            Ok(Err(e)) => {
                rec.status = JobStatus::Failed;
                rec.error = Some(JobError {
                    code: e.code().into(),
                    message: e.to_string(),
                    t: e.time(),
                });
            }
        }
        if let Err(e) = self.store.put_job(&rec) {
            // Not committed: leave the job live so it is neither lost nor
            // reported finished; a restart runs it again.
            log(&e);
            return;
        }
        live.remove(&rec.id);
    }

    /// A job as it stands: the stored record with live progress laid over.
    pub fn job(&self, id: &str) -> Result<JobRecord, ApiError> {
        // Live state first: a job that ends meanwhile is final in the store.
        let overlay = self.live().get(id).map(|l| (l.status, l.progress));
        let rec = self
            .store
            .get_job(id)?
            .ok_or_else(|| ApiError::not_found("job", id))?;
        Ok(lay_over(rec, overlay))
    }

    /// Stored records with live progress laid over, under one lock and
    /// without reading each record again.
    fn overlaid(&self, records: Vec<JobRecord>) -> Vec<JobRecord> {
        let live = self.live();
        records
            .into_iter()
            .map(|rec| {
                let overlay = live.get(&rec.id).map(|l| (l.status, l.progress));
                lay_over(rec, overlay)
            })
            .collect()
    }

    /// Cancels a queued or running job; 409 if it has already ended.
    pub fn cancel_job(&self, id: &str) -> Result<JobRecord, ApiError> {
        {
            let mut live = self.live();
            if let Some(l) = live.get_mut(id) {
                let mut rec = self
                    .store
                    .get_job(id)?
                    .ok_or_else(|| ApiError::not_found("job", id))?;
                l.cancel.store(true, Ordering::Relaxed);
                if l.status == JobStatus::Queued {
                    rec.status = JobStatus::Cancelled;
                    rec.finished_at = Some(now_rfc3339());
                    self.store.put_job(&rec)?;
                    live.remove(id);
                } else {
                    rec.status = l.status;
                    rec.progress = l.progress;
                    rec.cancel_requested = true;
                    self.store.put_job(&rec)?;
                }
                return Ok(rec);
            }
        }
        let rec = self.job(id)?;
        Err(ApiError::conflict(format!(
            "job {id} has already {}",
            rec.status.as_str()
        )))
    }

    /// A page of jobs in creation order, after `token`, with the next token.
    pub fn list_jobs(
        &self,
        status: Option<JobStatus>,
        page_size: usize,
        token: Option<&str>,
    ) -> Result<(Vec<JobRecord>, Option<String>), ApiError> {
        let mut out = Vec::with_capacity(page_size);
        let mut more = false;
        for rec in self.overlaid(self.store.list_jobs()?) {
            if token.is_some_and(|t| rec.id.as_str() <= t) {
                continue;
            }
            if status.is_some_and(|s| s != rec.status) {
                continue;
            }
            if out.len() == page_size {
                more = true;
                break;
            }
            out.push(rec);
        }
        let next = if more {
            out.last().map(|r| r.id.clone())
        } else {
            None
        };
        Ok((out, next))
    }

    pub fn sweep(&self, id: &str) -> Result<SweepView, ApiError> {
        let record = self
            .store
            .get_sweep(id)?
            .ok_or_else(|| ApiError::not_found("sweep", id))?;
        let jobs = record
            .points
            .iter()
            .map(|p| self.job(&p.job_id))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(SweepView { record, jobs })
    }

    /// Cancels every unfinished point; 409 if all have ended.
    pub fn cancel_sweep(&self, id: &str) -> Result<SweepView, ApiError> {
        let mut view = self.sweep(id)?;
        if view.done() == view.jobs.len() {
            return Err(ApiError::conflict(format!(
                "every point of sweep {id} has ended"
            )));
        }
        view.record.cancel_requested = true;
        self.store.put_sweep(&view.record)?;
        for j in &view.jobs {
            if !j.status.is_final() {
                // A point that ended meanwhile answers 409: nothing to do.
                let _ = self.cancel_job(&j.id);
            }
        }
        self.sweep(id)
    }

    /// Prometheus text exposition.
    pub fn metrics(&self) -> Result<String, ApiError> {
        let mut counts: HashMap<JobStatus, usize> = HashMap::new();
        for rec in self.overlaid(self.store.list_jobs()?) {
            *counts.entry(rec.status).or_default() += 1;
        }
        let sweeps = self.store.list_sweeps()?.len();
        let mut out =
            String::from("# HELP filament_jobs Jobs by status.\n# TYPE filament_jobs gauge\n");
        for s in JobStatus::ALL {
            out.push_str(&format!(
                "filament_jobs{{status=\"{}\"}} {}\n",
                s.as_str(),
                counts.get(&s).copied().unwrap_or(0)
            ));
        }
        out.push_str(&format!(
            "# HELP filament_queue_length Jobs waiting for a worker.\n# TYPE filament_queue_length gauge\nfilament_queue_length {}\n",
            self.queue_length()
        ));
        out.push_str(&format!(
            "# HELP filament_simulated_cycles_total Drive cycles simulated by this process.\n# TYPE filament_simulated_cycles_total counter\nfilament_simulated_cycles_total {}\n",
            self.cycles_total.load(Ordering::Relaxed)
        ));
        out.push_str(&format!(
            "# HELP filament_sweeps_total Sweeps stored.\n# TYPE filament_sweeps_total gauge\nfilament_sweeps_total {sweeps}\n"
        ));
        Ok(out)
    }
}

/// A stored record with the live status and progress of an unfinished job.
fn lay_over(mut rec: JobRecord, overlay: Option<(JobStatus, Progress)>) -> JobRecord {
    if let (false, Some((status, progress))) = (rec.status.is_final(), overlay) {
        rec.status = status;
        rec.progress = progress;
    }
    rec
}

fn drive_amplitude(d: &DriveInput) -> Option<f64> {
    match d {
        DriveInput::Heave { amplitude } => Some(*amplitude),
        DriveInput::Torque { amplitude, .. } => *amplitude,
    }
}

fn drive_angle(d: &DriveInput) -> Option<f64> {
    match d {
        DriveInput::Heave { .. } => None,
        DriveInput::Torque { max_angle_deg, .. } => *max_angle_deg,
    }
}
