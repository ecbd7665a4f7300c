//! The embedded one-file store: redb, for one process (redb locks its file).
//!
//! Chosen as the default because it is pure Rust (no C toolchain in the
//! container build), ACID with crash-safe commits (copy-on-write B-trees, a
//! commit is durable when it returns), and our data is naturally key ->
//! JSON document.
//!
//! Group commit: every write goes to one committer thread, which takes all
//! the writes waiting at that moment and applies them, in arrival order, in
//! one transaction with one fsync. Each caller returns only after the commit
//! that holds its write, so durability is as before, but concurrent
//! submissions share an fsync instead of queueing for one each.
//!
//! Tables: `jobs` (id -> [`Row`], the record without its result, plus the
//! claim), `results` (id -> result JSON), `sweeps` (id -> record),
//! `by_status` ("status/id" -> (), the index that pages and claims) and
//! `counts` (status or "sweeps" -> count). Every write keeps the index and
//! the counts in step with `jobs` in the same transaction.
//!
//! Since no other process can hold the file, opening it requeues every job
//! a previous process left running (its owner is gone for sure).

use super::{
    backend, now_ms, Beat, Cancelled, Claim, Counts, Created, Deleted, Held, JobsPage, KeyHold,
    Keyed, ListOrder, NewWork, Row, Signals, Store, StoreError, Submitted, SweepEntry,
};
use crate::service::model::{JobRecord, JobStatus, Progress, SweepRecord, SweepTally};
use crate::service::telemetry::StoreTimings;
use redb::{Database, ReadableTable, TableDefinition, WriteTransaction};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

const JOBS: TableDefinition<&str, &[u8]> = TableDefinition::new("jobs");
const RESULTS: TableDefinition<&str, &[u8]> = TableDefinition::new("results");
const SWEEPS: TableDefinition<&str, &[u8]> = TableDefinition::new("sweeps");
const BY_STATUS: TableDefinition<&str, ()> = TableDefinition::new("by_status");
const COUNTS: TableDefinition<&str, u64> = TableDefinition::new("counts");
/// Idempotency keys: key -> [`StoredKey`].
const IDEM: TableDefinition<&str, &[u8]> = TableDefinition::new("idempotency");
/// "created_ms (20 digits)/key" -> (): the keys by age, to expire them.
const IDEM_BY_TIME: TableDefinition<&str, ()> = TableDefinition::new("idempotency_by_time");

/// Most expired keys removed by one keyed submission (bounds its work;
/// every submission removes some, so they cannot pile up).
const EXPIRE_BATCH: usize = 64;

#[derive(serde::Serialize, serde::Deserialize)]
struct StoredKey {
    keyed: Keyed,
    created_ms: u64,
}

fn time_key(ms: u64, key: &str) -> String {
    format!("{ms:020}/{key}")
}

/// Most writes in one group commit (bounds one transaction's size).
const MAX_BATCH: usize = 512;

type Reply = Box<dyn FnOnce(Result<(), StoreError>) + Send>;
type Run = Box<dyn FnOnce(Option<&WriteTransaction>) -> (bool, Reply) + Send>;
/// One write: runs inside the batch's transaction (None if none could be
/// begun) and says whether it failed; its reply is sent after the commit.
struct Op {
    run: Run,
    /// Must be on disk before its caller goes on. Claims and heartbeats
    /// need not: if the process dies, opening the file requeues every
    /// running job anyway, so losing them loses nothing. A batch of only
    /// such writes commits without an fsync (the next durable commit
    /// carries it to disk).
    durable: bool,
}

/// The embedded one-file store.
pub struct RedbStore {
    db: Arc<Database>,
    ops: mpsc::Sender<Op>,
    signals: Arc<Signals>,
    path: PathBuf,
    timings: Arc<StoreTimings>,
}

fn decode<T: serde::de::DeserializeOwned>(key: &str, bytes: &[u8]) -> Result<T, StoreError> {
    serde_json::from_slice(bytes).map_err(|e| StoreError::Corrupt {
        key: key.to_string(),
        cause: e.to_string(),
    })
}

