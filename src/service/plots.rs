//! Plots served as SVG: a job's waveform and a sweep's velocity or
//! efficiency, with the linear theory drawn over a sweep in Sp.

use crate::plot::{Axis, Curve, Figure};
use crate::service::error::ApiError;
use crate::service::jobs::SweepView;
use crate::service::model::{JobRecord, JobStatus};
use crate::sim::model::DriveInput;
use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind};
use axum::http::StatusCode;
use serde_json::Value;

const COLORS: [&str; 6] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
];

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

/// The stroboscopic snapshots of a succeeded job that asked for them.
pub fn waveform_svg(rec: &JobRecord) -> Result<String, ApiError> {
    if rec.status != JobStatus::Succeeded {
        return Err(ApiError::conflict(format!(
            "job {} has no result yet (status {})",
            rec.id,
            rec.status.as_str()
        )));
    }
    let w = rec
        .result
        .as_ref()
        .and_then(|r| r.get("waveform"))
        .ok_or_else(|| {
            ApiError::new(
                StatusCode::NOT_FOUND,
                "not_found",
                format!(
                    "job {} did not ask for a waveform (outputs.waveform)",
                    rec.id
                ),
            )
        })?;
    let (xs, ys, phase) = (
        w["x"].as_array().cloned().unwrap_or_default(),
        w["y"].as_array().cloned().unwrap_or_default(),
        numbers(&w["phase"]),
    );
    let mut fig = Figure::new(
        &format!("Waveform of {} over its last cycle", rec.id),
        Axis::linear("x / L"),
        Axis::linear("y / L"),
    )
    .equal_aspect();
    for (k, (x, y)) in xs.iter().zip(&ys).enumerate() {
        let points = numbers(x).into_iter().zip(numbers(y)).collect();
        let name = format!("t = {:.3} T", phase.get(k).copied().unwrap_or_default());
        fig = fig.curve(Curve::line(&name, COLORS[k % COLORS.len()], points));
    }
    Ok(fig.render())
}

/// The first varied field of a sweep, as a row key.
fn varied(view: &SweepView) -> &'static str {
    let v = &view.record.vary;
    ["sp", "amplitude", "max_angle_deg", "drag_ratio"]
        .into_iter()
        .find(|k| v.get(*k).is_some())
        .unwrap_or("sp")
}

/// Linear theory over the sweep's Sp range, when only Sp varies and the
/// drive's amplitude (or end angle) is fixed.
fn theory_curve(view: &SweepView, y: &str, lo: f64, hi: f64) -> Option<Curve> {
    let vary = view.record.vary.as_object()?;
    if vary.len() != 1 || !vary.contains_key("sp") || lo <= 0.0 || hi <= lo {
        return None;
    }
    let base = &view.record.base;
    let ratio = base
        .drag_ratio
        .unwrap_or(crate::sim::model::DEFAULT_DRAG_RATIO);
    let points = (0..=120)
        .filter_map(|k| {
            let sp = lo * (hi / lo).powf(k as f64 / 120.0);
            let (kind, amp) = match &base.drive {
                DriveInput::Heave { amplitude } => (DriveKind::Heave, *amplitude),
                DriveInput::Torque {
                    amplitude: Some(b), ..
                } => (DriveKind::Torque, *b),
                DriveInput::Torque {
                    max_angle_deg: Some(d),
                    ..
                } => (DriveKind::Torque, torque_for_angle(sp, *d).ok()?),
                DriveInput::Torque { .. } => return None,
            };
            let t = linear_theory(kind, sp, amp, ratio).ok()?;
            Some((
                sp,
                if y == "velocity" {
                    t.velocity
                } else {
                    t.efficiency
                },
            ))
        })
        .collect();
    Some(Curve::dashed("linear theory", "#7f7f7f", points))
}

/// Velocity or efficiency of a sweep's succeeded points against the
/// first varied field.
pub fn sweep_svg(view: &SweepView, y: &str) -> Result<String, ApiError> {
    if y != "velocity" && y != "efficiency" {
        return Err(ApiError::bad_parameter(
            "y",
            format!("must be velocity or efficiency; got {y}"),
        ));
    }
    let x = varied(view);
    let rows = crate::service::csv::sweep_rows(view);
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.get(x)?.as_f64()?, r.get(y)?.as_f64()?)))
        .collect();
    let (lo, hi) = points
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let log_x = x == "sp" && lo > 0.0 && hi / lo >= 10.0;
    let x_axis = if log_x { Axis::log(x) } else { Axis::linear(x) };
    let unit = if y == "velocity" {
        "velocity (lengths per cycle)"
    } else {
        "efficiency"
    };
    let mut fig = Figure::new(
        &format!("Sweep {}: {y} against {x}", view.record.id),
        x_axis,
        Axis::linear(unit),
    )
    .curve(Curve::line_markers("simulation", COLORS[0], points));
    if let Some(t) = theory_curve(view, y, lo, hi) {
        fig = fig.curve(t);
    }
    Ok(fig.render())
}
