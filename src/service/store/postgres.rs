//! PostgreSQL behind the same [`Store`] trait, for any number of API and
//! worker processes on any hosts.
//!
//! - Claims lock one row with `FOR UPDATE SKIP LOCKED`, so concurrent
//!   workers never wait for each other nor take the same job.
//! - Leases are timed by the database's clock (`clock_timestamp()`), so
//!   hosts whose clocks disagree still agree on expiry.
//! - Every change that someone may wait for sends `NOTIFY filament`
//!   (`work`, `cancel:ID`, `changed`) inside its transaction; one LISTEN
//!   connection per process turns them into [`Signals`]. Waiters poll too,
//!   so a dropped LISTEN connection costs latency, not correctness.
//! - Results are stored as `bytea`, the exact JSON text the worker wrote
//!   (`jsonb` would re-render numbers, and the API promises the same bytes
//!   as a one-process run).
//! - The schema is versioned: [`MIGRATIONS`] are applied in order at
//!   connect, under an advisory lock, each in its own transaction.
//! - Every operation has a deadline ([`OP_TIMEOUT`]): with the database
//!   gone, callers get [`StoreError::Backend`] (503 on the API; a worker
//!   pauses and retries) instead of hanging; the pool reconnects by itself
//!   when the database is back. A connection whose peer vanished without
//!   closing it (a host or network cut off) is dropped by the kernel within
//!   [`DEAD_PEER`] (TCP user timeout and keepalives), not after TCP's
//!   quarter of an hour of retransmissions, so the pool does not hand it
//!   out again once the network is back.
//! - A password the URL leaves out comes from `PGPASSWORD` or the
//!   password file, as libpq's would ([`super::pgpass`]).
//! - `sslmode=require` in the URL turns on TLS with rustls (server
//!   certificates checked against the Mozilla roots and, when the
//!   `PGSSLROOTCERT` environment variable names a PEM file, its
//!   certificates); otherwise the connection is plain.
//!
//! The trait is synchronous (the service calls it from blocking threads
//! and rayon workers), so the store owns a small tokio runtime and blocks
//! on it.

use super::{
    backend, Beat, Cancelled, Claim, Counts, Created, Deleted, Held, JobsPage, KeyHold, Keyed,
    ListOrder, NewWork, Row, Signals, Store, StoreError, Submitted, SweepEntry,
};
use crate::service::model::{JobRecord, JobStatus, Progress, SweepRecord, SweepTally};
use deadpool_postgres::GenericClient;
use deadpool_postgres::{Manager, ManagerConfig, Pool, RecyclingMethod};
use std::future::Future;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;
use tokio_postgres::config::SslMode;
use tokio_postgres::types::ToSql;
use tokio_postgres::{AsyncMessage, NoTls};

/// Deadline of one store operation, connection included.
pub const OP_TIMEOUT: Duration = Duration::from_secs(5);

/// How long a connection may go with data unacknowledged (or, idle,
/// without an answer to keepalive probes) before the kernel closes it.
pub const DEAD_PEER: Duration = Duration::from_secs(10);

/// Deadline of a readiness round-trip (`/readyz`): shorter than a
/// container healthcheck's usual 3 s timeout.
const PING_TIMEOUT: Duration = Duration::from_secs(2);

/// The database's clock in milliseconds since the epoch.
const NOW_MS: &str = "(extract(epoch from clock_timestamp()) * 1000)::bigint";

/// An arbitrary key of the advisory lock that serialises migrations.
const MIGRATION_LOCK: i64 = 0x0f11_a3e7_0001;

/// The schema, one entry per version; never edit an applied one, add one.
pub const MIGRATIONS: &[(i32, &str)] = &[
    (
        1,
        "CREATE TABLE jobs (
        id text PRIMARY KEY,
        status text NOT NULL,
        sweep_id text,
        attempt integer NOT NULL DEFAULT 0,
        lease_until_ms bigint NOT NULL DEFAULT 0,
        row_json bytea NOT NULL,
        result bytea
    );
    CREATE INDEX jobs_status_id ON jobs (status, id);
    CREATE TABLE sweeps (id text PRIMARY KEY, record bytea NOT NULL);",
    ),
    // Listing sweeps counts each one's points by status.
    (2, "CREATE INDEX jobs_sweep_id ON jobs (sweep_id, status);"),
    (
        3,
        "CREATE TABLE idempotency_keys (
        key text PRIMARY KEY,
        body_hash text NOT NULL,
        resource_id text NOT NULL,
        created_ms bigint NOT NULL
    );
    CREATE INDEX idempotency_keys_created ON idempotency_keys (created_ms);",
    ),
];