fn index_key(status: JobStatus, id: &str) -> String {
    format!("{}/{id}", status.as_str())
}

/// The first and last keys of one status's part of `by_status` ('0' is the
/// character after '/').
fn status_range(status: JobStatus) -> (String, String) {
    (
        format!("{}/", status.as_str()),
        format!("{}0", status.as_str()),
    )
}

impl RedbStore {
    /// Opens (or creates) `dir/filament.redb`, creating `dir` if needed,
    /// and requeues what a previous process left running.
    pub fn open(dir: &Path) -> Result<Self, StoreError> {
        std::fs::create_dir_all(dir).map_err(backend)?;
        let path = dir.join("filament.redb");
        let db = Arc::new(Database::create(&path).map_err(backend)?);
        let tx = db.begin_write().map_err(backend)?;
        {
            tx.open_table(JOBS).map_err(backend)?;
            tx.open_table(RESULTS).map_err(backend)?;
            tx.open_table(SWEEPS).map_err(backend)?;
            tx.open_table(BY_STATUS).map_err(backend)?;
            tx.open_table(COUNTS).map_err(backend)?;
            tx.open_table(IDEM).map_err(backend)?;
            tx.open_table(IDEM_BY_TIME).map_err(backend)?;
            recover(&tx)?;
        }
        tx.commit().map_err(backend)?;
        let (ops, rx) = mpsc::channel::<Op>();
        let committer_db = Arc::clone(&db);
        let timings = Arc::new(StoreTimings::default());
        let committer_timings = Arc::clone(&timings);
        std::thread::Builder::new()
            .name("filament-redb-commit".into())
            .spawn(move || committer(&committer_db, &rx, &committer_timings))
            .map_err(backend)?;
        Ok(RedbStore {
            db,
            ops,
            signals: Arc::new(Signals::default()),
            path,
            timings,
        })
    }

    /// Runs `f` in the next group commit and returns its value once that
    /// commit is durable.
    fn write<T: Send + 'static>(
        &self,
        f: impl FnOnce(&WriteTransaction) -> Result<T, StoreError> + Send + 'static,
    ) -> Result<T, StoreError> {
        self.write_as(true, f)
    }

    /// [`RedbStore::write`] of a claim or heartbeat, which need no fsync.
    fn write_lazy<T: Send + 'static>(
        &self,
        f: impl FnOnce(&WriteTransaction) -> Result<T, StoreError> + Send + 'static,
    ) -> Result<T, StoreError> {
        self.write_as(false, f)
    }

    fn write_as<T: Send + 'static>(
        &self,
        durable: bool,
        f: impl FnOnce(&WriteTransaction) -> Result<T, StoreError> + Send + 'static,
    ) -> Result<T, StoreError> {
        let (tx, rx) = mpsc::sync_channel::<Result<T, StoreError>>(1);
        let run: Run = Box::new(move |wtx: Option<&WriteTransaction>| {
            let r = match wtx {
                Some(w) => f(w),
                None => Err(StoreError::Backend("no write transaction".into())),
            };
            let failed = r.is_err();
            let reply: Reply = Box::new(move |commit| {
                let out = match (r, commit) {
                    (Err(e), _) => Err(e),
                    (Ok(_), Err(c)) => Err(c),
                    (Ok(v), Ok(())) => Ok(v),
                };
                let _ = tx.send(out);
            });
            (failed, reply)
        });
        let sent = Instant::now();
        self.ops
            .send(Op { run, durable })
            .map_err(|_| StoreError::Backend("the committer has stopped".into()))?;
        let out = rx
            .recv()
            .map_err(|_| StoreError::Backend("the committer dropped a write".into()))?;
        self.timings.write(sent.elapsed());
        out
    }

    fn read<T>(
        &self,
        f: impl FnOnce(&redb::ReadTransaction) -> Result<T, StoreError>,
    ) -> Result<T, StoreError> {
        let tx = self.db.begin_read().map_err(backend)?;
        f(&tx)
    }
}

