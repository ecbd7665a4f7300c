//! Durable storage of jobs and sweeps, and the queue that connects the HTTP
//! API to the simulation workers.
//!
//! The store is the only channel between the two: a job is created queued,
//! claimed by a worker with a lease (owner, expiry, attempt number), its
//! progress and a cancel request travel through the store, and its result
//! is committed only while its claim holds. Any number of API and worker
//! processes can therefore share one store, provided the backend can be
//! shared: [`RedbStore`] is one file for one process (the default, no
//! set-up); [`PgStore`] is PostgreSQL for many processes on many hosts.
//!
//! Invariants every backend keeps (the store-contract tests check them):
//! - a record is committed before the state it describes is reported;
//! - a sweep and all its jobs are created in one transaction, or none is;
//! - a claim moves one queued job (or one whose lease has expired) to
//!   running and increments its attempt number; no two live claims share a
//!   job;
//! - `heartbeat`, `finish` and `release` take effect only while the job is
//!   running under that attempt number (fencing): a worker whose lease
//!   expired and was reclaimed cannot overwrite the new claim's outcome;
//! - a final job (succeeded, failed, cancelled) never changes again;
//! - ids sort by creation time, so cursor paging in id order is stable.
//!
//! [`Signals`] carries what one process hears from the store (work queued,
//! a cancel, a job changed): in-process for redb, LISTEN/NOTIFY for
//! PostgreSQL. Signals only wake; the store's rows stay the truth, and
//! every waiter also polls, so a lost notification costs latency only.

mod pgpass;
mod postgres;
mod redb;

pub use self::postgres::PgStore;
pub use self::redb::RedbStore;

use crate::service::model::{JobRecord, JobStatus, Progress, SweepRecord, SweepTally};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum StoreError {
    /// The backend failed or cannot be reached (the API answers 503).
    #[error("store: {0}")]
    Backend(String),
    #[error("store: corrupt record {key}: {cause}")]
    Corrupt { key: String, cause: String },
}

pub(crate) fn backend(e: impl std::fmt::Display) -> StoreError {
    StoreError::Backend(e.to_string())
}

/// A job held by a worker: the record as claimed (status running) and the
/// claim's attempt number, the fencing token of every later write.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub job: JobRecord,
    pub attempt: u32,
}

impl Claim {
    /// The claim's fencing token.
    pub fn held(&self) -> Held<'_> {
        Held {
            id: &self.job.id,
            attempt: self.attempt,
        }
    }
}

/// A claim's fencing token: the job and the attempt that holds it. Every
/// write of a held job names it, and is refused (false) once the job's
/// attempt has moved on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Held<'a> {
    pub id: &'a str,
    pub attempt: u32,
}

/// What a heartbeat learns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Beat {
    /// The claim still holds (false: the lease expired and the job was
    /// reclaimed, released or finished by someone else: stop, write nothing).
    pub held: bool,
    /// Someone asked for the job to be cancelled.
    pub cancel_requested: bool,
}

/// Whether a submission's jobs were stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Created {
    Yes,
    /// Nothing was stored: the queue would exceed its limit.
    QueueFull {
        queued: u64,
    },
}

/// How long an `Idempotency-Key` is remembered, at least.
pub const IDEMPOTENCY_TTL: Duration = Duration::from_secs(24 * 3600);

/// A submission under an `Idempotency-Key`, as the store keeps it.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Keyed {
    /// The route's scope and the client's key (`jobs:KEY`, `sweeps:KEY`),
    /// so that one key on both routes names two submissions.
    pub key: String,
    /// SHA-256 (hex) of the body's JSON value.
    pub body_hash: String,
    /// The job or sweep the submission created.
    pub resource_id: String,
}

/// What one submission stores: queued jobs, the sweep they make up (if
/// any), and the bound on the queue they must fit under.
#[derive(Debug, Clone, Copy)]
pub struct NewWork<'a> {
    pub sweep: Option<&'a SweepRecord>,
    pub jobs: &'a [JobRecord],
    pub max_queue: usize,
}

/// An idempotency key to submit under, and how long it is remembered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyHold {
    pub keyed: Keyed,
    pub ttl: Duration,
}

/// The outcome of a submission, keyed or not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Submitted {
    /// No key, or a new (or expired) one: whether the jobs were stored.
    New(Created),
    /// The key is stored: nothing was created; this is what it names.
    Existing(Keyed),
}