/// Jobs in id order after $1 (empty: from the oldest), of status $2
/// (NULL: any), at most $3.
const LIST_JOBS: &str = "SELECT id, row_json FROM jobs \
     WHERE id > $1 AND ($2::text IS NULL OR status = $2) \
     ORDER BY id LIMIT $3";

/// Jobs newest first before $1 (empty: from the newest), of status $2
/// (NULL: any), at most $3.
const LIST_JOBS_NEWEST: &str = "SELECT id, row_json FROM jobs \
     WHERE ($1 = '' OR id < $1) AND ($2::text IS NULL OR status = $2) \
     ORDER BY id DESC LIMIT $3";

/// Sweeps newest first before $1 (empty: from the newest), with their
/// points counted by status and the derived status computed as
/// [`SweepTally::status`] does, filtered by $2 (NULL: any), at most $3.
/// The sweep's cancel flag lives in its record's JSON.
const LIST_SWEEPS: &str = "
    WITH t AS (
        SELECT s.id, s.record,
               coalesce(convert_from(s.record, 'UTF8')::jsonb->>'cancel_requested', '') = 'true'
                   AS cancel_requested,
               count(j.id) AS total,
               count(j.id) FILTER (WHERE j.status = 'queued') AS queued,
               count(j.id) FILTER (WHERE j.status = 'succeeded') AS succeeded,
               count(j.id) FILTER (WHERE j.status = 'failed') AS failed,
               count(j.id) FILTER (WHERE j.status IN ('succeeded', 'failed', 'cancelled'))
                   AS done
        FROM sweeps s LEFT JOIN jobs j ON j.sweep_id = s.id
        WHERE $1 = '' OR s.id < $1
        GROUP BY s.id, s.record
    ), d AS (
        SELECT *, CASE
            WHEN succeeded = total THEN 'succeeded'
            WHEN done = total THEN
                CASE WHEN NOT cancel_requested AND failed > 0 THEN 'failed' ELSE 'cancelled' END
            WHEN queued = total THEN 'queued'
            ELSE 'running' END AS status
        FROM t
    )
    SELECT id, record, total, queued, succeeded, failed, done FROM d
    WHERE $2::text IS NULL OR status = $2
    ORDER BY id DESC LIMIT $3";

/// The PostgreSQL store.
pub struct PgStore {
    rt: Option<tokio::runtime::Runtime>,
    pool: Pool,
    signals: Arc<Signals>,
    name: String,
    timings: crate::service::telemetry::StoreTimings,
}

/// A backend error with its causes: tokio-postgres says only "db error",
/// the server's reason ("password authentication failed for user ...")
/// is its source.
fn pg(e: impl std::error::Error) -> StoreError {
    pg_said(with_causes(&e))
}

/// `e: its source: the source's source: ...`.
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(&format!(": {c}"));
        cause = c.source();
    }
    text
}

/// A backend failure this module describes itself.
fn pg_said(text: String) -> StoreError {
    StoreError::Backend(format!("postgres: {text}"))
}

fn encode<T: serde::Serialize>(v: &T) -> Result<Vec<u8>, StoreError> {
    serde_json::to_vec(v).map_err(backend)
}

fn decode<T: serde::de::DeserializeOwned>(key: &str, bytes: &[u8]) -> Result<T, StoreError> {
    serde_json::from_slice(bytes).map_err(|e| StoreError::Corrupt {
        key: key.to_string(),
        cause: e.to_string(),
    })
}

/// TLS as the URL asks: rustls for `sslmode=require`, none otherwise.
enum Tls {
    Plain,
    Rustls(tokio_postgres_rustls::MakeRustlsConnect),
}

fn rustls_config() -> Result<tokio_postgres_rustls::MakeRustlsConnect, StoreError> {
    let mut roots = rustls::RootCertStore::empty();
    roots.extend(webpki_roots::TLS_SERVER_ROOTS.iter().cloned());
    if let Ok(path) = std::env::var("PGSSLROOTCERT") {
        use rustls::pki_types::pem::PemObject;
        let certs = rustls::pki_types::CertificateDer::pem_file_iter(&path)
            .map_err(|e| pg_said(format!("PGSSLROOTCERT {path}: {e}")))?;
        for c in certs {
            let c = c.map_err(|e| pg_said(format!("PGSSLROOTCERT {path}: {e}")))?;
            roots
                .add(c)
                .map_err(|e| pg_said(format!("PGSSLROOTCERT {path}: {e}")))?;
        }
    }
    #[allow(deprecated)] // its replacement needs aws-lc-rs, a C build
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let config = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .map_err(pg)?
        .with_root_certificates(roots)
        .with_no_client_auth();
    Ok(tokio_postgres_rustls::MakeRustlsConnect::new(config))
}