/// The committer thread: one transaction and one fsync per batch of the
/// writes waiting, until every sender is gone; each batch's time from
/// its first write to its commit's end goes to `timings`.
fn committer(db: &Database, rx: &mpsc::Receiver<Op>, timings: &StoreTimings) {
    while let Ok(first) = rx.recv() {
        let began = Instant::now();
        let mut batch = vec![first];
        while batch.len() < MAX_BATCH {
            match rx.try_recv() {
                Ok(op) => batch.push(op),
                Err(_) => break,
            }
        }
        let durable = batch.iter().any(|op| op.durable);
        let mut wtx = db.begin_write();
        if let (Ok(w), false) = (wtx.as_mut(), durable) {
            w.set_durability(redb::Durability::None);
        }
        let begun = wtx.as_ref().ok();
        let mut failed = false;
        let mut replies = Vec::with_capacity(batch.len());
        for op in batch {
            let (f, reply) = (op.run)(begun);
            failed |= f;
            replies.push(reply);
        }
        let commit = match wtx {
            Err(e) => Err(backend(format!("begin write: {e}"))),
            Ok(w) if failed => {
                // One write failed half-way: keep none of the batch.
                let _ = w.abort();
                Err(StoreError::Backend(
                    "a write in the same commit failed; nothing was stored".into(),
                ))
            }
            Ok(w) => w.commit().map_err(|e| backend(format!("commit: {e}"))),
        };
        timings.commit(began.elapsed());
        for reply in replies {
            reply(commit.clone());
        }
    }
}

fn get_row(tx: &WriteTransaction, id: &str) -> Result<Option<Row>, StoreError> {
    let t = tx.open_table(JOBS).map_err(backend)?;
    let v = t.get(id).map_err(backend)?;
    v.map(|v| decode(id, v.value())).transpose()
}

fn bump(tx: &WriteTransaction, key: &str, delta: i64) -> Result<(), StoreError> {
    let mut t = tx.open_table(COUNTS).map_err(backend)?;
    let n = t.get(key).map_err(backend)?.map_or(0, |v| v.value());
    t.insert(key, n.saturating_add_signed(delta))
        .map_err(backend)?;
    Ok(())
}

/// Writes a row, moving its index entry and counts from `before`.
fn put_row(tx: &WriteTransaction, before: Option<JobStatus>, row: &Row) -> Result<(), StoreError> {
    let mut job = row.job.clone();
    if let Some(result) = job.result.take() {
        let bytes = serde_json::to_vec(&result).map_err(backend)?;
        let mut t = tx.open_table(RESULTS).map_err(backend)?;
        t.insert(job.id.as_str(), bytes.as_slice())
            .map_err(backend)?;
    }
    let stored = Row { job, ..row.clone() };
    let bytes = serde_json::to_vec(&stored).map_err(backend)?;
    let id = row.job.id.as_str();
    {
        let mut t = tx.open_table(JOBS).map_err(backend)?;
        t.insert(id, bytes.as_slice()).map_err(backend)?;
    }
    let now = row.job.status;
    if before != Some(now) {
        let mut idx = tx.open_table(BY_STATUS).map_err(backend)?;
        if let Some(b) = before {
            idx.remove(index_key(b, id).as_str()).map_err(backend)?;
        }
        idx.insert(index_key(now, id).as_str(), ())
            .map_err(backend)?;
        drop(idx);
        if let Some(b) = before {
            bump(tx, b.as_str(), -1)?;
        }
        bump(tx, now.as_str(), 1)?;
    }
    Ok(())
}

