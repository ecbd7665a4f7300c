//! The service: validation, limits, intake, reads and drain. Execution is
//! in [`crate::service::worker`]; the store is the only channel between
//! the two, so the API may run with no workers (`--workers 0`) and the
//! workers in other processes.
//!
//! Invariants:
//! - every status change is committed to the store before it is visible;
//! - no store I/O happens under a lock of this process;
//! - once [`Service::begin_drain`] has returned, submissions that arrive
//!   get 503 and this process's workers claim no job (one already past the
//!   check is stored queued and runs on the next start or elsewhere); [`Service::release_unfinished`]
//!   gives the jobs still running here back to the queue.

use crate::provenance::now_rfc3339;
use crate::service::error::{ApiError, ErrorCode};
use crate::service::model::{new_id, JobRecord, JobStatus, SweepPoint, SweepRecord, SweepTally};
use crate::service::store::{
    Created, Deleted, JobsPage, KeyHold, Keyed, ListOrder, NewWork, Store, StoreError, Submitted,
    SweepEntry, IDEMPOTENCY_TTL,
};
use crate::service::sweep::{expand, Point, SweepInput};
use crate::service::worker::Workers;
use crate::sim::model::DriveInput;
use crate::sim::{Scene, SpecInput};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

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
    /// (or of each sweep point), in local drag's bead-steps (an RPY
    /// bead-step counts `Scene::step_cost_factor`); above it 422
    /// `too_costly`.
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
        let factor = scene.step_cost_factor();
        let cost =
            scene.beads() as f64 * scene.steps_per_cycle() as f64 * scene.cycles() as f64 * factor;
        if cost > self.max_cost {
            // RPY's dense step costs more per bead-step than local drag's.
            let dense = if factor > 1.0 {
                format!(
                    " x {factor:.0} (the RPY step's cost per bead-step, 8 + n / 5 + (n / 40)^2)"
                )
            } else {
                String::new()
            };
            return Err(ApiError::spec(
                ErrorCode::TooCostly,
                crate::sim::SpecError::new(
                    &format!("{prefix}beads"),
                    format!(
                    "the estimated cost beads x steps_per_cycle x cycles{dense} = {} x {} x {}{} = \
                     {cost:e} bead-steps is above the service's cap of {:e} (--max-cost); lower \
                     beads, steps_per_cycle or cycles",
                    scene.beads(), scene.steps_per_cycle(), scene.cycles(),
                    if factor > 1.0 { format!(" x {factor:.0}") } else { String::new() },
                    self.max_cost
                ),
                ),
            ));
        }
        if let Some(ts) = &scene.outputs().time_series {
            let samples = ts.samples_per_cycle as f64 * scene.cycles() as f64;
            if samples > self.max_samples {
                return Err(ApiError::from(crate::sim::SpecError::new(
                    &format!("{prefix}outputs.time_series.samples_per_cycle"),
                    format!(
                        "samples_per_cycle x cycles = {} x {} = {samples:e} is above the \
                         service's cap of {:e} (--max-samples)",
                        ts.samples_per_cycle,
                        scene.cycles(),
                        self.max_samples
                    ),
                )));
            }
        }
        Ok(())
    }
}

/// The service's state, shared by the handlers.
pub struct Service {
    store: Arc<dyn Store>,
    workers: Workers,
    /// Set by [`Service::begin_drain`]: refuse submissions.
    draining: AtomicBool,
    cycles_total: Arc<AtomicU64>,
    pub limits: Limits,
}

/// A submission's `Idempotency-Key` and the hash of its body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Idempotency {
    pub key: String,
    pub body_hash: String,
}

/// A sweep with its points' current state.
pub struct SweepView {
    pub record: SweepRecord,
    pub jobs: Vec<JobRecord>,
}

impl SweepView {
    /// Derived status of the whole sweep.
    pub fn status(&self) -> JobStatus {
        self.tally().status(self.record.cancel_requested)
    }

    /// Its points counted by status.
    pub fn tally(&self) -> SweepTally {
        SweepTally::of(self.jobs.iter().map(|j| j.status))
    }

    pub fn done(&self) -> usize {
        self.jobs.iter().filter(|j| j.status.is_final()).count()
    }
}

fn queue_full(queued: u64, max: usize) -> ApiError {
    ApiError::new(
        ErrorCode::QueueFull,
        format!("the queue holds {queued} jobs and takes at most {max}; retry later"),
    )
    .with_retry_after(5)
}

impl Service {
    /// A service over `store` with `workers` simulation threads in this
    /// process and the default lease.
    pub fn start(
        store: Arc<dyn Store>,
        workers: usize,
        limits: Limits,
    ) -> Result<Arc<Self>, StoreError> {
        Service::start_with(
            store,
            workers,
            crate::service::worker::DEFAULT_LEASE,
            limits,
        )
    }

