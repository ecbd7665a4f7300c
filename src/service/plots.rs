//! Plots served as SVG, for a lab notebook: a job's waveform (snapshots
//! coloured by phase on a sequential map, with a colour bar, equal aspect)
//! and a sweep's velocity or efficiency with error bars from each point's
//! error estimate and the linear theory dashed over a sweep in Sp.
//!
//! Every title names the scene (drive, amplitude or end angle, Sp, drag
//! ratio, resolution), every axis its quantity and unit (docs/model.md);
//! a sweep with no succeeded point says so instead of drawing empty axes.
//! The x axis has the sweep's own scale ([`log_axis`]), and a point whose
//! value is reported raw (not extrapolated) is a larger hollow marker,
//! named in the key, as on the browser page.

use crate::plot::{viridis, Axis, ColorBar, Curve, Figure};
use crate::service::csv::SweepRow;
use crate::service::error::{ApiError, ErrorCode};
use crate::service::jobs::SweepView;
use crate::service::model::{JobRecord, JobStatus};
use crate::service::sweep::{RangeInput, Scale, VaryInput};
use crate::sim::estimate::Reported;
use crate::sim::model::{DriveInput, HydrodynamicsModel};
use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind};
use crate::sim::SpecInput;

const COLORS: [&str; 6] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
];

/// What a sweep plot shows on y (`?y=`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plotted {
    Velocity,
    Efficiency,
}

impl Plotted {
    /// The `y` query parameter.
    pub fn parse(y: &str) -> Result<Plotted, ApiError> {
        match y {
            "velocity" => Ok(Plotted::Velocity),
            "efficiency" => Ok(Plotted::Efficiency),
            _ => Err(ApiError::bad_parameter(
                "y",
                format!("must be velocity or efficiency; got {y}"),
            )),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Plotted::Velocity => "velocity",
            Plotted::Efficiency => "efficiency",
        }
    }

    /// The value and its estimated error in a row, when the point succeeded.
    fn of(self, row: &SweepRow) -> Option<(f64, Option<f64>)> {
        let c = row.averages.as_ref()?;
        Some(match self {
            Plotted::Velocity => (c.velocity, row.estimate.map(|e| e.velocity_error)),
            Plotted::Efficiency => (c.efficiency, row.estimate.map(|e| e.efficiency_error)),
        })
    }
}

/// A field a sweep varies, first in this order on the x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Varied {
    Sp,
    Amplitude,
    MaxAngleDeg,
    DragRatio,
    Radius,
}

impl Varied {
    /// The first varied field of a sweep (Sp when none is).
    fn first(vary: &VaryInput) -> Varied {
        if vary.sp.is_some() {
            Varied::Sp
        } else if vary.amplitude.is_some() {
            Varied::Amplitude
        } else if vary.max_angle_deg.is_some() {
            Varied::MaxAngleDeg
        } else if vary.drag_ratio.is_some() {
            Varied::DragRatio
        } else if vary.radius.is_some() {
            Varied::Radius
        } else {
            Varied::Sp
        }
    }

    /// The field's name in a row and in a spec.
    fn key(self) -> &'static str {
        match self {
            Varied::Sp => "sp",
            Varied::Amplitude => "amplitude",
            Varied::MaxAngleDeg => "max_angle_deg",
            Varied::DragRatio => "drag_ratio",
            Varied::Radius => "radius",
        }
    }

    /// The field's range in a sweep's `vary`.
    fn range(self, vary: &VaryInput) -> Option<&RangeInput> {
        match self {
            Varied::Sp => vary.sp.as_ref(),
            Varied::Amplitude => vary.amplitude.as_ref(),
            Varied::MaxAngleDeg => vary.max_angle_deg.as_ref(),
            Varied::DragRatio => vary.drag_ratio.as_ref(),
            Varied::Radius => vary.radius.as_ref(),
        }
    }

    fn of(self, row: &SweepRow) -> Option<f64> {
        match self {
            Varied::Sp => Some(row.point.sp),
            Varied::Amplitude => row.point.amplitude,
            Varied::MaxAngleDeg => row.point.max_angle_deg,
            Varied::DragRatio => Some(row.point.drag_ratio),
            Varied::Radius => row.point.radius,
        }
    }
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
    let (spec, w) = rec
        .result
        .as_ref()
        .and_then(|r| Some((&r.run.spec, r.run.waveform.as_ref()?)))
        .ok_or_else(|| {
            ApiError::new(
                ErrorCode::NotFound,
                format!(
                    "job {} did not ask for a waveform (outputs.waveform)",
                    rec.id
                ),
            )
        })?;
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
    for (k, (x, y)) in w.x.iter().zip(&w.y).enumerate() {
        let points = x.iter().copied().zip(y.iter().copied()).collect();
        let p = w.phase.get(k).copied().unwrap_or_default();
        let name = format!("t = {p:.3} T");
        fig = fig.curve(Curve::line(&name, viridis(p), points).unlisted());
    }
    Ok(fig.render())
}