impl PgStore {
    /// Connects to `url`, applies the migrations not yet applied and starts
    /// listening for notifications.
    pub fn connect(url: &str) -> Result<Self, StoreError> {
        let mut config = tokio_postgres::Config::from_str(url).map_err(pg)?;
        super::pgpass::fill(&mut config);
        config.connect_timeout(OP_TIMEOUT);
        config
            .tcp_user_timeout(DEAD_PEER)
            .keepalives(true)
            .keepalives_idle(DEAD_PEER / 2)
            .keepalives_interval(Duration::from_secs(1))
            .keepalives_retries(5);
        config.application_name("filament");
        let tls = if config.get_ssl_mode() == SslMode::Require {
            Tls::Rustls(rustls_config()?)
        } else {
            config.ssl_mode(SslMode::Disable);
            Tls::Plain
        };
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("filament-pg")
            .enable_all()
            .build()
            .map_err(backend)?;
        let mgr_config = ManagerConfig {
            recycling_method: RecyclingMethod::Fast,
        };
        let manager = match &tls {
            Tls::Plain => Manager::from_config(config.clone(), NoTls, mgr_config),
            Tls::Rustls(t) => Manager::from_config(config.clone(), t.clone(), mgr_config),
        };
        let pool = {
            let _guard = rt.enter();
            Pool::builder(manager)
                .max_size(32)
                .runtime(deadpool_postgres::Runtime::Tokio1)
                .wait_timeout(Some(OP_TIMEOUT))
                .create_timeout(Some(OP_TIMEOUT))
                .recycle_timeout(Some(OP_TIMEOUT))
                .build()
                .map_err(pg)?
        };
        let name = format!(
            "postgres {:?}:{:?}/{}",
            config.get_hosts(),
            config.get_ports(),
            config.get_dbname().unwrap_or_default()
        );
        let store = PgStore {
            rt: Some(rt),
            pool,
            signals: Arc::new(Signals::default()),
            name,
            timings: Default::default(),
        };
        store.run(migrate(store.pool.clone()))?;
        let signals = Arc::clone(&store.signals);
        store.handle().spawn(async move {
            match tls {
                Tls::Plain => listen(config, NoTls, signals).await,
                Tls::Rustls(t) => listen(config, t, signals).await,
            }
        });
        Ok(store)
    }

    fn handle(&self) -> &tokio::runtime::Handle {
        // `rt` is only taken in Drop.
        match &self.rt {
            Some(rt) => rt.handle(),
            None => unreachable!("the runtime lives as long as the store"),
        }
    }

    /// Runs one operation on the store's runtime, with its deadline.
    fn run<T>(&self, f: impl Future<Output = Result<T, StoreError>>) -> Result<T, StoreError> {
        self.handle().block_on(async {
            match tokio::time::timeout(OP_TIMEOUT, f).await {
                Ok(r) => r,
                Err(_) => Err(pg_said(format!(
                    "no answer within {} s",
                    OP_TIMEOUT.as_secs()
                ))),
            }
        })
    }

    /// The rows of one statement outside a transaction (a read: each
    /// statement sees a committed state on its own).
    fn query(
        &self,
        sql: &str,
        params: &[&(dyn ToSql + Sync)],
    ) -> Result<Vec<tokio_postgres::Row>, StoreError> {
        self.run(async {
            let c = self.pool.get().await.map_err(pg)?;
            c.query(sql, params).await.map_err(pg)
        })
    }

    /// Runs `f` in one transaction on a pooled connection, then sends the
    /// notifications it noted. They go after the commit, each on its own:
    /// a transaction that notifies takes a database-wide lock at commit,
    /// which would make every commit (and its fsync) wait for the others.
    fn tx<T>(
        &self,
        f: impl for<'a, 'b> FnOnce(
            &'a Tx<'b>,
        ) -> std::pin::Pin<
            Box<dyn Future<Output = Result<T, StoreError>> + Send + 'a>,
        >,
    ) -> Result<T, StoreError> {
        let pool = self.pool.clone();
        let timings = &self.timings;
        let began = std::time::Instant::now();
        // One write as its caller waits for it: the pool, the transaction,
        // the commit and the notifications.
        let out = self.run(async move {
            let mut client = pool.get().await.map_err(pg)?;
            let (out, notes) = {
                let tx = Tx {
                    tx: client.transaction().await.map_err(pg)?,
                    notes: std::sync::Mutex::new(Vec::new()),
                };
                let out = f(&tx).await?;
                let Tx { tx, notes } = tx;
                let committing = std::time::Instant::now();
                tx.commit().await.map_err(pg)?;
                timings.commit(committing.elapsed());
                (out, notes.into_inner().unwrap_or_else(|p| p.into_inner()))
            };
            for payload in notes {
                // A lost notification costs latency only: waiters poll.
                let _ = client
                    .execute("SELECT pg_notify('filament', $1)", &[&payload])
                    .await;
            }
            Ok(out)
        });
        self.timings.write(began.elapsed());
        out
    }
}

