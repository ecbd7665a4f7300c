//! Sweep rows, as JSON objects and as CSV that pandas reads as is.

use crate::service::jobs::SweepView;
use crate::service::model::JobStatus;
use serde_json::{json, Map, Value};

/// Columns of the CSV, in order; every row object uses the same names.
/// New columns go at the end, so that readers by position keep working.
pub const COLUMNS: [&str; 21] = [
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
];

/// The cycle-average columns, from the result's `cycle_averages`.
const AVERAGES: &[&str] = COLUMNS.split_at(7).1.split_at(8).0;

/// The error-estimate columns and the `error_estimate` key each is read from.
const ESTIMATES: [(&str, &str); 4] = [
    ("velocity_error", "velocity"),
    ("power_error", "power"),
    ("efficiency_error", "efficiency"),
    ("reported", "reported"),
];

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
                let result = job.result.as_ref();
                if let Some(c) = result.and_then(|r| r.get("cycle_averages")) {
                    for k in AVERAGES {
                        if let Some(v) = c.get(k) {
                            row.insert((*k).into(), v.clone());
                        }
                    }
                }
                // Absent with `error_estimate: false`: the cells stay empty.
                if let Some(e) = result.and_then(|r| r.get("error_estimate")) {
                    for (col, key) in ESTIMATES {
                        if let Some(v) = e.get(key) {
                            row.insert(col.into(), v.clone());
                        }
                    }
                }
            }
            if let Some(e) = &job.error {
                row.insert("error".into(), json!(format!("{}: {}", e.code, e.message)));
                row.insert("error_code".into(), json!(e.code));
                row.insert("error_message".into(), json!(e.message));
            }
            Value::Object(row)
        })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_quoted_only_when_needed() {
        assert_eq!(cell(None), "");
        assert_eq!(cell(Some(&json!(1.5))), "1.5");
        assert_eq!(cell(Some(&json!("raw"))), "raw");
        assert_eq!(cell(Some(&json!("a, \"b\"\nc"))), "\"a, \"\"b\"\"\nc\"");
    }

    #[test]
    fn averages_are_the_cycle_average_columns() {
        assert_eq!(AVERAGES.first(), Some(&"velocity"));
        assert_eq!(AVERAGES.last(), Some(&"converged"));
    }
}