/// The outcome of a cancel request on one job.
#[derive(Debug, Clone, PartialEq)]
pub struct Cancelled {
    /// The status the job had when the request arrived.
    pub before: JobStatus,
    /// The record after the request (cancelled if it was queued; running
    /// with `cancel_requested` if it was running; unchanged if final).
    pub job: JobRecord,
}

/// The outcome of a delete request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Deleted {
    /// Gone, with its result (and a sweep's points with it).
    Yes,
    NotFound,
    /// Nothing deleted: the job (or the sweep, derived) has this status,
    /// queued or running.
    NotEnded(JobStatus),
    /// Nothing deleted: the job is a point of this sweep.
    InSweep(String),
}

/// A sweep as listed: its record and its points counted by status.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepEntry {
    pub record: SweepRecord,
    pub tally: SweepTally,
}

impl SweepEntry {
    pub fn status(&self) -> JobStatus {
        self.tally.status(self.record.cancel_requested)
    }
}

/// Jobs by status and sweeps, counted by the store.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Counts {
    pub jobs: HashMap<JobStatus, u64>,
    pub sweeps: u64,
}

impl Counts {
    pub fn get(&self, s: JobStatus) -> u64 {
        self.jobs.get(&s).copied().unwrap_or(0)
    }
}

/// Which end of the creation order a list of jobs starts from, and so
/// on which side of its cursor the next page lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ListOrder {
    #[default]
    Oldest,
    Newest,
}

/// Which jobs a list asks for: at most `limit` of one status if given, in
/// id (creation) order from the end `order` names: the ids after
/// `cursor` oldest first, or before it newest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JobsPage<'a> {
    pub status: Option<JobStatus>,
    pub order: ListOrder,
    pub cursor: Option<&'a str>,
    pub limit: usize,
}

/// What the service keeps, and the queue its workers take jobs from.
pub trait Store: Send + Sync {
    /// Stores the jobs of `work` (all queued) and, when given, their
    /// sweep, in one transaction, unless the queued jobs would then number
    /// more than `work.max_queue`. Wakes idle workers.
    ///
    /// Under a `key`, in the same transaction: when `key.keyed.key` is
    /// stored and younger than `key.ttl`, nothing is created and the stored
    /// entry is returned; otherwise the jobs are created and the key stored
    /// with them (not when the queue is full). Keys older than the ttl are
    /// removed on the way (lazily: no timer is needed, and a key is never
    /// dropped before its ttl).
    fn create(&self, work: NewWork, key: Option<&KeyHold>) -> Result<Submitted, StoreError>;
    fn get_job(&self, id: &str) -> Result<Option<JobRecord>, StoreError>;
    /// The jobs of these ids, in that order (missing ones left out).
    fn get_jobs(&self, ids: &[String]) -> Result<Vec<JobRecord>, StoreError>;
    fn get_sweep(&self, id: &str) -> Result<Option<SweepRecord>, StoreError>;
    /// The jobs `page` asks for, without their results.
    fn list_jobs(&self, page: JobsPage) -> Result<Vec<JobRecord>, StoreError>;
    /// At most `limit` sweeps with ids before `before`, newest first, of
    /// one derived status ([`SweepTally::status`]) if given.
    fn list_sweeps(
        &self,
        status: Option<JobStatus>,
        before: Option<&str>,
        limit: usize,
    ) -> Result<Vec<SweepEntry>, StoreError>;
    fn counts(&self) -> Result<Counts, StoreError>;
    /// Takes the oldest queued job, or one whose lease has expired, for
    /// `owner` until now + `lease`; None when there is none.
    fn claim(&self, owner: &str, lease: Duration) -> Result<Option<Claim>, StoreError>;
    /// Extends the lease of a held claim and records its progress.
    fn heartbeat(
        &self,
        token: Held,
        progress: Progress,
        lease: Duration,
    ) -> Result<Beat, StoreError>;
    /// Commits the final record of a job (status, progress, result or
    /// error, finished_at) if the claim still holds; false (and nothing
    /// written) otherwise.
    fn finish(&self, token: Held, job: &JobRecord) -> Result<bool, StoreError>;
    /// Puts a held job back in the queue (a draining worker); false if the
    /// claim no longer holds.
    fn release(&self, token: Held) -> Result<bool, StoreError>;
    /// Cancels a queued job at once, or flags a running one for its worker
    /// (and signals it); None if there is no such job.
    fn cancel_job(&self, id: &str) -> Result<Option<Cancelled>, StoreError>;
    /// Flags the sweep and cancels each of its unfinished points as
    /// [`Store::cancel_job`] does, in one transaction; false if unknown.
    fn cancel_sweep(&self, id: &str) -> Result<bool, StoreError>;
    /// Deletes an ended job that is no sweep's point, with its result, in
    /// one transaction.
    fn delete_job(&self, id: &str) -> Result<Deleted, StoreError>;
    /// Deletes a sweep whose points have all ended, and its points, in one
    /// transaction.
    fn delete_sweep(&self, id: &str) -> Result<Deleted, StoreError>;
    /// A cheap round-trip to the backend (readiness): Ok when it answers
    /// within a couple of seconds, the cause otherwise.
    fn ping(&self) -> Result<(), StoreError>;
    /// What this process hears from the store.
    fn signals(&self) -> &Arc<Signals>;
    /// A short name for logs ("redb /path", "postgres host:port/db").
    fn describe(&self) -> String;
    /// How long its commits and writes have taken, for `/metrics`.
    fn timings(&self) -> &crate::service::telemetry::StoreTimings;
}