/// The scene of a spec as run, for a title: drive and amplitude or end
/// angle, Sp, drag ratio and resolution, leaving out the field `omit`
/// (a sweep's varied one); `resolution` overrides the spec's beads and
/// steps per cycle (a sweep's range).
fn scene(spec: &SpecInput, omit: &str, resolution: Option<String>) -> String {
    let kept = |v: Option<f64>, name: &str| v.filter(|_| omit != name);
    let drive = match &spec.drive {
        DriveInput::Heave { amplitude } => match kept(Some(*amplitude), "amplitude") {
            Some(a) => format!("heave h0 = {a} L"),
            None => "heave".to_string(),
        },
        DriveInput::Torque {
            amplitude,
            max_angle_deg,
        } => match (
            kept(*max_angle_deg, "max_angle_deg"),
            kept(*amplitude, "amplitude"),
        ) {
            (Some(a), _) => format!("torque, end angle {a}°"),
            (None, Some(b)) => format!("torque B = {b} k/L"),
            _ => "torque".to_string(),
        },
    };
    let mut parts = vec![drive];
    parts.extend(kept(spec.sp, "sp").map(|v| format!("Sp {v}")));
    parts.extend(kept(spec.drag_ratio, "drag_ratio").map(|v| format!("drag ratio {v}")));
    if let Some(h) = spec
        .hydrodynamics
        .as_ref()
        .filter(|h| h.model == HydrodynamicsModel::Rpy)
    {
        parts.push(match kept(h.radius, "radius") {
            Some(a) => format!("RPY a = {a} L"),
            None => "RPY".to_string(),
        });
    }
    parts.extend(resolution.or_else(|| {
        Some(format!(
            "{} beads, {} steps/cycle",
            spec.beads?, spec.steps_per_cycle?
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

/// Whether the x axis of a sweep is logarithmic: a range's own scale; for
/// a list of values, log when they are positive and either evenly spaced
/// on a log scale (a constant ratio, like 1, 2, 4, 8) or, not evenly
/// spaced on a linear one, span a factor of 10 or more (like 1, 2, 5, 10,
/// 20); else linear.
fn log_axis(range: Option<&RangeInput>, values: &[f64]) -> bool {
    match range {
        Some(RangeInput::Span(span)) => span.scale == Scale::Log,
        _ => {
            let mut v: Vec<f64> = values.to_vec();
            v.sort_by(f64::total_cmp);
            v.dedup();
            if v.len() < 2 || v[0] <= 0.0 {
                return false;
            }
            let even = |gap: fn(&[f64]) -> f64| {
                let first = gap(&v[..2]);
                v.windows(2).all(|w| (gap(w) / first - 1.0).abs() < 1e-6)
            };
            let evenly_linear = even(|w| w[1] - w[0]);
            let evenly_log = v.len() >= 3 && even(|w| (w[1] / w[0]).ln());
            let wide = v[v.len() - 1] / v[0] >= 10.0;
            evenly_log || (wide && !evenly_linear)
        }
    }
}

/// A varied field's name in a title.
fn x_name(field: &str) -> &str {
    match field {
        "sp" => "Sp",
        "max_angle_deg" => "end angle",
        "drag_ratio" => "drag ratio",
        "radius" => "RPY radius",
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
        "radius" => "RPY bead radius a / L (dimensionless)",
        _ => "value",
    }
}

/// Linear theory over the sweep's Sp range, when only Sp varies and the
/// drive's amplitude (or end angle) is fixed. The theory is local drag's:
/// an RPY sweep has none.
fn theory_curve(view: &SweepView, y: Plotted, lo: f64, hi: f64) -> Option<Curve> {
    let only_sp = VaryInput {
        sp: view.record.vary.sp.clone(),
        ..VaryInput::default()
    };
    let rpy =
        view.record.base.hydrodynamics.as_ref().map(|h| h.model) == Some(HydrodynamicsModel::Rpy);
    if view.record.vary.sp.is_none() || view.record.vary != only_sp || rpy || lo <= 0.0 || hi <= lo
    {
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
                match y {
                    Plotted::Velocity => t.velocity,
                    Plotted::Efficiency => t.efficiency,
                },
            ))
        })
        .collect();
    Some(Curve::dashed("linear theory", "#7f7f7f", points))
}

/// Velocity or efficiency of a sweep's succeeded points against the
/// first varied field; the error bar of a point is the estimated error of
/// the value its cycle averages report (extrapolated or raw, as
/// `error_estimate.reported` says; the estimate's totals are of those).
pub fn sweep_svg(view: &SweepView, y: &str) -> Result<String, ApiError> {
    let plotted = Plotted::parse(y)?;
    let y = plotted.name();
    let varied = Varied::first(&view.record.vary);
    let x = varied.key();
    let rows = crate::service::csv::sweep_rows(view);
    let mut points = Vec::new();
    let mut errors = Vec::new();
    let mut raw = Vec::new();
    for r in &rows {
        let (Some((value, error)), Some(x)) = (plotted.of(r), varied.of(r)) else {
            continue;
        };
        points.push((x, value));
        errors.push(error.unwrap_or(f64::NAN));
        raw.push(r.estimate.is_some_and(|e| e.reported == Reported::Raw));
    }
    let succeeded: Vec<&SpecInput> = view
        .jobs
        .iter()
        .filter(|j| j.status == JobStatus::Succeeded)
        .filter_map(|j| Some(&j.result.as_ref()?.run.spec))
        .collect();
    let Some(first) = succeeded.first().filter(|_| !points.is_empty()) else {
        let fig = Figure::new(
            &format!("Sweep {}: {y} against {}", view.record.id, x_name(x)),
            Axis::linear(x),
            Axis::linear(y),
        )
        .message("no successful point to plot");
        return Ok(fig.render());
    };
    let beads: Vec<f64> = succeeded
        .iter()
        .filter_map(|s| s.beads)
        .map(|b| b as f64)
        .collect();
    let steps: Vec<f64> = succeeded
        .iter()
        .filter_map(|s| s.steps_per_cycle)
        .map(|n| n as f64)
        .collect();
    let resolution = match (span(&beads), span(&steps)) {
        (Some(b), Some(n)) => Some(format!("{b} beads, {n} steps/cycle")),
        _ => None,
    };
    let torque = matches!(first.drive, DriveInput::Torque { .. });
    let (lo, hi) = points
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let xs: Vec<f64> = points.iter().map(|p| p.0).collect();
    let log_x = lo > 0.0 && hi > lo && log_axis(varied.range(&view.record.vary), &xs);
    let xl = x_label(x, torque);
    let x_axis = if log_x {
        Axis::log(xl)
    } else {
        Axis::linear(xl)
    };
    let unit = match plotted {
        Plotted::Velocity => "velocity (L per cycle)",
        Plotted::Efficiency => "efficiency (dimensionless)",
    };
    let mut fig = Figure::new(
        &format!("{y} against {}: {}", x_name(x), scene(first, x, resolution)),
        x_axis,
        Axis::linear(unit),
    )
    .curve(
        Curve::line_markers("simulation", COLORS[0], points)
            .with_errors(errors)
            .with_hollow(raw, "reported raw (not extrapolated)"),
    );
    if let Some(t) = theory_curve(view, plotted, lo, hi) {
        fig = fig.curve(t);
    }
    Ok(fig.render())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::sweep::Span;

    #[test]
    fn the_x_axis_follows_the_range_and_a_list_by_its_spacing() {
        let span = |scale| {
            RangeInput::Span(Span {
                from: 1.0,
                to: 12.0,
                steps: 12,
                scale,
            })
        };
        let some = |v: &[f64]| log_axis(None, v);
        assert!(!log_axis(Some(&span(Scale::Linear)), &[1.0, 12.0]));
        assert!(log_axis(Some(&span(Scale::Log)), &[1.0, 12.0]));
        // A list: log when evenly spaced on a log scale, or spread over a
        // decade unevenly; linear when evenly spaced, or narrow, or not positive.
        assert!(some(&[1.0, 2.0, 4.0, 8.0]));
        assert!(some(&[1.0, 2.0, 5.0, 10.0, 20.0]));
        assert!(!some(&[
            1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0
        ]));
        assert!(!some(&[1.0, 1.5, 2.5, 3.0]));
        assert!(!some(&[0.0, 1.0, 10.0, 100.0]));
    }
}