impl Drop for PgStore {
    fn drop(&mut self) {
        // Dropping a runtime blocks, which is not allowed inside another
        // runtime (the service may drop its store there).
        if let Some(rt) = self.rt.take() {
            rt.shutdown_background();
        }
    }
}

async fn migrate(pool: Pool) -> Result<(), StoreError> {
    let mut client = pool.get().await.map_err(pg)?;
    client
        .execute("SELECT pg_advisory_lock($1)", &[&MIGRATION_LOCK])
        .await
        .map_err(pg)?;
    let result = async {
        client
            .batch_execute(
                "CREATE TABLE IF NOT EXISTS filament_migrations (
                    version integer PRIMARY KEY,
                    applied_at timestamptz NOT NULL DEFAULT now())",
            )
            .await
            .map_err(pg)?;
        let row = client
            .query_one(
                "SELECT coalesce(max(version), 0) FROM filament_migrations",
                &[],
            )
            .await
            .map_err(pg)?;
        let current: i32 = row.get(0);
        for (version, sql) in MIGRATIONS.iter().filter(|(v, _)| *v > current) {
            let tx = client.transaction().await.map_err(pg)?;
            tx.batch_execute(sql)
                .await
                .map_err(|e| pg_said(format!("migration {version}: {}", with_causes(&e))))?;
            tx.execute(
                "INSERT INTO filament_migrations (version) VALUES ($1)",
                &[version],
            )
            .await
            .map_err(pg)?;
            tx.commit().await.map_err(pg)?;
        }
        Ok(())
    }
    .await;
    let _ = client
        .execute("SELECT pg_advisory_unlock($1)", &[&MIGRATION_LOCK])
        .await;
    result
}

/// Keeps one LISTEN connection open, reconnecting after any failure, and
/// turns notifications into signals.
async fn listen<T>(config: tokio_postgres::Config, tls: T, signals: Arc<Signals>)
where
    T: tokio_postgres::tls::MakeTlsConnect<tokio_postgres::Socket> + Clone + Send + 'static,
    T::Stream: Send + 'static,
{
    use futures_util::StreamExt;
    loop {
        if let Ok((client, mut conn)) = config.connect(tls.clone()).await {
            let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<String>();
            let driver = tokio::spawn(async move {
                let mut messages = futures_util::stream::poll_fn(move |cx| conn.poll_message(cx));
                while let Some(Ok(m)) = messages.next().await {
                    if let AsyncMessage::Notification(n) = m {
                        if tx.send(n.payload().to_string()).is_err() {
                            break;
                        }
                    }
                }
            });
            if client.batch_execute("LISTEN filament").await.is_ok() {
                // Whatever was sent while we were away is lost: look again.
                signals.work();
                while let Some(payload) = rx.recv().await {
                    match payload.split_once(':') {
                        Some(("cancel", id)) => signals.cancel(id),
                        _ if payload == "work" => signals.work(),
                        _ => signals.changed(),
                    }
                }
            }
            driver.abort();
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
    }
}

/// A transaction and the notifications to send once it has committed.
struct Tx<'a> {
    tx: deadpool_postgres::Transaction<'a>,
    notes: std::sync::Mutex<Vec<String>>,
}

impl<'a> std::ops::Deref for Tx<'a> {
    type Target = deadpool_postgres::Transaction<'a>;
    fn deref(&self) -> &Self::Target {
        &self.tx
    }
}

impl Tx<'_> {
    /// Sends `NOTIFY filament, payload` after the commit.
    fn notify(&self, payload: impl Into<String>) {
        self.notes
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(payload.into());
    }
}

/// The row of `id`, locked for this transaction; with `attempt`, only
/// while that claim holds.
async fn locked_row(c: &Tx<'_>, id: &str, attempt: Option<u32>) -> Result<Option<Row>, StoreError> {
    let r = match attempt {
        None => {
            c.query_opt("SELECT row_json FROM jobs WHERE id = $1 FOR UPDATE", &[&id])
                .await
        }
        Some(a) => {
            c.query_opt(
                "SELECT row_json FROM jobs WHERE id = $1 AND status = 'running' AND attempt = $2 \
                 FOR UPDATE",
                &[&id, &(a as i32)],
            )
            .await
        }
    }
    .map_err(pg)?;
    r.map(|r| decode::<Row>(id, r.get(0))).transpose()
}