/// A sweep's record (encoded) and jobs, stored queued in `tx` unless the
/// queue would exceed `max_queue`.
fn create_in(
    tx: &WriteTransaction,
    sweep: Option<&(String, Vec<u8>)>,
    jobs: Vec<JobRecord>,
    max_queue: usize,
) -> Result<Created, StoreError> {
    let queued = {
        let t = tx.open_table(COUNTS).map_err(backend)?;
        let v = t.get(JobStatus::Queued.as_str()).map_err(backend)?;
        v.map_or(0, |v| v.value())
    };
    if queued + jobs.len() as u64 > max_queue as u64 {
        return Ok(Created::QueueFull { queued });
    }
    for job in jobs {
        put_row(tx, None, &Row::new(job))?;
    }
    if let Some((id, bytes)) = sweep {
        let mut t = tx.open_table(SWEEPS).map_err(backend)?;
        t.insert(id.as_str(), bytes.as_slice()).map_err(backend)?;
        drop(t);
        bump(tx, "sweeps", 1)?;
    }
    Ok(Created::Yes)
}

/// Removes up to [`EXPIRE_BATCH`] keys created before `cutoff_ms`.
fn expire_keys(tx: &WriteTransaction, cutoff_ms: u64) -> Result<(), StoreError> {
    let old: Vec<String> = {
        let t = tx.open_table(IDEM_BY_TIME).map_err(backend)?;
        let hi = time_key(cutoff_ms, "");
        let mut out = Vec::new();
        for item in t.range(..hi.as_str()).map_err(backend)?.take(EXPIRE_BATCH) {
            out.push(item.map_err(backend)?.0.value().to_string());
        }
        out
    };
    let mut by_time = tx.open_table(IDEM_BY_TIME).map_err(backend)?;
    let mut keys = tx.open_table(IDEM).map_err(backend)?;
    for tk in old {
        by_time.remove(tk.as_str()).map_err(backend)?;
        if let Some((_, key)) = tk.split_once('/') {
            keys.remove(key).map_err(backend)?;
        }
    }
    Ok(())
}

/// Removes a row, its result, its index entry and its count.
fn remove_row(tx: &WriteTransaction, row: &Row) -> Result<(), StoreError> {
    let id = row.job.id.as_str();
    tx.open_table(JOBS)
        .map_err(backend)?
        .remove(id)
        .map_err(backend)?;
    tx.open_table(RESULTS)
        .map_err(backend)?
        .remove(id)
        .map_err(backend)?;
    tx.open_table(BY_STATUS)
        .map_err(backend)?
        .remove(index_key(row.job.status, id).as_str())
        .map_err(backend)?;
    bump(tx, row.job.status.as_str(), -1)
}

/// Ids of one status from the end `order` names, past `cursor` on the
/// side it pages to, at most `limit`.
fn ids_of<T: ReadableTable<&'static str, ()>>(
    idx: &T,
    status: JobStatus,
    order: ListOrder,
    cursor: Option<&str>,
    limit: usize,
) -> Result<Vec<String>, StoreError> {
    use std::ops::Bound::{Excluded, Included};
    let (lo, hi) = status_range(status);
    let at = cursor.map(|c| index_key(status, c));
    let bounds = match (order, &at) {
        (ListOrder::Oldest, Some(c)) => (Excluded(c.as_str()), Excluded(hi.as_str())),
        (ListOrder::Newest, Some(c)) => (Included(lo.as_str()), Excluded(c.as_str())),
        (_, None) => (Included(lo.as_str()), Excluded(hi.as_str())),
    };
    let range = idx.range::<&str>(bounds).map_err(backend)?;
    ordered(range, order)
        .take(limit)
        .map(|item| {
            let (k, _) = item.map_err(backend)?;
            Ok(k.value()[lo.len()..].to_string())
        })
        .collect()
}

/// Every id of one status, in id order.
fn all_ids_of<T: ReadableTable<&'static str, ()>>(
    idx: &T,
    status: JobStatus,
) -> Result<Vec<String>, StoreError> {
    ids_of(idx, status, ListOrder::Oldest, None, usize::MAX)
}

/// A range of keys read from the end `order` names.
fn ordered<'a, I: DoubleEndedIterator + 'a>(
    range: I,
    order: ListOrder,
) -> Box<dyn Iterator<Item = I::Item> + 'a> {
    match order {
        ListOrder::Oldest => Box::new(range),
        ListOrder::Newest => Box::new(range.rev()),
    }
}