    /// [`Service::start`] with this lease for the workers' claims.
    pub fn start_with(
        store: Arc<dyn Store>,
        workers: usize,
        lease: Duration,
        limits: Limits,
    ) -> Result<Arc<Self>, StoreError> {
        let cycles_total = Arc::new(AtomicU64::new(0));
        let workers = Workers::start(
            Arc::clone(&store),
            workers,
            lease,
            Arc::clone(&cycles_total),
        )?;
        Ok(Arc::new(Service {
            store,
            workers,
            draining: AtomicBool::new(false),
            cycles_total,
            limits,
        }))
    }

    /// The store, for event streams that wait on its signals.
    pub fn store(&self) -> &Arc<dyn Store> {
        &self.store
    }

    fn check_intake(&self) -> Result<(), ApiError> {
        if self.draining.load(Ordering::SeqCst) {
            return Err(ApiError::new(
                ErrorCode::Unavailable,
                "the service is shutting down and accepts no new jobs; retry once it is back",
            )
            .with_retry_after(5));
        }
        Ok(())
    }

    /// Stops intake: from its return on, submissions get 503 and this
    /// process's workers claim nothing more.
    pub fn begin_drain(&self) {
        self.draining.store(true, Ordering::SeqCst);
        self.workers.begin_drain();
    }

    /// Readiness (`/readyz`): Ok while this process takes work, that is
    /// while it is not draining and its store answers a round-trip; a 503
    /// with `Retry-After` otherwise.
    pub fn ready(&self) -> Result<(), ApiError> {
        self.check_intake()?;
        self.store.ping().map_err(|e| {
            tracing::warn!(error = %e, "not ready: the job store does not answer");
            ApiError::new(
                ErrorCode::Unavailable,
                "not ready: the job store does not answer; retry later",
            )
            .with_retry_after(5)
        })
    }

    /// Jobs a worker of this process is running now.
    pub fn running_count(&self) -> usize {
        self.workers.running()
    }

    /// Gives the jobs still running here back to the queue; how many.
    pub fn release_unfinished(&self) -> usize {
        self.workers.release_all()
    }

    /// Stores a submission, under its key when it has one: None when it
    /// was created, the id of the key's earlier submission when the key
    /// was sent before with the same body.
    fn store_submission(
        &self,
        scope: &str,
        idem: Option<&Idempotency>,
        resource_id: &str,
        sweep: Option<&SweepRecord>,
        jobs: &[JobRecord],
    ) -> Result<Option<String>, ApiError> {
        let max = self.limits.max_queue;
        let key = idem.map(|i| KeyHold {
            keyed: Keyed {
                key: format!("{scope}:{}", i.key),
                body_hash: i.body_hash.clone(),
                resource_id: resource_id.to_string(),
            },
            ttl: IDEMPOTENCY_TTL,
        });
        let work = NewWork {
            sweep,
            jobs,
            max_queue: max,
        };
        let created = match self.store.create(work, key.as_ref())? {
            Submitted::New(c) => c,
            // Only a keyed submission finds an earlier one.
            Submitted::Existing(k) => {
                return match idem {
                    Some(i) if k.body_hash != i.body_hash => {
                        Err(ApiError::idempotency_mismatch(&i.key))
                    }
                    _ => Ok(Some(k.resource_id)),
                }
            }
        };
        match created {
            Created::Yes => Ok(None),
            Created::QueueFull { queued } => Err(queue_full(queued, max)),
        }
    }

    /// Validates, stores and queues a job; with a key sent before with the
    /// same body, the job that submission created, as it stands.
    pub fn submit(
        self: &Arc<Self>,
        spec: SpecInput,
        idem: Option<&Idempotency>,
    ) -> Result<JobRecord, ApiError> {
        let scene = Scene::from_input(&spec)?;
        self.limits.check(&scene, "")?;
        self.check_intake()?;
        let rec = JobRecord::new(spec, scene.cycles(), None);
        match self.store_submission("jobs", idem, &rec.id, None, std::slice::from_ref(&rec))? {
            None => {
                tracing::info!(job = %rec.id, "job queued");
                Ok(rec)
            }
            Some(id) => self.job(&id),
        }
    }

    /// Expands and validates a sweep as [`Service::submit_sweep`] does,
    /// storing nothing: its points, or the error a submission would get
    /// (short of the queue's room and a drain, which change by the moment).
    pub fn check_sweep(&self, input: &SweepInput) -> Result<Vec<Point>, ApiError> {
        let points = expand(input, self.limits.max_sweep_points)?;
        if points.len() > self.limits.max_queue {
            return Err(ApiError::spec(
                ErrorCode::TooManyPoints,
                crate::sim::SpecError::new(
                    "vary",
                    format!(
                        "the sweep has {} points but the queue takes at most {}",
                        points.len(),
                        self.limits.max_queue
                    ),
                ),
            ));
        }
        for p in &points {
            self.limits.check(&p.scene, "base.")?;
        }
        Ok(points)
    }

