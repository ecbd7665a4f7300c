//! Sweep rows, as JSON objects and as CSV that pandas reads as is.
//!
//! A row is a [`SweepRow`]: the point's varied values and status, then the
//! simulator's own [`CycleAverages`] (flattened) and the totals of its
//! [`ErrorEstimate`], read as typed values from the stored result. The
//! JSON row and the CSV line are both that struct serialised, so a field
//! renamed in the simulator renames the column, and the unit test on
//! [`COLUMNS`] says so instead of leaving the column empty.

use crate::service::error::ApiError;
use crate::service::jobs::SweepView;
use crate::service::model::{JobRecord, JobStatus, SweepPoint};
use crate::sim::estimate::Reported;
use crate::sim::run::CycleAverages;
use serde::Serialize;
use serde_json::Value;

/// Columns of the CSV, in order; every row object uses the same names.
/// New columns go at the end, so that readers by position keep working.
pub const COLUMNS: [&str; 23] = [
    "index",
    "job_id",
    "status",
    "sp",
    "amplitude",
    "max_angle_deg",
    "drag_ratio",
    "velocity",
    "velocity_x",
    "velocity_y",
    "axis_angle",
    "power",
    "efficiency",
    "cycles_run",
    "converged",
    "error_code",
    "error_message",
    "velocity_error",
    "power_error",
    "efficiency_error",
    "reported",
    "model",
    "radius",
];

/// One point of a sweep: what varied, how it ended, and (when it
/// succeeded) its cycle averages and their estimated errors. Absent
/// values are left out of the JSON row (never null) and empty in the CSV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    pub index: usize,
    pub status: JobStatus,
    /// The point's job and the values varied there.
    #[serde(flatten)]
    pub point: SweepPoint,
    #[serde(flatten)]
    pub averages: Option<CycleAverages>,
    /// Why a failed point failed.
    #[serde(flatten)]
    pub failure: Option<RowFailure>,
    /// The error estimate's totals; absent with `error_estimate: false`.
    #[serde(flatten)]
    pub estimate: Option<RowEstimate>,
}

/// A failed point's error, in three columns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RowFailure {
    /// `code: message`, in the JSON rows only (the CSV splits it).
    pub error: String,
    pub error_code: String,
    pub error_message: String,
}

/// The estimated errors of the reported cycle averages, and which they are.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RowEstimate {
    pub velocity_error: f64,
    pub power_error: f64,
    pub efficiency_error: f64,
    pub reported: Reported,
}

impl SweepRow {
    /// The row of point `index`, run as `job`.
    pub fn of(index: usize, p: &SweepPoint, job: &JobRecord) -> SweepRow {
        let result = match job.status {
            JobStatus::Succeeded => job.result.as_ref(),
            _ => None,
        };
        let estimate = result.and_then(|r| r.error_estimate.as_ref());
        SweepRow {
            index,
            status: job.status,
            point: p.clone(),
            averages: result.map(|r| r.run.cycle_averages.clone()),
            failure: job.error.as_ref().map(|e| RowFailure {
                error: format!("{}: {}", e.code, e.message),
                error_code: e.code.clone(),
                error_message: e.message.clone(),
            }),
            estimate: estimate.map(|e| {
                let total = e.total();
                RowEstimate {
                    velocity_error: total.velocity,
                    power_error: total.power,
                    efficiency_error: total.efficiency,
                    reported: e.reported,
                }
            }),
        }
    }
}

/// One row per point, in the sweep's order.
pub fn sweep_rows(view: &SweepView) -> Vec<SweepRow> {
    view.record
        .points
        .iter()
        .zip(&view.jobs)
        .enumerate()
        .map(|(i, (p, job))| SweepRow::of(i, p, job))
        .collect()
}

/// One CSV cell: RFC 4180 quoting when the text needs it (an error
/// message may hold commas, quotes or line breaks; numbers never do).
fn cell(v: Option<&Value>) -> String {
    let text = match v {
        None => return String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(other) => other.to_string(),
    };
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

/// The rows as CSV with a header line. Numbers are written as the JSON
/// rows write them (serde_json's shortest round-trip form).
pub fn sweep_csv(view: &SweepView) -> Result<String, ApiError> {
    let mut out = COLUMNS.join(",");
    out.push('\n');
    for row in sweep_rows(view) {
        let row = serde_json::to_value(&row).map_err(|e| ApiError::encoding(&e))?;
        let cells: Vec<String> = COLUMNS.iter().map(|c| cell(row.get(*c))).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn cells_are_quoted_only_when_needed() {
        assert_eq!(cell(None), "");
        assert_eq!(cell(Some(&json!(1.5))), "1.5");
        assert_eq!(cell(Some(&json!("raw"))), "raw");
        assert_eq!(cell(Some(&json!("a, \"b\"\nc"))), "\"a, \"\"b\"\"\nc\"");
    }

    /// A full row has exactly the CSV's columns (and the JSON-only
    /// `error`): a field renamed in `CycleAverages` or here fails this.
    #[test]
    fn a_full_row_has_exactly_the_columns() {
        let row = SweepRow {
            index: 0,
            status: JobStatus::Succeeded,
            point: SweepPoint {
                job_id: "job-1".into(),
                sp: 4.0,
                amplitude: Some(0.1),
                max_angle_deg: Some(30.0),
                drag_ratio: 1.5,
                model: crate::sim::model::HydrodynamicsModel::Rpy,
                radius: Some(0.03),
            },
            averages: Some(CycleAverages {
                velocity: 1.0,
                velocity_x: 1.0,
                velocity_y: 0.0,
                power: 1.0,
                efficiency: 1.0,
                cycles_run: 3,
                converged: true,
                axis_angle: 0.0,
            }),
            failure: Some(RowFailure {
                error: "e: m".into(),
                error_code: "e".into(),
                error_message: "m".into(),
            }),
            estimate: Some(RowEstimate {
                velocity_error: 0.1,
                power_error: 0.1,
                efficiency_error: 0.1,
                reported: Reported::Extrapolated,
            }),
        };
        let v = serde_json::to_value(&row).expect("a row serialises");
        let mut keys: Vec<&str> = v
            .as_object()
            .expect("an object")
            .keys()
            .map(String::as_str)
            .collect();
        keys.sort_unstable();
        let mut want: Vec<&str> = COLUMNS.iter().copied().chain(["error"]).collect();
        want.sort_unstable();
        assert_eq!(keys, want);
        assert_eq!(v["reported"], json!("extrapolated"));
    }
}