/// Requeues (or ends, if a cancel was asked) every running job.
fn recover(tx: &WriteTransaction) -> Result<(), StoreError> {
    let running = {
        let idx = tx.open_table(BY_STATUS).map_err(backend)?;
        all_ids_of(&idx, JobStatus::Running)?
    };
    for id in running {
        let Some(mut row) = get_row(tx, &id)? else {
            continue;
        };
        row.requeue_or_cancel();
        put_row(tx, Some(JobStatus::Running), &row)?;
    }
    Ok(())
}

/// The row of a claim that still holds.
fn held(tx: &WriteTransaction, id: &str, attempt: u32) -> Result<Option<Row>, StoreError> {
    Ok(get_row(tx, id)?.filter(|r| r.job.status == JobStatus::Running && r.attempt == attempt))
}

fn cancel_in(tx: &WriteTransaction, id: &str) -> Result<Option<Cancelled>, StoreError> {
    let Some(mut row) = get_row(tx, id)? else {
        return Ok(None);
    };
    let before = row.job.status;
    if row.cancel() {
        put_row(tx, Some(before), &row)?;
    }
    Ok(Some(Cancelled {
        before,
        job: row.job,
    }))
}

/// The submission stored under `key`'s key if it is younger than its
/// ttl; expired keys (this one too) are removed on the way.
fn held_key(tx: &WriteTransaction, key: &KeyHold, now: u64) -> Result<Option<Keyed>, StoreError> {
    let cutoff = now.saturating_sub(key.ttl.as_millis() as u64);
    expire_keys(tx, cutoff)?;
    let found: Option<StoredKey> = {
        let t = tx.open_table(IDEM).map_err(backend)?;
        let v = t.get(key.keyed.key.as_str()).map_err(backend)?;
        v.map(|v| decode(&key.keyed.key, v.value())).transpose()?
    };
    match found {
        Some(k) if k.created_ms >= cutoff => return Ok(Some(k.keyed)),
        Some(k) => {
            tx.open_table(IDEM_BY_TIME)
                .map_err(backend)?
                .remove(time_key(k.created_ms, &k.keyed.key).as_str())
                .map_err(backend)?;
        }
        None => {}
    }
    Ok(None)
}

/// Remembers `keyed` from `now` on.
fn store_key(tx: &WriteTransaction, keyed: &Keyed, now: u64) -> Result<(), StoreError> {
    let stored = StoredKey {
        keyed: keyed.clone(),
        created_ms: now,
    };
    let bytes = serde_json::to_vec(&stored).map_err(backend)?;
    tx.open_table(IDEM)
        .map_err(backend)?
        .insert(keyed.key.as_str(), bytes.as_slice())
        .map_err(backend)?;
    tx.open_table(IDEM_BY_TIME)
        .map_err(backend)?
        .insert(time_key(now, &keyed.key).as_str(), ())
        .map_err(backend)?;
    Ok(())
}

/// A sweep's id and its record as stored.
fn encode_sweep(sweep: Option<&SweepRecord>) -> Result<Option<(String, Vec<u8>)>, StoreError> {
    sweep
        .map(|s| serde_json::to_vec(s).map(|b| (s.id.clone(), b)))
        .transpose()
        .map_err(backend)
}

impl Store for RedbStore {
    fn create(&self, work: NewWork, key: Option<&KeyHold>) -> Result<Submitted, StoreError> {
        let sweep_bytes = encode_sweep(work.sweep)?;
        let (jobs, max_queue) = (work.jobs.to_vec(), work.max_queue);
        let key = key.cloned();
        let out = self.write(move |tx| {
            let now = now_ms();
            if let Some(k) = &key {
                if let Some(existing) = held_key(tx, k, now)? {
                    return Ok(Submitted::Existing(existing));
                }
            }
            let created = create_in(tx, sweep_bytes.as_ref(), jobs, max_queue)?;
            if let (Some(k), Created::Yes) = (&key, created) {
                store_key(tx, &k.keyed, now)?;
            }
            Ok(Submitted::New(created))
        })?;
        if out == Submitted::New(Created::Yes) {
            self.signals.work();
        }
        Ok(out)
    }