    /// Validates, stores and queues every point of a sweep.
    pub fn submit_sweep(
        self: &Arc<Self>,
        input: SweepInput,
        idem: Option<&Idempotency>,
    ) -> Result<SweepView, ApiError> {
        let points = self.check_sweep(&input)?;
        self.check_intake()?;
        let id = new_id("swp-");
        let jobs: Vec<JobRecord> = points
            .iter()
            .map(|p| JobRecord::new(p.spec.clone(), p.scene.cycles(), Some(id.clone())))
            .collect();
        let record = SweepRecord {
            id,
            created_at: now_rfc3339(),
            base: input.base.clone(),
            vary: input.vary.clone(),
            points: points
                .iter()
                .zip(&jobs)
                .map(|(p, j)| SweepPoint {
                    job_id: j.id.clone(),
                    sp: p.scene.sp(),
                    amplitude: drive_amplitude(&p.spec.drive),
                    max_angle_deg: drive_angle(&p.spec.drive),
                    drag_ratio: p.scene.drag_ratio(),
                    model: p.scene.hydrodynamics().model(),
                    radius: p.scene.hydrodynamics().radius(),
                })
                .collect(),
            cancel_requested: false,
        };
        match self.store_submission("sweeps", idem, &record.id, Some(&record), &jobs)? {
            None => {
                tracing::info!(sweep = %record.id, points = jobs.len(), "sweep queued");
                Ok(SweepView { record, jobs })
            }
            Some(id) => self.sweep(&id),
        }
    }

    /// A stored record with the fresher progress of a job running here.
    fn overlaid(&self, mut rec: JobRecord) -> JobRecord {
        if rec.status == JobStatus::Running {
            if let Some(p) = self.store.signals().local_progress(&rec.id) {
                rec.progress = p;
            }
        }
        rec
    }

    /// A job as it stands.
    pub fn job(&self, id: &str) -> Result<JobRecord, ApiError> {
        let rec = self
            .store
            .get_job(id)?
            .ok_or_else(|| ApiError::not_found("job", id))?;
        Ok(self.overlaid(rec))
    }

    /// Cancels a queued or running job; 409 if it has already ended.
    pub fn cancel_job(&self, id: &str) -> Result<JobRecord, ApiError> {
        let c = self
            .store
            .cancel_job(id)?
            .ok_or_else(|| ApiError::not_found("job", id))?;
        if c.before.is_final() {
            return Err(ApiError::conflict(format!(
                "job {id} has already {}",
                c.before.as_str()
            )));
        }
        tracing::info!(job = %id, "cancel requested");
        Ok(self.overlaid(c.job))
    }

    /// A page of jobs in creation order (oldest or newest first), after
    /// `token` in that order, with the next token.
    pub fn list_jobs(
        &self,
        status: Option<JobStatus>,
        order: ListOrder,
        page_size: usize,
        token: Option<&str>,
    ) -> Result<(Vec<JobRecord>, Option<String>), ApiError> {
        let mut out = self.store.list_jobs(JobsPage {
            status,
            order,
            cursor: token,
            limit: page_size + 1,
        })?;
        let more = out.len() > page_size;
        out.truncate(page_size);
        let next = if more {
            out.last().map(|r| r.id.clone())
        } else {
            None
        };
        Ok((out.into_iter().map(|r| self.overlaid(r)).collect(), next))
    }