/// The sweep `id`, locked for the rest of the transaction.
async fn locked_sweep(c: &Tx<'_>, id: &str) -> Result<Option<SweepRecord>, StoreError> {
    let r = c
        .query_opt("SELECT record FROM sweeps WHERE id = $1 FOR UPDATE", &[&id])
        .await
        .map_err(pg)?;
    r.map(|r| decode(id, r.get(0))).transpose()
}

/// Stores `key` unless a younger entry holds its key, which is returned
/// instead; expired keys are removed on the way. A concurrent submission
/// with the same key waits on the insert for the other to commit, then
/// finds its key.
async fn hold_key(tx: &Tx<'_>, key: &KeyHold) -> Result<Option<Keyed>, StoreError> {
    let ttl_ms = key.ttl.as_millis().min(i64::MAX as u128) as i64;
    let expire = format!("DELETE FROM idempotency_keys WHERE created_ms < {NOW_MS} - $1");
    tx.execute(expire.as_str(), &[&ttl_ms]).await.map_err(pg)?;
    let insert = format!(
        "INSERT INTO idempotency_keys (key, body_hash, resource_id, created_ms) \
         VALUES ($1, $2, $3, {NOW_MS}) ON CONFLICT (key) DO NOTHING"
    );
    let k = &key.keyed;
    let n = tx
        .execute(insert.as_str(), &[&k.key, &k.body_hash, &k.resource_id])
        .await
        .map_err(pg)?;
    if n > 0 {
        return Ok(None);
    }
    let r = tx
        .query_one(
            "SELECT body_hash, resource_id FROM idempotency_keys WHERE key = $1",
            &[&k.key],
        )
        .await
        .map_err(pg)?;
    Ok(Some(Keyed {
        key: k.key.clone(),
        body_hash: r.get(0),
        resource_id: r.get(1),
    }))
}

/// What a write does to a row's lease.
#[derive(Debug, Clone, Copy)]
enum Lease {
    /// No lease (not running, or given back).
    Clear,
    /// As it was (a cancel flag on a running job).
    Keep,
    /// From the database's now on, this long.
    For(Duration),
}

/// Writes a row's record and claim, and its lease as `lease` says (the
/// `lease_until_ms` column is the lease's truth, timed by the database's
/// clock; the record's copy is not used here).
async fn put_row(c: &Tx<'_>, row: &Row, lease: Lease) -> Result<(), StoreError> {
    let mut stored = row.clone();
    let result = stored.job.result.take().map(|r| encode(&r)).transpose()?;
    let bytes = encode(&stored)?;
    // -2 keeps the lease, -1 clears it, n >= 0 runs n ms from now.
    let lease_ms: i64 = match lease {
        Lease::Keep => -2,
        Lease::Clear => -1,
        Lease::For(d) => d.as_millis() as i64,
    };
    let sql = format!(
        "UPDATE jobs SET status = $2, attempt = $3, row_json = $4, \
         result = coalesce($5, result), \
         lease_until_ms = CASE WHEN $6::bigint = -2 THEN lease_until_ms \
                               WHEN $6::bigint < 0 THEN 0 \
                               ELSE {NOW_MS} + $6::bigint END \
         WHERE id = $1"
    );
    c.execute(
        sql.as_str(),
        &[
            &row.job.id,
            &row.job.status.as_str(),
            &(row.attempt as i32),
            &bytes,
            &result,
            &lease_ms,
        ],
    )
    .await
    .map_err(pg)?;
    Ok(())
}

async fn cancel_in(c: &Tx<'_>, id: &str) -> Result<Option<Cancelled>, StoreError> {
    let Some(mut row) = locked_row(c, id, None).await? else {
        return Ok(None);
    };
    let before = row.job.status;
    if row.cancel() {
        // A running job keeps its lease: its worker stops within a cycle
        // and finishes it; nobody else may take it meanwhile.
        let lease = if before == JobStatus::Running {
            Lease::Keep
        } else {
            Lease::Clear
        };
        put_row(c, &row, lease).await?;
        c.notify(format!("cancel:{id}"));
    }
    Ok(Some(Cancelled {
        before,
        job: row.job,
    }))
}

/// A sweep (id, record) and jobs (id, sweep id, row) encoded for insertion.
type Encoded = (
    Option<(String, Vec<u8>)>,
    Vec<(String, Option<String>, Vec<u8>)>,
);