    fn get_job(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        Ok(self.get_jobs(&[id.to_string()])?.pop())
    }

    fn get_jobs(&self, ids: &[String]) -> Result<Vec<JobRecord>, StoreError> {
        self.read(|tx| {
            let t = tx.open_table(JOBS).map_err(backend)?;
            let r = tx.open_table(RESULTS).map_err(backend)?;
            let mut out = Vec::with_capacity(ids.len());
            for id in ids {
                let Some(v) = t.get(id.as_str()).map_err(backend)? else {
                    continue;
                };
                let mut job = decode::<Row>(id, v.value())?.job;
                if let Some(res) = r.get(id.as_str()).map_err(backend)? {
                    job.result = Some(decode(id, res.value())?);
                }
                out.push(job);
            }
            Ok(out)
        })
    }

    fn get_sweep(&self, id: &str) -> Result<Option<SweepRecord>, StoreError> {
        self.read(|tx| {
            let t = tx.open_table(SWEEPS).map_err(backend)?;
            let v = t.get(id).map_err(backend)?;
            v.map(|v| decode(id, v.value())).transpose()
        })
    }

    fn list_jobs(&self, page: JobsPage) -> Result<Vec<JobRecord>, StoreError> {
        let JobsPage {
            status,
            order,
            cursor,
            limit,
        } = page;
        self.read(|tx| {
            let t = tx.open_table(JOBS).map_err(backend)?;
            let mut out = Vec::with_capacity(limit.min(1024));
            match status {
                Some(s) => {
                    let idx = tx.open_table(BY_STATUS).map_err(backend)?;
                    for id in ids_of(&idx, s, order, cursor, limit)? {
                        if let Some(v) = t.get(id.as_str()).map_err(backend)? {
                            out.push(decode::<Row>(&id, v.value())?.job);
                        }
                    }
                }
                None => {
                    use std::ops::Bound::{Excluded, Unbounded};
                    let range = match (cursor, order) {
                        (Some(c), ListOrder::Oldest) => t.range::<&str>((Excluded(c), Unbounded)),
                        (Some(c), ListOrder::Newest) => t.range::<&str>(..c),
                        (None, _) => t.range::<&str>(..),
                    }
                    .map_err(backend)?;
                    for item in ordered(range, order).take(limit) {
                        let (k, v) = item.map_err(backend)?;
                        out.push(decode::<Row>(k.value(), v.value())?.job);
                    }
                }
            }
            Ok(out)
        })
    }

    fn list_sweeps(
        &self,
        status: Option<JobStatus>,
        before: Option<&str>,
        limit: usize,
    ) -> Result<Vec<SweepEntry>, StoreError> {
        self.read(|tx| {
            let sweeps = tx.open_table(SWEEPS).map_err(backend)?;
            let jobs = tx.open_table(JOBS).map_err(backend)?;
            let range = match before {
                Some(b) => sweeps.range::<&str>(..b),
                None => sweeps.range::<&str>(..),
            };
            let mut out = Vec::new();
            // Newest first: ids sort by creation time. A status filter
            // reads each sweep's points, as the derived status needs them.
            for item in range.map_err(backend)?.rev() {
                if out.len() >= limit {
                    break;
                }
                let (k, v) = item.map_err(backend)?;
                let record: SweepRecord = decode(k.value(), v.value())?;
                let mut statuses = Vec::with_capacity(record.points.len());
                for p in &record.points {
                    let id = p.job_id.as_str();
                    if let Some(row) = jobs.get(id).map_err(backend)? {
                        statuses.push(decode::<Row>(id, row.value())?.job.status);
                    }
                }
                let entry = SweepEntry {
                    tally: SweepTally::of(statuses),
                    record,
                };
                if status.is_none_or(|s| entry.status() == s) {
                    out.push(entry);
                }
            }
            Ok(out)
        })
    }