    /// A page of sweeps, newest first, before `token`, with the next token.
    pub fn list_sweeps(
        &self,
        status: Option<JobStatus>,
        page_size: usize,
        token: Option<&str>,
    ) -> Result<(Vec<SweepEntry>, Option<String>), ApiError> {
        let mut out = self.store.list_sweeps(status, token, page_size + 1)?;
        let more = out.len() > page_size;
        out.truncate(page_size);
        let next = if more {
            out.last().map(|e| e.record.id.clone())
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
        let ids: Vec<String> = record.points.iter().map(|p| p.job_id.clone()).collect();
        let jobs: Vec<JobRecord> = self
            .store
            .get_jobs(&ids)?
            .into_iter()
            .map(|r| self.overlaid(r))
            .collect();
        if jobs.len() != ids.len() {
            return Err(StoreError::Corrupt {
                key: id.to_string(),
                cause: format!(
                    "{} of its {} jobs are missing",
                    ids.len() - jobs.len(),
                    ids.len()
                ),
            }
            .into());
        }
        Ok(SweepView { record, jobs })
    }

    /// Cancels every unfinished point; 409 if all have ended.
    pub fn cancel_sweep(&self, id: &str) -> Result<SweepView, ApiError> {
        let view = self.sweep(id)?;
        if view.done() == view.jobs.len() {
            return Err(ApiError::conflict(format!(
                "every point of sweep {id} has ended"
            )));
        }
        if !self.store.cancel_sweep(id)? {
            return Err(ApiError::not_found("sweep", id));
        }
        tracing::info!(sweep = %id, "cancel requested");
        self.sweep(id)
    }

    /// Deletes an ended job and its result; 409 while it is queued or
    /// running, or when it is a sweep's point.
    pub fn delete_job(&self, id: &str) -> Result<(), ApiError> {
        match self.store.delete_job(id)? {
            Deleted::Yes => {
                tracing::info!(job = %id, "job deleted");
                Ok(())
            }
            Deleted::NotFound => Err(ApiError::not_found("job", id)),
            Deleted::NotEnded(s) => Err(ApiError::conflict(format!(
                "job {id} is {}: only an ended job can be deleted; cancel it first \
                 (POST /v1/jobs/{id}/cancel) and delete it once it has ended",
                s.as_str()
            ))),
            Deleted::InSweep(sweep) => Err(self.in_sweep(id, &sweep)),
        }
    }

    /// The 409 for deleting a sweep's point: the sweep is deleted whole,
    /// and only once every point has ended, so an unfinished one is
    /// cancelled first.
    fn in_sweep(&self, id: &str, sweep: &str) -> ApiError {
        let delete = format!("DELETE /v1/sweeps/{sweep}");
        match self.sweep(sweep) {
            Ok(view) if view.done() == view.jobs.len() => ApiError::conflict(format!(
                "job {id} is a point of sweep {sweep}, which has ended: delete the sweep \
                 ({delete}), which deletes its points"
            )),
            Ok(view) => ApiError::conflict(format!(
                "job {id} is a point of sweep {sweep}, which is {}: a sweep's points are \
                 deleted with it, once they have all ended; {}, then delete the sweep \
                 ({delete})",
                view.status().as_str(),
                cancel_advice(sweep, view.record.cancel_requested)
            )),
            Err(e) => e,
        }
    }

    /// Deletes a sweep whose points have all ended, with its points; 409
    /// while one is queued or running.
    pub fn delete_sweep(&self, id: &str) -> Result<(), ApiError> {
        match self.store.delete_sweep(id)? {
            Deleted::Yes => {
                tracing::info!(sweep = %id, "sweep deleted");
                Ok(())
            }
            Deleted::NotFound | Deleted::InSweep(_) => Err(ApiError::not_found("sweep", id)),
            Deleted::NotEnded(s) => {
                let cancelled = self.sweep(id)?.record.cancel_requested;
                Err(ApiError::conflict(format!(
                    "sweep {id} is {}: only a sweep whose points have all ended can be \
                     deleted; {}, then delete it",
                    s.as_str(),
                    cancel_advice(id, cancelled)
                )))
            }
        }
    }

    /// Prometheus text exposition.
    pub fn metrics(&self) -> Result<String, ApiError> {
        let counts = self.store.counts()?;
        let mut out =
            String::from("# HELP filament_jobs Jobs by status.\n# TYPE filament_jobs gauge\n");
        for s in JobStatus::ALL {
            out.push_str(&format!(
                "filament_jobs{{status=\"{}\"}} {}\n",
                s.as_str(),
                counts.get(s)
            ));
        }
        out.push_str(&format!(
            "# HELP filament_queue_length Jobs waiting for a worker.\n# TYPE filament_queue_length gauge\nfilament_queue_length {}\n",
            counts.get(JobStatus::Queued)
        ));
        out.push_str(&format!(
            "# HELP filament_simulated_cycles_total Drive cycles simulated by this process.\n# TYPE filament_simulated_cycles_total counter\nfilament_simulated_cycles_total {}\n",
            self.cycles_total.load(Ordering::Relaxed)
        ));
        out.push_str(&format!(
            "# HELP filament_sweeps_total Sweeps stored.\n# TYPE filament_sweeps_total gauge\nfilament_sweeps_total {}\n",
            counts.sweeps
        ));
        out.push_str(&self.store.timings().render());
        Ok(out)
    }
}

/// What to do about an unfinished sweep before deleting it: cancel it,
/// or, when that was asked already, wait for its running points to stop.
fn cancel_advice(sweep: &str, cancel_requested: bool) -> String {
    if cancel_requested {
        format!(
            "its cancel is under way: wait until its running points have stopped \
             (GET /v1/sweeps/{sweep} says cancelled)"
        )
    } else {
        format!("cancel it first (POST /v1/sweeps/{sweep}/cancel) and wait until it has ended")
    }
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