/// A job this process is running: its cancel flag and latest progress.
/// The store has both too (within a heartbeat); this copy is fresher.
#[derive(Debug, Default)]
pub struct Local {
    /// The claim's attempt number.
    pub attempt: u32,
    /// A cancel was asked.
    pub cancel: AtomicBool,
    /// The claim no longer holds (lease expired and taken, or released):
    /// stop and write nothing.
    pub lost: AtomicBool,
    /// The outcome is being stored: from here a heartbeat that finds the
    /// claim gone is most likely racing the job's own commit, which says
    /// for itself whether the claim held.
    pub finishing: AtomicBool,
    pub progress: Mutex<Progress>,
}

impl Local {
    /// The fencing token of this worker's claim on job `id`.
    pub fn held<'a>(&self, id: &'a str) -> Held<'a> {
        Held {
            id,
            attempt: self.attempt,
        }
    }
}

/// Wake-ups from the store to this process. Locks here guard only plain
/// memory, never store I/O.
pub struct Signals {
    work: Mutex<u64>,
    work_cv: Condvar,
    changed: tokio::sync::watch::Sender<u64>,
    running: Mutex<HashMap<String, Arc<Local>>>,
}

impl Default for Signals {
    fn default() -> Self {
        Signals {
            work: Mutex::new(0),
            work_cv: Condvar::new(),
            changed: tokio::sync::watch::channel(0).0,
            running: Mutex::new(HashMap::new()),
        }
    }
}

impl Signals {
    /// New work may be in the queue: wake idle workers.
    pub fn work(&self) {
        let mut n = self.work.lock().unwrap_or_else(|p| p.into_inner());
        *n = n.wrapping_add(1);
        self.work_cv.notify_all();
        drop(n);
        self.changed();
    }

    /// Blocks until [`Signals::work`] is called or `timeout` passes.
    pub fn wait_for_work(&self, timeout: Duration) {
        let n = self.work.lock().unwrap_or_else(|p| p.into_inner());
        let seen = *n;
        let _ = self
            .work_cv
            .wait_timeout_while(n, timeout, |n| *n == seen)
            .unwrap_or_else(|p| p.into_inner());
    }

    /// Some job changed (progress, end): wake event streams.
    pub fn changed(&self) {
        self.changed.send_modify(|n| *n = n.wrapping_add(1));
    }

    /// A receiver that sees every later [`Signals::changed`].
    pub fn subscribe(&self) -> tokio::sync::watch::Receiver<u64> {
        self.changed.subscribe()
    }

    /// A cancel was requested for `id`: stop it if it runs here.
    pub fn cancel(&self, id: &str) {
        if let Some(l) = self.running().get(id) {
            l.cancel.store(true, Ordering::Relaxed);
        }
        self.changed();
    }

