//! Durable storage of jobs and sweeps.
//!
//! [`Store`] is the small trait the service needs; [`RedbStore`] keeps
//! everything in one file with redb, chosen because it is pure Rust (no C
//! toolchain in the container build), ACID with crash-safe commits
//! (copy-on-write B-trees, a commit is durable when it returns), and our
//! data is naturally key -> JSON document. A shared server database can be
//! added later behind the same trait.
//!
//! Invariant: a record is written, and committed, before the state it
//! describes is reported to any client.

use crate::service::model::{JobRecord, SweepRecord};
use redb::{Database, ReadableTable, TableDefinition};
use std::path::Path;
use thiserror::Error;

const JOBS: TableDefinition<&str, &[u8]> = TableDefinition::new("jobs");
const SWEEPS: TableDefinition<&str, &[u8]> = TableDefinition::new("sweeps");

#[derive(Debug, Error)]
pub enum StoreError {
    #[error("store: {0}")]
    Backend(String),
    #[error("store: corrupt record {key}: {cause}")]
    Corrupt { key: String, cause: String },
}

fn backend(e: impl std::fmt::Display) -> StoreError {
    StoreError::Backend(e.to_string())
}

/// What the service keeps across restarts.
pub trait Store: Send + Sync {
    fn put_job(&self, job: &JobRecord) -> Result<(), StoreError>;
    /// Writes several jobs in one transaction (a sweep's points).
    fn put_jobs(&self, jobs: &[JobRecord]) -> Result<(), StoreError>;
    fn get_job(&self, id: &str) -> Result<Option<JobRecord>, StoreError>;
    /// Every job, in id order (ids sort by creation time).
    fn list_jobs(&self) -> Result<Vec<JobRecord>, StoreError>;
    fn put_sweep(&self, sweep: &SweepRecord) -> Result<(), StoreError>;
    fn get_sweep(&self, id: &str) -> Result<Option<SweepRecord>, StoreError>;
    fn list_sweeps(&self) -> Result<Vec<SweepRecord>, StoreError>;
}

/// The embedded one-file store.
pub struct RedbStore {
    db: Database,
}

impl RedbStore {
    /// Opens (or creates) `dir/filament.redb`, creating `dir` if needed.
    pub fn open(dir: &Path) -> Result<Self, StoreError> {
        std::fs::create_dir_all(dir).map_err(backend)?;
        let db = Database::create(dir.join("filament.redb")).map_err(backend)?;
        let tx = db.begin_write().map_err(backend)?;
        tx.open_table(JOBS).map_err(backend)?;
        tx.open_table(SWEEPS).map_err(backend)?;
        tx.commit().map_err(backend)?;
        Ok(RedbStore { db })
    }

    fn put<T: serde::Serialize>(
        &self,
        table: TableDefinition<&str, &[u8]>,
        items: &[(&str, &T)],
    ) -> Result<(), StoreError> {
        let tx = self.db.begin_write().map_err(backend)?;
        {
            let mut t = tx.open_table(table).map_err(backend)?;
            for (key, value) in items {
                let bytes = serde_json::to_vec(value).map_err(backend)?;
                t.insert(*key, bytes.as_slice()).map_err(backend)?;
            }
        }
        tx.commit().map_err(backend)
    }

    fn get<T: serde::de::DeserializeOwned>(
        &self,
        table: TableDefinition<&str, &[u8]>,
        key: &str,
    ) -> Result<Option<T>, StoreError> {
        let tx = self.db.begin_read().map_err(backend)?;
        let t = tx.open_table(table).map_err(backend)?;
        match t.get(key).map_err(backend)? {
            Some(v) => decode(key, v.value()).map(Some),
            None => Ok(None),
        }
    }

    fn list<T: serde::de::DeserializeOwned>(
        &self,
        table: TableDefinition<&str, &[u8]>,
    ) -> Result<Vec<T>, StoreError> {
        let tx = self.db.begin_read().map_err(backend)?;
        let t = tx.open_table(table).map_err(backend)?;
        let mut out = Vec::new();
        for item in t.iter().map_err(backend)? {
            let (k, v) = item.map_err(backend)?;
            out.push(decode(k.value(), v.value())?);
        }
        Ok(out)
    }
}

fn decode<T: serde::de::DeserializeOwned>(key: &str, bytes: &[u8]) -> Result<T, StoreError> {
    serde_json::from_slice(bytes).map_err(|e| StoreError::Corrupt {
        key: key.to_string(),
        cause: e.to_string(),
    })
}

impl Store for RedbStore {
    fn put_job(&self, job: &JobRecord) -> Result<(), StoreError> {
        self.put(JOBS, &[(job.id.as_str(), job)])
    }

    fn put_jobs(&self, jobs: &[JobRecord]) -> Result<(), StoreError> {
        let items: Vec<_> = jobs.iter().map(|j| (j.id.as_str(), j)).collect();
        self.put(JOBS, &items)
    }

    fn get_job(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        self.get(JOBS, id)
    }

    fn list_jobs(&self) -> Result<Vec<JobRecord>, StoreError> {
        self.list(JOBS)
    }

    fn put_sweep(&self, sweep: &SweepRecord) -> Result<(), StoreError> {
        self.put(SWEEPS, &[(sweep.id.as_str(), sweep)])
    }

    fn get_sweep(&self, id: &str) -> Result<Option<SweepRecord>, StoreError> {
        self.get(SWEEPS, id)
    }

    fn list_sweeps(&self) -> Result<Vec<SweepRecord>, StoreError> {
        self.list(SWEEPS)
    }
}
