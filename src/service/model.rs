//! The service's records: jobs and sweeps as stored and as shown.

use crate::provenance::now_rfc3339;
use crate::service::sweep::VaryInput;
use crate::sim::model::HydrodynamicsModel;
use crate::sim::{Estimated, SpecInput};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobStatus {
    pub const ALL: [JobStatus; 5] = [
        JobStatus::Queued,
        JobStatus::Running,
        JobStatus::Succeeded,
        JobStatus::Failed,
        JobStatus::Cancelled,
    ];

    /// Whether the job has ended and will not change again.
    pub fn is_final(self) -> bool {
        matches!(
            self,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Cancelled
        )
    }

    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Cancelled => "cancelled",
        }
    }

    pub fn parse(s: &str) -> Option<JobStatus> {
        JobStatus::ALL.into_iter().find(|st| st.as_str() == s)
    }
}

/// A sweep's points counted by status: what its derived status and
/// progress come from. Both stores and [`crate::service::jobs::SweepView`]
/// use it, so that a listed sweep and a fetched one agree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SweepTally {
    pub total: usize,
    pub queued: usize,
    pub succeeded: usize,
    pub failed: usize,
    /// Succeeded, failed or cancelled.
    pub done: usize,
}

impl SweepTally {
    pub fn of(statuses: impl IntoIterator<Item = JobStatus>) -> SweepTally {
        let mut t = SweepTally::default();
        for s in statuses {
            t.total += 1;
            t.queued += usize::from(s == JobStatus::Queued);
            t.succeeded += usize::from(s == JobStatus::Succeeded);
            t.failed += usize::from(s == JobStatus::Failed);
            t.done += usize::from(s.is_final());
        }
        t
    }

    /// The sweep's status: succeeded when every point did; once every
    /// point has ended, cancelled after a sweep cancel, else failed if one
    /// failed, else cancelled; queued until a point starts; else running.
    pub fn status(&self, cancel_requested: bool) -> JobStatus {
        if self.succeeded == self.total {
            JobStatus::Succeeded
        } else if self.done == self.total {
            if !cancel_requested && self.failed > 0 {
                JobStatus::Failed
            } else {
                JobStatus::Cancelled
            }
        } else if self.queued == self.total {
            JobStatus::Queued
        } else {
            JobStatus::Running
        }
    }
}

/// How far a job has come.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Progress {
    /// cycles_done / max_cycles (1 when finished).
    pub fraction: f64,
    pub cycles_done: usize,
    pub max_cycles: usize,
}

/// Why a job failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobError {
    pub code: String,
    pub message: String,
    /// Simulated time of a numerical failure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
}

/// A job as stored: the spec as submitted, its state and its result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobRecord {
    pub id: String,
    pub status: JobStatus,
    pub progress: Progress,
    pub created_at: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub started_at: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finished_at: Option<String>,
    pub spec: SpecInput,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep_id: Option<String>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub cancel_requested: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<Estimated>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<JobError>,
}

impl JobRecord {
    pub fn new(spec: SpecInput, max_cycles: usize, sweep_id: Option<String>) -> Self {
        JobRecord {
            id: new_id("job-"),
            status: JobStatus::Queued,
            progress: Progress {
                fraction: 0.0,
                cycles_done: 0,
                max_cycles,
            },
            created_at: now_rfc3339(),
            started_at: None,
            finished_at: None,
            spec,
            sweep_id,
            cancel_requested: false,
            result: None,
            error: None,
        }
    }

    /// The job without its spec and result (for events).
    pub fn summary(&self) -> Result<serde_json::Value, serde_json::Error> {
        self.without(&["spec", "result"])
    }

    /// The job with its spec but without its result (for lists: the spec
    /// says what a job is, the result can be megabytes).
    pub fn list_entry(&self) -> Result<serde_json::Value, serde_json::Error> {
        self.without(&["result"])
    }

    fn without(&self, keys: &[&str]) -> Result<serde_json::Value, serde_json::Error> {
        let mut v = serde_json::to_value(self)?;
        if let Some(o) = v.as_object_mut() {
            for k in keys {
                o.remove(*k);
            }
        }
        Ok(v)
    }
}

/// One point of a sweep: its job and the values varied there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    pub job_id: String,
    pub sp: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angle_deg: Option<f64>,
    /// The local drag ratio, or for RPY the local counterpart's gamma(a).
    pub drag_ratio: f64,
    /// The drag law the point ran: `local` or `rpy` (sweeps stored before
    /// RPY existed read as `local`).
    #[serde(default)]
    pub model: HydrodynamicsModel,
    /// The RPY beads' radius a / L; absent for local drag.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
}

/// A sweep as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRecord {
    pub id: String,
    pub created_at: String,
    pub base: SpecInput,
    pub vary: VaryInput,
    pub points: Vec<SweepPoint>,
    #[serde(default)]
    pub cancel_requested: bool,
}

/// A new id: the prefix and a UUID v7 in hex (48 bits of milliseconds
/// since the epoch, then a counter and random bits), so ids sort by
/// creation time and are unique across processes and hosts.
pub fn new_id(prefix: &str) -> String {
    format!("{prefix}{}", uuid::Uuid::now_v7().simple())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_unique_and_ordered() {
        let ids: Vec<String> = (0..1000).map(|_| new_id("job-")).collect();
        for w in ids.windows(2) {
            assert!(w[0] < w[1], "{} !< {}", w[0], w[1]);
        }
    }

    #[test]
    fn status_round_trips() {
        for s in JobStatus::ALL {
            assert_eq!(JobStatus::parse(s.as_str()), Some(s));
        }
        assert!(JobStatus::parse("done").is_none());
    }
}