    fn running(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<Local>>> {
        // A worker that panicked mid-update leaves plain data behind: go on.
        self.running.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Registers a job that starts running in this process.
    pub fn start_local(&self, id: &str, attempt: u32, progress: Progress) -> Arc<Local> {
        let l = Arc::new(Local {
            attempt,
            progress: Mutex::new(progress),
            ..Local::default()
        });
        self.running().insert(id.to_string(), Arc::clone(&l));
        l
    }

    pub fn end_local(&self, id: &str) {
        self.running().remove(id);
        self.changed();
    }

    /// The fresher progress of a job running here.
    pub fn local_progress(&self, id: &str) -> Option<Progress> {
        let l = self.running().get(id).cloned()?;
        let p = *l.progress.lock().unwrap_or_else(|p| p.into_inner());
        Some(p)
    }

    /// Jobs running in this process.
    pub fn local_count(&self) -> usize {
        self.running().len()
    }

    /// The jobs running in this process, with their state.
    pub fn locals(&self) -> Vec<(String, Arc<Local>)> {
        self.running()
            .iter()
            .map(|(k, v)| (k.clone(), Arc::clone(v)))
            .collect()
    }
}

/// The store a `--store` value names: `postgres://...` (or
/// `postgresql://...`) for PostgreSQL, anything else a redb directory.
pub fn open(spec: &StoreSpec) -> Result<Arc<dyn Store>, StoreError> {
    match spec {
        StoreSpec::Redb(dir) => Ok(Arc::new(RedbStore::open(dir)?)),
        StoreSpec::Postgres(url) => Ok(Arc::new(PgStore::connect(url)?)),
    }
}

/// Where the jobs live.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StoreSpec {
    /// The embedded one-file store in this directory (one process).
    Redb(std::path::PathBuf),
    /// A PostgreSQL URL (any number of processes).
    Postgres(String),
}

impl StoreSpec {
    /// `postgres://` or `postgresql://` URLs name PostgreSQL; anything else
    /// is a directory for redb.
    pub fn parse(s: &str) -> StoreSpec {
        if s.starts_with("postgres://") || s.starts_with("postgresql://") {
            StoreSpec::Postgres(s.to_string())
        } else {
            StoreSpec::Redb(s.into())
        }
    }

    /// Shown in logs: the URL without its password.
    pub fn display(&self) -> String {
        match self {
            StoreSpec::Redb(d) => format!("data in {}", d.display()),
            StoreSpec::Postgres(u) => format!("store {}", redact(u)),
        }
    }
}

/// A URL with the password (between `user:` and `@`) replaced.
fn redact(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    match rest.split_once('@') {
        Some((auth, host)) if auth.contains(':') => {
            let user = auth.split(':').next().unwrap_or_default();
            format!("{scheme}://{user}:***@{host}")
        }
        _ => url.to_string(),
    }
}

pub(crate) fn now_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// A job as a backend keeps it: the record (its `result` apart) and its
/// claim. Both backends change rows only through these methods, so they
/// agree on every transition.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct Row {
    pub job: JobRecord,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub owner: Option<String>,
    #[serde(default)]
    pub attempt: u32,
    /// Lease expiry, milliseconds since the epoch (0: no lease).
    #[serde(default)]
    pub lease_until_ms: u64,
}

impl Row {
    pub fn new(job: JobRecord) -> Row {
        Row {
            job,
            owner: None,
            attempt: 0,
            lease_until_ms: 0,
        }
    }

    /// A running job whose worker is gone or gives it back: to the queue
    /// from the start, or cancelled if that was asked.
    pub fn requeue_or_cancel(&mut self) {
        self.owner = None;
        self.lease_until_ms = 0;
        if self.job.cancel_requested {
            self.job.status = JobStatus::Cancelled;
            self.job.finished_at = Some(crate::provenance::now_rfc3339());
        } else {
            self.job.status = JobStatus::Queued;
            self.job.started_at = None;
            self.job.progress = Progress {
                fraction: 0.0,
                cycles_done: 0,
                ..self.job.progress
            };
        }
    }

    /// Claimed by `owner` until `lease_until_ms`, under the next attempt.
    pub fn claim(&mut self, owner: String, lease_until_ms: u64) {
        self.owner = Some(owner);
        self.attempt += 1;
        self.lease_until_ms = lease_until_ms;
        self.job.status = JobStatus::Running;
        self.job.started_at = Some(crate::provenance::now_rfc3339());
        self.job.progress.fraction = 0.0;
        self.job.progress.cycles_done = 0;
    }

    /// A cancel request: a queued job ends now, a running one is flagged.
    /// Whether anything changed.
    pub fn cancel(&mut self) -> bool {
        match self.job.status {
            JobStatus::Queued => {
                self.job.status = JobStatus::Cancelled;
                self.job.finished_at = Some(crate::provenance::now_rfc3339());
                true
            }
            JobStatus::Running => {
                self.job.cancel_requested = true;
                true
            }
            _ => false,
        }
    }

    /// The worker's final record; a cancel asked meanwhile stays recorded.
    pub fn finish(&mut self, job: JobRecord) {
        let cancel_requested = self.job.cancel_requested || job.cancel_requested;
        self.owner = None;
        self.lease_until_ms = 0;
        self.job = job;
        self.job.cancel_requested = cancel_requested;
    }
}
