//! Sweep rows, as JSON objects and as CSV that pandas reads as is.

use crate::service::jobs::SweepView;
use crate::service::model::JobStatus;
use serde_json::{json, Map, Value};

/// Columns of the CSV, in order; every row object uses the same names.
pub const COLUMNS: [&str; 15] = [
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
];

/// The cycle-average columns: the tail of [`COLUMNS`].
const AVERAGES: &[&str] = COLUMNS.split_at(7).1;

/// One row per point: varied values, status, and the cycle averages when
/// the point succeeded (absent otherwise, never null).
pub fn sweep_rows(view: &SweepView) -> Vec<Value> {
    view.record
        .points
        .iter()
        .zip(&view.jobs)
        .enumerate()
        .map(|(i, (p, job))| {
            let mut row = Map::new();
            row.insert("index".into(), json!(i));
            row.insert("job_id".into(), json!(p.job_id));
            row.insert("status".into(), json!(job.status));
            row.insert("sp".into(), json!(p.sp));
            if let Some(a) = p.amplitude {
                row.insert("amplitude".into(), json!(a));
            }
            if let Some(a) = p.max_angle_deg {
                row.insert("max_angle_deg".into(), json!(a));
            }
            row.insert("drag_ratio".into(), json!(p.drag_ratio));
            if job.status == JobStatus::Succeeded {
                if let Some(c) = job.result.as_ref().and_then(|r| r.get("cycle_averages")) {
                    for k in AVERAGES {
                        if let Some(v) = c.get(k) {
                            row.insert((*k).into(), v.clone());
                        }
                    }
                }
            }
            if let Some(e) = &job.error {
                row.insert("error".into(), json!(format!("{}: {}", e.code, e.message)));
            }
            Value::Object(row)
        })
        .collect()
}

fn cell(v: Option<&Value>) -> String {
    match v {
        None => String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(other) => other.to_string(),
    }
}

/// The rows as CSV with a header line.
pub fn sweep_csv(view: &SweepView) -> String {
    let mut out = COLUMNS.join(",");
    out.push('\n');
    for row in sweep_rows(view) {
        let cells: Vec<String> = COLUMNS.iter().map(|c| cell(row.get(*c))).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}