    fn counts(&self) -> Result<Counts, StoreError> {
        self.read(|tx| {
            let t = tx.open_table(COUNTS).map_err(backend)?;
            let get = |k: &str| -> Result<u64, StoreError> {
                Ok(t.get(k).map_err(backend)?.map_or(0, |v| v.value()))
            };
            let mut c = Counts {
                sweeps: get("sweeps")?,
                ..Counts::default()
            };
            for s in JobStatus::ALL {
                c.jobs.insert(s, get(s.as_str())?);
            }
            Ok(c)
        })
    }

    fn claim(&self, owner: &str, lease: Duration) -> Result<Option<Claim>, StoreError> {
        // Idle workers ask often: answer "nothing" from a read, which
        // costs no commit, when nothing is queued and no lease has expired.
        let claimable = self.read(|tx| {
            let idx = tx.open_table(BY_STATUS).map_err(backend)?;
            if !ids_of(&idx, JobStatus::Queued, ListOrder::Oldest, None, 1)?.is_empty() {
                return Ok(true);
            }
            let t = tx.open_table(JOBS).map_err(backend)?;
            let now = now_ms();
            for id in all_ids_of(&idx, JobStatus::Running)? {
                if let Some(v) = t.get(id.as_str()).map_err(backend)? {
                    if decode::<Row>(&id, v.value())?.lease_until_ms < now {
                        return Ok(true);
                    }
                }
            }
            Ok(false)
        })?;
        if !claimable {
            return Ok(None);
        }
        let owner = owner.to_string();
        self.write_lazy(move |tx| {
            let now = now_ms();
            let (queued, running) = {
                let idx = tx.open_table(BY_STATUS).map_err(backend)?;
                (
                    ids_of(&idx, JobStatus::Queued, ListOrder::Oldest, None, 1)?,
                    all_ids_of(&idx, JobStatus::Running)?,
                )
            };
            // Expired leases first: their jobs are the oldest claimed.
            let mut pick = None;
            for id in running {
                let Some(mut row) = get_row(tx, &id)? else {
                    continue;
                };
                if row.lease_until_ms >= now {
                    continue;
                }
                if row.job.cancel_requested {
                    row.requeue_or_cancel();
                    put_row(tx, Some(JobStatus::Running), &row)?;
                    continue;
                }
                pick = Some(row);
                break;
            }
            if pick.is_none() {
                if let Some(id) = queued.first() {
                    pick = get_row(tx, id)?;
                }
            }
            let Some(mut row) = pick else {
                return Ok(None);
            };
            let before = row.job.status;
            row.claim(owner, now + lease.as_millis() as u64);
            put_row(tx, Some(before), &row)?;
            Ok(Some(Claim {
                job: row.job,
                attempt: row.attempt,
            }))
        })
    }

    fn heartbeat(
        &self,
        token: Held,
        progress: Progress,
        lease: Duration,
    ) -> Result<Beat, StoreError> {
        let (id, attempt) = (token.id.to_string(), token.attempt);
        let beat = self.write_lazy(move |tx| {
            let Some(mut row) = held(tx, &id, attempt)? else {
                return Ok(Beat {
                    held: false,
                    cancel_requested: false,
                });
            };
            row.lease_until_ms = now_ms() + lease.as_millis() as u64;
            row.job.progress = progress;
            put_row(tx, Some(JobStatus::Running), &row)?;
            Ok(Beat {
                held: true,
                cancel_requested: row.job.cancel_requested,
            })
        })?;
        self.signals.changed();
        Ok(beat)
    }

    fn finish(&self, token: Held, job: &JobRecord) -> Result<bool, StoreError> {
        let (id, attempt) = (token.id.to_string(), token.attempt);
        let job = job.clone();
        let done = self.write(move |tx| {
            let Some(mut row) = held(tx, &id, attempt)? else {
                return Ok(false);
            };
            row.finish(job);
            put_row(tx, Some(JobStatus::Running), &row)?;
            Ok(true)
        })?;
        self.signals.changed();
        Ok(done)
    }

