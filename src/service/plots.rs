//! Plots served as SVG, for a lab notebook: a job's waveform (snapshots
//! coloured by phase on a sequential map, with a colour bar, equal aspect)
//! and a sweep's velocity or efficiency with error bars from each point's
//! error estimate and the linear theory dashed over a sweep in Sp.
//!
//! Every title names the scene (drive, amplitude or end angle, Sp, drag
//! ratio, resolution), every axis its quantity and unit (docs/model.md);
//! a sweep with no succeeded point says so instead of drawing empty axes.

use crate::plot::{viridis, Axis, ColorBar, Curve, Figure};
use crate::service::error::{ApiError, ErrorCode};
use crate::service::jobs::SweepView;
use crate::service::model::{JobRecord, JobStatus};
use crate::sim::model::DriveInput;
use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind};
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
                ErrorCode::NotFound,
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
    let spec = rec.result.as_ref().map_or(&Value::Null, |r| &r["spec"]);
    let mut fig = Figure::new(
        &format!("Waveform over the last cycle: {}", scene(spec, "", None)),
        Axis::linear("x (L)"),
        Axis::linear("y (L)"),
    )
    .equal_aspect()
    .colorbar(ColorBar {
        label: "phase t / T".into(),
        range: (0.0, 1.0),
        color: viridis,
    });
    for (k, (x, y)) in xs.iter().zip(&ys).enumerate() {
        let points = numbers(x).into_iter().zip(numbers(y)).collect();
        let p = phase.get(k).copied().unwrap_or_default();
        let name = format!("t = {p:.3} T");
        fig = fig.curve(Curve::line(&name, viridis(p), points).unlisted());
    }
    Ok(fig.render())
}

/// The scene of a spec as run, for a title: drive and amplitude or end
/// angle, Sp, drag ratio and resolution, leaving out the field `omit`
/// (a sweep's varied one); `resolution` overrides the spec's beads and
/// steps per cycle (a sweep's range).
fn scene(spec: &Value, omit: &str, resolution: Option<String>) -> String {
    let d = &spec["drive"];
    let num = |v: &Value| v.as_f64().map(|x| format!("{x}"));
    let drive = match d["kind"].as_str() {
        Some("heave") => match num(&d["amplitude"]).filter(|_| omit != "amplitude") {
            Some(a) => format!("heave h0 = {a} L"),
            None => "heave".to_string(),
        },
        Some("torque") => match (
            num(&d["max_angle_deg"]).filter(|_| omit != "max_angle_deg"),
            num(&d["amplitude"]).filter(|_| omit != "amplitude"),
        ) {
            (Some(a), _) => format!("torque, end angle {a} deg"),
            (None, Some(b)) => format!("torque B = {b} k/L"),
            _ => "torque".to_string(),
        },
        _ => "drive unknown".to_string(),
    };
    let mut parts = vec![drive];
    if omit != "sp" {
        parts.extend(num(&spec["sp"]).map(|v| format!("Sp {v}")));
    }
    if omit != "drag_ratio" {
        parts.extend(num(&spec["drag_ratio"]).map(|v| format!("drag ratio {v}")));
    }
    parts.extend(resolution.or_else(|| {
        Some(format!(
            "{} beads, {} steps/cycle",
            num(&spec["beads"])?,
            num(&spec["steps_per_cycle"])?
        ))
    }));
    parts.join(", ")
}

/// `a` or `a-b`: the range of the numbers.
fn span(values: &[f64]) -> Option<String> {
    let lo = values.iter().copied().reduce(f64::min)?;
    let hi = values.iter().copied().reduce(f64::max)?;
    Some(if lo == hi {
        format!("{lo}")
    } else {
        format!("{lo}-{hi}")
    })
}

/// A varied field's name in a title.
fn x_name(field: &str) -> &str {
    match field {
        "sp" => "Sp",
        "max_angle_deg" => "end angle",
        "drag_ratio" => "drag ratio",
        other => other,
    }
}

/// The axis label of a varied field, with its unit.
fn x_label(field: &str, torque: bool) -> &'static str {
    match field {
        "sp" => "Sp (Sperm number)",
        "amplitude" if torque => "amplitude B L / k (dimensionless)",
        "amplitude" => "amplitude h0 / L (dimensionless)",
        "max_angle_deg" => "end angle amplitude (degrees)",
        "drag_ratio" => "drag ratio xi_perp / xi_par (dimensionless)",
        _ => "value",
    }
}

/// The half-width of a succeeded job's error bar for `y`: the estimated
/// error of the value its cycle averages report (extrapolated or raw, as
/// `error_estimate.reported` says; the estimate's totals are of those).
fn error_of(job: &JobRecord, y: &str) -> Option<f64> {
    job.result.as_ref()?.get("error_estimate")?.get(y)?.as_f64()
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
    let (points, errors): (Vec<(f64, f64)>, Vec<f64>) = rows
        .iter()
        .zip(&view.jobs)
        .filter_map(|(r, job)| {
            let p = (r.get(x)?.as_f64()?, r.get(y)?.as_f64()?);
            Some((p, error_of(job, y).unwrap_or(f64::NAN)))
        })
        .unzip();
    let succeeded: Vec<&Value> = view
        .jobs
        .iter()
        .filter(|j| j.status == JobStatus::Succeeded)
        .filter_map(|j| j.result.as_ref().map(|r| &r["spec"]))
        .collect();
    let Some(first) = succeeded.first().copied().filter(|_| !points.is_empty()) else {
        let fig = Figure::new(
            &format!("Sweep {}: {y} against {}", view.record.id, x_name(x)),
            Axis::linear(x),
            Axis::linear(y),
        )
        .message("no successful point to plot");
        return Ok(fig.render());
    };
    let field = |k: &str| -> Vec<f64> { succeeded.iter().filter_map(|s| s[k].as_f64()).collect() };
    let resolution = match (span(&field("beads")), span(&field("steps_per_cycle"))) {
        (Some(b), Some(n)) => Some(format!("{b} beads, {n} steps/cycle")),
        _ => None,
    };
    let torque = first["drive"]["kind"].as_str() == Some("torque");
    let (lo, hi) = points
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let log_x = x == "sp" && lo > 0.0 && hi / lo >= 10.0;
    let xl = x_label(x, torque);
    let x_axis = if log_x {
        Axis::log(xl)
    } else {
        Axis::linear(xl)
    };
    let unit = if y == "velocity" {
        "velocity (L per cycle)"
    } else {
        "efficiency (dimensionless)"
    };
    let mut fig = Figure::new(
        &format!("{y} against {}: {}", x_name(x), scene(first, x, resolution)),
        x_axis,
        Axis::linear(unit),
    )
    .curve(Curve::line_markers("simulation", COLORS[0], points).with_errors(errors));
    if let Some(t) = theory_curve(view, y, lo, hi) {
        fig = fig.curve(t);
    }
    Ok(fig.render())
}