fn encode_create(sweep: Option<&SweepRecord>, jobs: &[JobRecord]) -> Result<Encoded, StoreError> {
    let sweep = sweep
        .map(|s| encode(s).map(|b| (s.id.clone(), b)))
        .transpose()?;
    let rows = jobs
        .iter()
        .map(|j| {
            let row = Row::new(j.clone());
            encode(&row).map(|b| (j.id.clone(), j.sweep_id.clone(), b))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((sweep, rows))
}

/// Inserts a sweep and its jobs, queued, unless the queue would exceed
/// `max_queue`.
async fn create_in(
    tx: &Tx<'_>,
    sweep: Option<&(String, Vec<u8>)>,
    rows: &[(String, Option<String>, Vec<u8>)],
    max_queue: usize,
) -> Result<Created, StoreError> {
    // Not serialised across submissions (that would make every
    // submission wait for the one before it to commit): the
    // limit can be passed by at most the submissions that
    // commit at the same instant.
    let queued: i64 = tx
        .query_one("SELECT count(*) FROM jobs WHERE status = 'queued'", &[])
        .await
        .map_err(pg)?
        .get(0);
    if queued as u64 + rows.len() as u64 > max_queue as u64 {
        return Ok(Created::QueueFull {
            queued: queued as u64,
        });
    }
    let insert = tx
        .prepare_cached(
            "INSERT INTO jobs (id, status, sweep_id, row_json) \
             VALUES ($1, 'queued', $2, $3)",
        )
        .await
        .map_err(pg)?;
    for (id, sweep_id, bytes) in rows {
        tx.execute(&insert, &[id, sweep_id, bytes])
            .await
            .map_err(pg)?;
    }
    if let Some((id, bytes)) = sweep {
        tx.execute(
            "INSERT INTO sweeps (id, record) VALUES ($1, $2)",
            &[id, bytes],
        )
        .await
        .map_err(pg)?;
    }
    tx.notify("work");
    Ok(Created::Yes)
}

/// A list's parameters as SQL takes them: the status's name (NULL: any),
/// the cursor ('' : none) and the limit.
fn page_params(
    status: Option<JobStatus>,
    cursor: Option<&str>,
    limit: usize,
) -> (Option<String>, String, i64) {
    (
        status.map(|s| s.as_str().to_string()),
        cursor.unwrap_or("").to_string(),
        limit.min(i64::MAX as usize) as i64,
    )
}

fn status_of(key: &str, s: &str) -> Result<JobStatus, StoreError> {
    JobStatus::parse(s).ok_or_else(|| StoreError::Corrupt {
        key: key.to_string(),
        cause: format!("unknown status {s}"),
    })
}

impl Store for PgStore {
    fn create(&self, work: NewWork, key: Option<&KeyHold>) -> Result<Submitted, StoreError> {
        let (sweep, rows) = encode_create(work.sweep, work.jobs)?;
        let max_queue = work.max_queue;
        let key = key.cloned();
        self.tx(move |tx| {
            Box::pin(async move {
                if let Some(k) = &key {
                    if let Some(existing) = hold_key(tx, k).await? {
                        return Ok(Submitted::Existing(existing));
                    }
                }
                let created = create_in(tx, sweep.as_ref(), &rows, max_queue).await?;
                if let (Some(k), false) = (&key, created == Created::Yes) {
                    tx.execute(
                        "DELETE FROM idempotency_keys WHERE key = $1",
                        &[&k.keyed.key],
                    )
                    .await
                    .map_err(pg)?;
                }
                Ok(Submitted::New(created))
            })
        })
    }

    fn get_job(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        Ok(self.get_jobs(&[id.to_string()])?.pop())
    }

    fn get_jobs(&self, ids: &[String]) -> Result<Vec<JobRecord>, StoreError> {
        let rows = self.query(
            "SELECT id, row_json, result FROM jobs WHERE id = ANY($1)",
            &[&ids],
        )?;
        let mut by_id = std::collections::HashMap::new();
        for r in rows {
            let id: String = r.get(0);
            let mut job = decode::<Row>(&id, r.get(1))?.job;
            let result: Option<&[u8]> = r.get(2);
            if let Some(b) = result {
                job.result = Some(decode(&id, b)?);
            }
            by_id.insert(id, job);
        }
        Ok(ids.iter().filter_map(|id| by_id.remove(id)).collect())
    }

    fn get_sweep(&self, id: &str) -> Result<Option<SweepRecord>, StoreError> {
        let rows = self.query("SELECT record FROM sweeps WHERE id = $1", &[&id])?;
        rows.first().map(|r| decode(id, r.get(0))).transpose()
    }

    fn list_jobs(&self, page: JobsPage) -> Result<Vec<JobRecord>, StoreError> {
        let query = match page.order {
            ListOrder::Oldest => LIST_JOBS,
            ListOrder::Newest => LIST_JOBS_NEWEST,
        };
        let (status, cursor, limit) = page_params(page.status, page.cursor, page.limit);
        self.query(query, &[&cursor, &status, &limit])?
            .iter()
            .map(|r| {
                let id: &str = r.get(0);
                decode::<Row>(id, r.get(1)).map(|row| row.job)
            })
            .collect()
    }

    fn list_sweeps(
        &self,
        status: Option<JobStatus>,
        before: Option<&str>,
        limit: usize,
    ) -> Result<Vec<SweepEntry>, StoreError> {
        let (status, before, limit) = page_params(status, before, limit);
        self.query(LIST_SWEEPS, &[&before, &status, &limit])?
            .iter()
            .map(|r| {
                let id: &str = r.get(0);
                let n = |i: usize| r.get::<_, i64>(i).max(0) as usize;
                Ok(SweepEntry {
                    record: decode(id, r.get(1))?,
                    tally: SweepTally {
                        total: n(2),
                        queued: n(3),
                        succeeded: n(4),
                        failed: n(5),
                        done: n(6),
                    },
                })
            })
            .collect()
    }

    fn counts(&self) -> Result<Counts, StoreError> {
        let mut counts = Counts::default();
        for r in self.query("SELECT status, count(*) FROM jobs GROUP BY status", &[])? {
            let n: i64 = r.get(1);
            counts.jobs.insert(status_of("counts", r.get(0))?, n as u64);
        }
        let sweeps = self.query("SELECT count(*) FROM sweeps", &[])?;
        let n: i64 = sweeps.first().map_or(0, |r| r.get(0));
        counts.sweeps = n as u64;
        Ok(counts)
    }

    fn claim(&self, owner: &str, lease: Duration) -> Result<Option<Claim>, StoreError> {
        let owner = owner.to_string();
        self.tx(move |tx| {
            Box::pin(async move {
                // Expired leases first (their jobs are the oldest claimed),
                // then the oldest queued job; SKIP LOCKED passes over rows
                // other workers are claiming right now.
                let expired = format!(
                    "SELECT id, row_json FROM jobs WHERE status = 'running' \
                     AND lease_until_ms < {NOW_MS} ORDER BY id LIMIT 1 FOR UPDATE SKIP LOCKED"
                );
                loop {
                    let mut r = tx.query_opt(expired.as_str(), &[]).await.map_err(pg)?;
                    if r.is_none() {
                        r = tx
                            .query_opt(
                                "SELECT id, row_json FROM jobs WHERE status = 'queued' \
                                 ORDER BY id LIMIT 1 FOR UPDATE SKIP LOCKED",
                                &[],
                            )
                            .await
                            .map_err(pg)?;
                    }
                    let Some(r) = r else {
                        return Ok(None);
                    };
                    let id: &str = r.get(0);
                    let mut row = decode::<Row>(id, r.get(1))?;
                    if row.job.status == JobStatus::Running && row.job.cancel_requested {
                        // Its worker is gone and a cancel was asked: end it.
                        row.requeue_or_cancel();
                        put_row(tx, &row, Lease::Clear).await?;
                        continue;
                    }
                    row.claim(owner, 0);
                    put_row(tx, &row, Lease::For(lease)).await?;
                    return Ok(Some(Claim {
                        attempt: row.attempt,
                        job: row.job,
                    }));
                }
            })
        })
    }

    fn heartbeat(
        &self,
        token: Held,
        progress: Progress,
        lease: Duration,
    ) -> Result<Beat, StoreError> {
        let (id, attempt) = (token.id.to_string(), token.attempt);
        self.tx(move |tx| {
            Box::pin(async move {
                let Some(mut row) = locked_row(tx, &id, Some(attempt)).await? else {
                    return Ok(Beat {
                        held: false,
                        cancel_requested: false,
                    });
                };
                row.job.progress = progress;
                put_row(tx, &row, Lease::For(lease)).await?;
                tx.notify("changed");
                Ok(Beat {
                    held: true,
                    cancel_requested: row.job.cancel_requested,
                })
            })
        })
    }

    fn finish(&self, token: Held, job: &JobRecord) -> Result<bool, StoreError> {
        let (id, attempt) = (token.id.to_string(), token.attempt);
        let job = job.clone();
        self.tx(move |tx| {
            Box::pin(async move {
                let Some(mut row) = locked_row(tx, &id, Some(attempt)).await? else {
                    return Ok(false);
                };
                row.finish(job);
                put_row(tx, &row, Lease::Clear).await?;
                tx.notify("changed");
                Ok(true)
            })
        })
    }

    fn release(&self, token: Held) -> Result<bool, StoreError> {
        let (id, attempt) = (token.id.to_string(), token.attempt);
        self.tx(move |tx| {
            Box::pin(async move {
                let Some(mut row) = locked_row(tx, &id, Some(attempt)).await? else {
                    return Ok(false);
                };
                row.requeue_or_cancel();
                put_row(tx, &row, Lease::Clear).await?;
                tx.notify("work");
                Ok(true)
            })
        })
    }

    fn cancel_job(&self, id: &str) -> Result<Option<Cancelled>, StoreError> {
        let id = id.to_string();
        let c = self.tx(move |tx| Box::pin(async move { cancel_in(tx, &id).await }))?;
        if let Some(c) = &c {
            // Our own NOTIFY comes back too, but later: stop it here now.
            self.signals.cancel(&c.job.id);
        }
        Ok(c)
    }

    fn cancel_sweep(&self, id: &str) -> Result<bool, StoreError> {
        let id = id.to_string();
        let points = self.tx(move |tx| {
            Box::pin(async move {
                let Some(mut sweep) = locked_sweep(tx, &id).await? else {
                    return Ok(None);
                };
                sweep.cancel_requested = true;
                tx.execute(
                    "UPDATE sweeps SET record = $2 WHERE id = $1",
                    &[&id, &encode(&sweep)?],
                )
                .await
                .map_err(pg)?;
                let mut ids = Vec::new();
                for p in &sweep.points {
                    cancel_in(tx, &p.job_id).await?;
                    ids.push(p.job_id.clone());
                }
                Ok(Some(ids))
            })
        })?;
        let Some(points) = points else {
            return Ok(false);
        };
        for p in points {
            self.signals.cancel(&p);
        }
        Ok(true)
    }

    fn delete_job(&self, id: &str) -> Result<Deleted, StoreError> {
        let id = id.to_string();
        self.tx(move |tx| {
            Box::pin(async move {
                let Some(row) = locked_row(tx, &id, None).await? else {
                    return Ok(Deleted::NotFound);
                };
                if let Some(s) = &row.job.sweep_id {
                    return Ok(Deleted::InSweep(s.clone()));
                }
                if !row.job.status.is_final() {
                    return Ok(Deleted::NotEnded(row.job.status));
                }
                tx.execute("DELETE FROM jobs WHERE id = $1", &[&id])
                    .await
                    .map_err(pg)?;
                tx.notify("changed");
                Ok(Deleted::Yes)
            })
        })
    }

    fn delete_sweep(&self, id: &str) -> Result<Deleted, StoreError> {
        let id = id.to_string();
        self.tx(move |tx| {
            Box::pin(async move {
                let Some(sweep) = locked_sweep(tx, &id).await? else {
                    return Ok(Deleted::NotFound);
                };
                // Locked, so that no point is claimed between the check
                // and the delete (a claim skips locked rows).
                let rows = tx
                    .query(
                        "SELECT id, status FROM jobs WHERE sweep_id = $1 FOR UPDATE",
                        &[&id],
                    )
                    .await
                    .map_err(pg)?;
                let statuses = rows
                    .iter()
                    .map(|r| status_of(r.get(0), r.get(1)))
                    .collect::<Result<Vec<_>, _>>()?;
                let tally = SweepTally::of(statuses);
                if tally.done < tally.total {
                    return Ok(Deleted::NotEnded(tally.status(sweep.cancel_requested)));
                }
                tx.execute("DELETE FROM jobs WHERE sweep_id = $1", &[&id])
                    .await
                    .map_err(pg)?;
                tx.execute("DELETE FROM sweeps WHERE id = $1", &[&id])
                    .await
                    .map_err(pg)?;
                tx.notify("changed");
                Ok(Deleted::Yes)
            })
        })
    }

    fn ping(&self) -> Result<(), StoreError> {
        self.handle().block_on(async {
            let round_trip = async {
                let c = self.pool.get().await.map_err(pg)?;
                c.simple_query("SELECT 1").await.map_err(pg).map(|_| ())
            };
            match tokio::time::timeout(PING_TIMEOUT, round_trip).await {
                Ok(r) => r,
                Err(_) => Err(pg_said(format!(
                    "no answer within {} s",
                    PING_TIMEOUT.as_secs()
                ))),
            }
        })
    }

    fn signals(&self) -> &Arc<Signals> {
        &self.signals
    }

    fn describe(&self) -> String {
        self.name.clone()
    }

    fn timings(&self) -> &crate::service::telemetry::StoreTimings {
        &self.timings
    }
}