    fn release(&self, token: Held) -> Result<bool, StoreError> {
        let (id, attempt) = (token.id.to_string(), token.attempt);
        let released = self.write(move |tx| {
            let Some(mut row) = held(tx, &id, attempt)? else {
                return Ok(false);
            };
            row.requeue_or_cancel();
            put_row(tx, Some(JobStatus::Running), &row)?;
            Ok(true)
        })?;
        self.signals.work();
        Ok(released)
    }

    fn cancel_job(&self, id: &str) -> Result<Option<Cancelled>, StoreError> {
        let key = id.to_string();
        let c = self.write(move |tx| cancel_in(tx, &key))?;
        self.signals.cancel(id);
        Ok(c)
    }

    fn cancel_sweep(&self, id: &str) -> Result<bool, StoreError> {
        let key = id.to_string();
        let flagged = self.write(move |tx| {
            let mut sweep: SweepRecord = {
                let t = tx.open_table(SWEEPS).map_err(backend)?;
                let v = t.get(key.as_str()).map_err(backend)?;
                match v {
                    Some(v) => decode(&key, v.value())?,
                    None => return Ok(None),
                }
            };
            sweep.cancel_requested = true;
            let bytes = serde_json::to_vec(&sweep).map_err(backend)?;
            tx.open_table(SWEEPS)
                .map_err(backend)?
                .insert(key.as_str(), bytes.as_slice())
                .map_err(backend)?;
            let mut running = Vec::new();
            for p in &sweep.points {
                if let Some(c) = cancel_in(tx, &p.job_id)? {
                    if c.before == JobStatus::Running {
                        running.push(p.job_id.clone());
                    }
                }
            }
            Ok(Some(running))
        })?;
        let Some(running) = flagged else {
            return Ok(false);
        };
        for id in running {
            self.signals.cancel(&id);
        }
        self.signals.changed();
        Ok(true)
    }

    fn delete_job(&self, id: &str) -> Result<Deleted, StoreError> {
        let key = id.to_string();
        let d = self.write(move |tx| {
            let Some(row) = get_row(tx, &key)? else {
                return Ok(Deleted::NotFound);
            };
            if let Some(s) = &row.job.sweep_id {
                return Ok(Deleted::InSweep(s.clone()));
            }
            if !row.job.status.is_final() {
                return Ok(Deleted::NotEnded(row.job.status));
            }
            remove_row(tx, &row)?;
            Ok(Deleted::Yes)
        })?;
        self.signals.changed();
        Ok(d)
    }

    fn delete_sweep(&self, id: &str) -> Result<Deleted, StoreError> {
        let key = id.to_string();
        let d = self.write(move |tx| {
            let sweep: SweepRecord = {
                let t = tx.open_table(SWEEPS).map_err(backend)?;
                let v = t.get(key.as_str()).map_err(backend)?;
                match v {
                    Some(v) => decode(&key, v.value())?,
                    None => return Ok(Deleted::NotFound),
                }
            };
            let mut rows = Vec::with_capacity(sweep.points.len());
            for p in &sweep.points {
                rows.extend(get_row(tx, &p.job_id)?);
            }
            let tally = SweepTally::of(rows.iter().map(|r| r.job.status));
            if tally.done < tally.total {
                return Ok(Deleted::NotEnded(tally.status(sweep.cancel_requested)));
            }
            for row in &rows {
                remove_row(tx, row)?;
            }
            tx.open_table(SWEEPS)
                .map_err(backend)?
                .remove(key.as_str())
                .map_err(backend)?;
            bump(tx, "sweeps", -1)?;
            Ok(Deleted::Yes)
        })?;
        self.signals.changed();
        Ok(d)
    }

    fn signals(&self) -> &Arc<Signals> {
        &self.signals
    }

    fn ping(&self) -> Result<(), StoreError> {
        self.read(|tx| tx.open_table(COUNTS).map(|_| ()).map_err(backend))
    }

    fn describe(&self) -> String {
        format!("redb {}", self.path.display())
    }

    fn timings(&self) -> &StoreTimings {
        &self.timings
    }
}
