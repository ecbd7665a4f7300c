//! The ten experiments: what each runs (`plan`) and what it reports
//! (`report`: CSV, SVG, table rows). Numbers follow the paper's sections
//! "Results for small deviations" and "Large Angular Deviations".

use super::runner::{Job, Measured, Outcome};
use super::{g, g2, pct, pm, Ctx, Mode, Row, Section, Verdict};
use crate::plot::{Axis, Curve, Figure, Style};
use crate::sim::estimate::MAX_ESTIMATED_BEADS;
use crate::sim::model::{default_beads, default_steps_per_cycle};
use crate::sim::model::{DriveInput, Discretisation, OutputsRequest, Start, WaveformRequest};
use crate::sim::observe::Waveform;
use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind, LinearShape};
use crate::sim::SpecInput;
use nalgebra::Complex;
use std::f64::consts::{PI, SQRT_2};

/// One experiment: the scenes it needs and how it reports them.
pub struct Experiment {
    pub plan: fn(Mode) -> Vec<Job>,
    pub report: fn(&Ctx) -> Result<Section, String>,
}

/// The experiments in the order of the index.
pub fn all() -> Vec<Experiment> {
    vec![
        Experiment {
            plan: plan_waveforms,
            report: report_waveforms,
        },
        Experiment {
            plan: plan_velocity,
            report: report_velocity,
        },
        Experiment {
            plan: |_| Vec::new(),
            report: report_y,
        },
        Experiment {
            plan: plan_drag,
            report: report_drag,
        },
        Experiment {
            plan: plan_large,
            report: report_large,
        },
        Experiment {
            plan: plan_amplitude,
            report: report_amplitude,
        },
        Experiment {
            plan: plan_largewave,
            report: report_largewave,
        },
        Experiment {
            plan: plan_torque,
            report: report_torque,
        },
        Experiment {
            plan: plan_beyond,
            report: report_beyond,
        },
        Experiment {
            plan: plan_actin,
            report: report_actin,
        },
    ]
}

// ---------------------------------------------------------------- scenes

/// The paper's drag ratio.
const GAMMA: f64 = 1.5;
/// The small amplitude of figs. 2 and 3.
const SMALL: f64 = 0.01;
const COLORS: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// Large amplitude at high Sp: the end angle nears 90 degrees and the
/// time-step error grows (10 % at 200 steps per cycle for h0 = 0.5 at
/// Sp 30), so these scenes take four times the steps.
fn hard(h0: f64, sp: f64) -> bool {
    (h0 >= 0.25 && sp >= 12.0) || (h0 >= 0.8 && sp >= 6.0)
}

/// Fewest beads of a quick scene: below about 80 the bead model is not yet
/// in its first-order range (measured at Sp 10, h0 0.01, 100 steps: the
/// observed order in n is 0.50 at 61 beads, 0.68 at 81), and the error
/// estimate then reports the raw values, 4.5 % from the theory there. The
/// count grows as 6 Sp + 21 up to 201 (Sp 30: order 0.45 at 141 beads, raw
/// 6.7 % off; 0.70 at 201, extrapolated within 0.01 %).
const QUICK_MIN_BEADS: usize = 81;

/// (beads, steps per cycle) of a scene. Below Sp 2 the steps follow the
/// implicit integrator's default rule (`model::default_steps_per_cycle`:
/// a step at most half the slowest bending mode's relaxation time, else
/// BDF2 leaves its asymptotic range and the extrapolation is not trusted);
/// the quick mode takes half of it.
fn resolution(mode: Mode, sp: f64, hard: bool) -> (usize, usize) {
    let factor = if hard { 4 } else { 1 };
    let small_sp = default_steps_per_cycle(sp);
    match mode {
        Mode::Quick => (
            ((6.0 * sp).ceil() as usize + 21).clamp(QUICK_MIN_BEADS, 201),
            (100 * factor).max(small_sp / 2),
        ),
        Mode::Full => (
            default_beads(sp).min(MAX_ESTIMATED_BEADS),
            (200 * factor).max(small_sp),
        ),
    }
}

fn spec(
    mode: Mode,
    sp: f64,
    drive: DriveInput,
    ratio: f64,
    hard: bool,
    snaps: Option<usize>,
) -> SpecInput {
    let (beads, steps) = resolution(mode, sp, hard);
    // The paper's own model, whose resolutions `resolution` was tuned for.
    SpecInput {
        drive,
        sp: Some(sp),
        physical: None,
        drag_ratio: Some(ratio),
        beads: Some(beads),
        discretisation: Some(Discretisation::Paper),
        integrator: None,
        steps_per_cycle: Some(steps),
        cycles: None,
        tolerance: None,
        start: Some(Start::Linear),
        mass: None,
        outputs: snaps.map(|snapshots| OutputsRequest {
            waveform: Some(WaveformRequest { snapshots }),
            time_series: None,
        }),
        error_estimate: None,
    }
}

fn heave_with(mode: Mode, sp: f64, h0: f64, ratio: f64, snaps: Option<usize>) -> SpecInput {
    spec(
        mode,
        sp,
        DriveInput::Heave { amplitude: h0 },
        ratio,
        hard(h0, sp),
        snaps,
    )
}

fn heave(mode: Mode, sp: f64, h0: f64) -> SpecInput {
    heave_with(mode, sp, h0, GAMMA, None)
}

fn torque_angle(mode: Mode, sp: f64, deg: f64) -> SpecInput {
    spec(
        mode,
        sp,
        DriveInput::Torque {
            amplitude: None,
            max_angle_deg: Some(deg),
        },
        GAMMA,
        false,
        None,
    )
}

fn torque_b(mode: Mode, sp: f64, b: f64) -> SpecInput {
    spec(
        mode,
        sp,
        DriveInput::Torque {
            amplitude: Some(b),
            max_angle_deg: None,
        },
        GAMMA,
        false,
        None,
    )
}

/// Snapshots per cycle: divides the steps per cycle, so they are equally
/// spaced and the first harmonic comes out exactly.
fn snapshots(mode: Mode) -> usize {
    match mode {
        Mode::Quick => 10,
        Mode::Full => 20,
    }
}

// ---------------------------------------------------------------- helpers

fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a * (b / a).powf(i as f64 / (n - 1) as f64))
        .collect()
}

fn th_heave(sp: f64, h0: f64, ratio: f64) -> Result<crate::sim::theory::TheoryResult, String> {
    linear_theory(DriveKind::Heave, sp, h0, ratio).map_err(|e| e.to_string())
}

/// Log-log slope between two points.
fn slope(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.1 / a.1).ln() / (b.0 / a.0).ln()
}

/// The maximum of y over x: a parabola in ln x through the largest sample
/// and its neighbours (the sample itself at an end of the range).
fn peak(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let k = (0..points.len()).max_by(|&i, &j| points[i].1.total_cmp(&points[j].1))?;
    Some(refine_max(points, k))
}

/// The maximum near sample `k`, by a parabola in ln x through it and its
/// neighbours. A parabola through samples far apart overshoots: only when
/// the neighbours are within a factor 1.6 in x.
fn refine_max(points: &[(f64, f64)], k: usize) -> (f64, f64) {
    if k == 0
        || k + 1 == points.len()
        || points[k].0 / points[k - 1].0 > 1.6
        || points[k + 1].0 / points[k].0 > 1.6
    {
        return points[k];
    }
    let (x0, x1, x2) = (points[k - 1].0.ln(), points[k].0.ln(), points[k + 1].0.ln());
    let (y0, y1, y2) = (points[k - 1].1, points[k].1, points[k + 1].1);
    let d01 = (y1 - y0) / (x1 - x0);
    let d12 = (y2 - y1) / (x2 - x1);
    let a = (d12 - d01) / (x2 - x0);
    if a >= 0.0 {
        return points[k];
    }
    let b = d01 - a * (x0 + x1);
    let xm = (-b / (2.0 * a)).clamp(x0, x2);
    let ym = y1 + d01 * (xm - x1) + a * (xm - x0) * (xm - x1);
    (xm.exp(), ym)
}

/// A sample (x, y).
type Point = (f64, f64);

/// The first interior local maximum of the samples and the first local
/// minimum after it, each refined by a parabola ([`refine_max`]).
fn max_then_min(points: &[Point]) -> (Option<Point>, Option<Point>) {
    let y = |i: usize| points[i].1;
    let interior = 1..points.len().saturating_sub(1);
    let Some(k) = interior
        .clone()
        .find(|&i| y(i) > y(i - 1) && y(i) >= y(i + 1))
    else {
        return (None, None);
    };
    let negated: Vec<(f64, f64)> = points.iter().map(|&(x, v)| (x, -v)).collect();
    let min = interior
        .filter(|&j| j > k && y(j) < y(j - 1) && y(j) <= y(j + 1))
        .map(|j| {
            let (x, v) = refine_max(&negated, j);
            (x, -v)
        })
        .next();
    (Some(refine_max(points, k)), min)
}

/// Successful runs of `xs`, with their x.
fn ok_points<'a>(xs: &[f64], get: impl Fn(f64) -> &'a Outcome) -> Vec<(f64, &'a Measured)> {
    xs.iter()
        .filter_map(|&x| get(x).as_ref().ok().map(|m| (x, m)))
        .collect()
}

fn status(o: &Outcome) -> String {
    match o {
        Ok(m) if m.converged => "ok".into(),
        Ok(m) => format!("not_converged({})", m.cycles_run),
        Err(f) => format!("failed({})", f.code),
    }
}

fn failed_note(xs: &[f64], get: impl Fn(f64) -> String) -> String {
    let bad: Vec<String> = xs
        .iter()
        .map(|&x| (x, get(x)))
        .filter(|(_, s)| s != "ok")
        .map(|(x, s)| format!("{} ({s})", g(x)))
        .collect();
    if bad.is_empty() {
        String::new()
    } else {
        format!(" Runs not used: {}.", bad.join(", "))
    }
}

/// Relative error of a measured velocity.
fn rel_v(m: &Measured) -> f64 {
    m.velocity_err / m.velocity.abs().max(1e-300)
}

fn rel_eta(m: &Measured) -> f64 {
    m.efficiency_err / m.efficiency.abs().max(1e-300)
}

// ------------------------------------------------- 1. waveforms (fig. 2)

const WAVE_SP: [f64; 3] = [2.46, 4.29, 22.61];

fn plan_waveforms(mode: Mode) -> Vec<Job> {
    WAVE_SP
        .iter()
        .map(|&sp| {
            Job::new(
                format!("1 waveform Sp {sp}"),
                heave_with(mode, sp, SMALL, GAMMA, Some(snapshots(mode))),
            )
        })
        .collect()
}

/// Shape measures of a waveform's first harmonic Y1(s) (or of the theory's H(s)).
struct ShapeStats {
    /// Interior minimum of |Y1| / h0 and where.
    min_amp: f64,
    min_at: f64,
    /// Phase change along the filament, unwrapped, radians.
    phase_change: f64,
    /// First s where |Y1| < h0 / e, if any.
    decay_at: Option<f64>,
}

fn shape_stats(s: &[f64], y1: &[Complex<f64>], h0: f64) -> ShapeStats {
    let amp: Vec<f64> = y1.iter().map(|c| c.norm() / h0).collect();
    let k = (1..amp.len())
        .min_by(|&i, &j| amp[i].total_cmp(&amp[j]))
        .unwrap_or(0);
    let mut phase_change = 0.0;
    for w in y1.windows(2) {
        let mut d = w[1].arg() - w[0].arg();
        while d > PI {
            d -= 2.0 * PI;
        }
        while d < -PI {
            d += 2.0 * PI;
        }
        phase_change += d;
    }
    let e = (-1.0f64).exp();
    let decay_at = (1..amp.len()).find(|&i| amp[i] < e).map(|i| {
        let (a0, a1) = (amp[i - 1], amp[i]);
        s[i - 1] + (s[i] - s[i - 1]) * (a0 - e) / (a0 - a1)
    });
    ShapeStats {
        min_amp: amp[k],
        min_at: s[k],
        phase_change: phase_change.abs(),
        decay_at,
    }
}

/// First harmonic of equally spaced snapshots at each bead:
/// Y1 = (2 / N) sum_k y_k e^{-i omega t_k}, so that y = Re[Y1 e^{i omega t}].
fn first_harmonic(w: &Waveform, omega: f64) -> Vec<Complex<f64>> {
    let n = w.y.first().map_or(0, Vec::len);
    let k = w.y.len() as f64;
    (0..n)
        .map(|i| {
            w.y.iter()
                .zip(&w.t)
                .map(|(y, &t)| Complex::from_polar(y[i], -omega * t))
                .sum::<Complex<f64>>()
                * (2.0 / k)
        })
        .collect()
}

/// Snapshot curves of a waveform, x shifted so the driven end's mean x is 0,
/// at most `max_points` vertices each.
fn snapshot_curves(w: &Waveform, color: &'static str, max_points: usize) -> Vec<Curve> {
    let x_ref = w.x.iter().map(|x| x[0]).sum::<f64>() / w.x.len().max(1) as f64;
    w.x.iter()
        .zip(&w.y)
        .enumerate()
        .map(|(k, (x, y))| {
            let n = x.len();
            let stride = n.div_ceil(max_points).max(1);
            let mut pts: Vec<(f64, f64)> = (0..n)
                .step_by(stride)
                .map(|i| (x[i] - x_ref, y[i]))
                .collect();
            if (n - 1) % stride != 0 {
                pts.push((x[n - 1] - x_ref, y[n - 1]));
            }
            Curve::line(&format!("snapshot {k}"), color, pts).unlisted()
        })
        .collect()
}

fn report_waveforms(ctx: &Ctx) -> Result<Section, String> {
    let mut rows = Vec::new();
    let mut figures = Vec::new();
    let mut csvs = Vec::new();
    let h0 = SMALL;
    for (idx, &sp) in WAVE_SP.iter().enumerate() {
        let o = ctx.results.get(&heave_with(
            ctx.mode,
            sp,
            h0,
            GAMMA,
            Some(snapshots(ctx.mode)),
        ));
        let claim = match idx {
            0 => "Sp 2.46: bending dominates; the filament pivots about a fixed point (almost reciprocal motion)",
            1 => "Sp 4.29: a damped wave travels along the filament (not reciprocal)",
            _ => "Sp 22.61: the travelling wave is damped within a short length",
        };
        let (m, w) = match o {
            Ok(m) if m.waveform.is_some() => (m, m.waveform.as_ref().ok_or("no waveform")?),
            other => {
                rows.push(Row {
                    exp: 1,
                    claim: claim.into(),
                    ours: format!("no waveform: {}", status(other)),
                    verdict: Verdict::Differs,
                    note: "the run failed".into(),
                });
                continue;
            }
        };
        let n = w.x.first().map_or(0, Vec::len);
        let s: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let shape = LinearShape::new(DriveKind::Heave, sp, h0).map_err(|e| e.to_string())?;
        let omega = sp.powi(4);
        let y1 = first_harmonic(w, omega);
        let hs: Vec<Complex<f64>> = s.iter().map(|&si| shape.derivative(si, 0)).collect();
        let dev = y1
            .iter()
            .zip(&hs)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
            / h0;
        let snap_dev =
            w.y.iter()
                .zip(&w.t)
                .flat_map(|(y, &t)| {
                    let shape = &shape;
                    s.iter()
                        .zip(y)
                        .map(move |(&si, &yi)| (yi - shape.displacement(si, t)).abs())
                })
                .fold(0.0, f64::max)
                / h0;
        let sim = shape_stats(&s, &y1, h0);
        let th = shape_stats(&s, &hs, h0);
        let file = format!("waveform_sp{sp}");
        let x_ref = w.x.iter().map(|x| x[0]).sum::<f64>() / w.x.len() as f64;
        let mut lines = Vec::with_capacity(n * w.y.len());
        for (k, (x, y)) in w.x.iter().zip(&w.y).enumerate() {
            for i in 0..n {
                lines.push(format!(
                    "{k},{},{},{},{},{},{}",
                    w.phase[k],
                    i,
                    s[i],
                    x[i] - x_ref,
                    y[i],
                    shape.displacement(s[i], w.t[k])
                ));
            }
        }
        ctx.csv(
            &format!("{file}.csv"),
            "snapshot,phase,bead,s,x,y,y_linear_theory",
            &lines,
        )?;
        let env: Vec<(f64, f64)> = (0..=200)
            .map(|i| {
                let si = i as f64 / 200.0;
                (si, shape.derivative(si, 0).norm())
            })
            .collect();
        let mut fig = Figure::new(
            &format!("Waveform: heave h0 = 0.01 L, Sp = {sp}"),
            Axis::linear("x / L"),
            Axis::linear("y / L").range(-1.6 * h0, 1.6 * h0),
        )
        .curve(Curve::line(
            &format!("simulation ({} snapshots)", w.y.len()),
            COLORS[0],
            Vec::new(),
        ))
        .curve(Curve::dashed("linear theory, |H(s)|", "black", env.clone()))
        .curve(
            Curve::dashed(
                "linear theory, -|H(s)|",
                "black",
                env.iter().map(|&(x, y)| (x, -y)).collect(),
            )
            .unlisted(),
        );
        for c in snapshot_curves(w, COLORS[0], 400) {
            fig = fig.curve(c);
        }
        ctx.write(&format!("{file}.svg"), &fig.render())?;
        figures.push((
            format!("{file}.svg"),
            format!("Stroboscopic snapshots at Sp = {sp} (paper fig. 2)"),
        ));
        csvs.push(format!("{file}.csv"));
        let feature = match idx {
            0 => format!(
                "amplitude minimum {} h0 at s = {} L (theory {} h0 at {} L)",
                g(sim.min_amp),
                g(sim.min_at),
                g(th.min_amp),
                g(th.min_at)
            ),
            1 => format!(
                "phase changes by {} rad along the filament (theory {}); amplitude minimum {} h0 (theory {})",
                g(sim.phase_change),
                g(th.phase_change),
                g(sim.min_amp),
                g(th.min_amp)
            ),
            _ => format!(
                "amplitude falls to h0/e at s = {} L (theory {} L; L/Sp = {})",
                sim.decay_at.map_or("-".into(), g),
                th.decay_at.map_or("-".into(), g),
                g(1.0 / sp)
            ),
        };
        let ok = dev <= 0.03;
        rows.push(Row {
            exp: 1,
            claim: format!("{claim}; agrees quantitatively with the small-amplitude theory"),
            ours: format!(
                "{feature}; first harmonic within {} of h0 of the theory's H(s), every snapshot within {}",
                pct(dev),
                pct(snap_dev)
            ),
            verdict: Verdict::from(ok),
            note: format!(
                "shape error not estimated; {} beads, {} steps per cycle, velocity error {}",
                m.beads,
                m.steps_per_cycle,
                pct(rel_v(m))
            ),
        });
    }
    Ok(Section {
        exp: 1,
        title: "Waveforms at small amplitude (fig. 2)".into(),
        text: "Heave drive h0 = 0.01 L. Snapshots equally spaced over the last cycle (the x \
               shift puts the driven end's mean at 0); the dashed lines are the linear theory's \
               envelope ±|H(s)|. The rows compare the first harmonic of the snapshots, \
               Y1(s) = (2/N) sum_k y(s, t_k) exp(-i omega t_k), with the theory's H(s)."
            .into(),
        figures,
        csvs,
        rows,
    })
}

// -------------------------------------- 2. velocity against Sp (fig. 3)

fn sp_grid(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![0.5, 0.6, 1.5, 3.0, 4.0, 5.0, 10.0, 30.0],
        Mode::Full => vec![
            0.5, 0.6, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 6.0, 8.0, 10.0, 13.0,
            16.0, 20.0, 25.0, 30.0,
        ],
    }
}

/// Amplitudes around 0.01 at the largest Sp, to tell the nonlinear
/// correction (~ h0^2) from numerical error in what is left of the
/// deviation from the theory.
const SIDE_H0: [f64; 2] = [0.005, 0.02];

fn plan_velocity(mode: Mode) -> Vec<Job> {
    let grid = sp_grid(mode);
    let last = grid[grid.len() - 1];
    grid.into_iter()
        .map(|sp| Job::new(format!("2 velocity Sp {sp}"), heave(mode, sp, SMALL)))
        .chain(SIDE_H0.iter().map(|&h0| {
            Job::new(
                format!("2 velocity Sp {last} h0 {h0}"),
                heave(mode, last, h0),
            )
        }))
        .collect()
}

/// Relative deviations from the linear theory at the largest Sp for
/// h0 = 0.005, 0.01, 0.02, as text, and the exponent of their growth with h0.
fn nonlinear_note(ctx: &Ctx, sp: f64) -> Result<String, String> {
    let mut devs = Vec::new();
    for h0 in [SIDE_H0[0], SMALL, SIDE_H0[1]] {
        if let Ok(m) = ctx.results.get(&heave(ctx.mode, sp, h0)) {
            let th = th_heave(sp, h0, GAMMA)?.velocity;
            devs.push((h0, m.velocity / th - 1.0, rel_v(m)));
        }
    }
    if devs.len() < 3 {
        return Ok(String::new());
    }
    let p = slope((devs[0].0, devs[0].1.abs()), (devs[2].0, devs[2].1.abs()));
    let err = devs.iter().map(|d| d.2).fold(0.0, f64::max);
    let list = devs.iter().map(|d| pct(d.1)).collect::<Vec<_>>().join(", ");
    let nonlinear = (1.5..2.6).contains(&p) && devs[2].1.abs() > 3.0 * err;
    Ok(if nonlinear {
        format!(
            "At Sp {} the deviation is {list} at h0 = {}, {} and {} (each ± {} or less): it grows as h0^{}, the nonlinear correction (~(h0 Sp)^2), not numerical error.",
            g(sp),
            g(devs[0].0),
            g(devs[1].0),
            g(devs[2].0),
            pct(err),
            g2(p)
        )
    } else {
        format!(
            "At Sp {} the deviations at h0 = {}, {} and {} ({list}) are within the estimated numerical error (± {}).",
            g(sp),
            g(devs[0].0),
            g(devs[1].0),
            g(devs[2].0),
            pct(err)
        )
    })
}

fn report_velocity(ctx: &Ctx) -> Result<Section, String> {
    let grid = sp_grid(ctx.mode);
    let get = |sp: f64| ctx.results.get(&heave(ctx.mode, sp, SMALL));
    let pts = ok_points(&grid, get);
    let mut lines = Vec::new();
    let mut worst: f64 = 0.0;
    let mut worst_est: f64 = 0.0;
    for &(sp, m) in &pts {
        let th = th_heave(sp, SMALL, GAMMA)?;
        let dev = m.velocity / th.velocity - 1.0;
        worst = worst.max(dev.abs());
        worst_est = worst_est.max(rel_v(m));
        lines.push(format!(
            "{sp},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            m.velocity,
            m.velocity_err,
            m.raw_velocity,
            m.raw_velocity_err,
            th.velocity,
            dev,
            m.power,
            m.power_err,
            th.power,
            m.efficiency,
            m.efficiency_err,
            th.efficiency,
            m.beads,
            m.steps_per_cycle,
            m.cycles_run,
            m.converged
        ));
    }
    ctx.csv(
        "velocity_sp.csv",
        "sp,velocity,velocity_err,raw_velocity,raw_velocity_err,theory_velocity,relative_deviation,power,power_err,theory_power,efficiency,efficiency_err,theory_efficiency,beads,steps_per_cycle,cycles_run,converged",
        &lines,
    )?;
    let dense = logspace(0.45, 33.0, 160);
    let theory: Vec<(f64, f64)> = dense
        .iter()
        .map(|&sp| th_heave(sp, SMALL, GAMMA).map(|t| (sp, -t.velocity)))
        .collect::<Result<_, _>>()?;
    let fig = Figure::new(
        "Velocity against Sp, heave h0 = 0.01 L (fig. 3)",
        Axis::log("Sp"),
        Axis::log("-velocity (lengths per cycle)"),
    )
    .curve(Curve::dashed("linear theory", "black", theory.clone()))
    .curve(Curve::markers(
        "simulation",
        COLORS[1],
        pts.iter().map(|&(sp, m)| (sp, -m.velocity)).collect(),
    ));
    ctx.write("velocity_sp.svg", &fig.render())?;
    let mut rows = vec![Row {
        exp: 2,
        claim:
            "In the small-amplitude limit simulation and theory (velocity from Y(Sp)) agree exactly"
                .into(),
        ours: format!(
            "largest |v / v_theory - 1| = {} over {} Sp from {} to {} (largest estimated error {})",
            pct(worst),
            pts.len(),
            g(grid[0]),
            g(grid[grid.len() - 1]),
            pct(worst_est)
        ),
        verdict: Verdict::from(worst <= 0.01 || worst <= 2.0 * worst_est + 1e-3),
        note: format!(
            "{}{}",
            nonlinear_note(ctx, grid[grid.len() - 1])?,
            failed_note(&grid, |sp| status(get(sp)))
        ),
    }];
    // Sp^4 at small Sp: slope between the two smallest Sp.
    if pts.len() >= 2 {
        let (a, b) = (pts[0], pts[1]);
        let s = slope((a.0, -a.1.velocity), (b.0, -b.1.velocity));
        let ds = (rel_v(a.1) + rel_v(b.1)) / (b.0 / a.0).ln();
        let ta = th_heave(a.0, SMALL, GAMMA)?.velocity;
        let tb = th_heave(b.0, SMALL, GAMMA)?.velocity;
        let st = slope((a.0, -ta), (b.0, -tb));
        rows.push(Row {
            exp: 2,
            claim: "The velocity goes as Sp^4 at small Sp".into(),
            ours: format!(
                "log-log slope {} between Sp {} and {} (theory {})",
                pm(s, ds),
                g(a.0),
                g(b.0),
                g(st)
            ),
            verdict: Verdict::from((s - 4.0).abs() <= 0.05 + 2.0 * ds),
            note: String::new(),
        });
    }
    let sim_v: Vec<(f64, f64)> = pts.iter().map(|&(sp, m)| (sp, -m.velocity)).collect();
    let sim_eta: Vec<(f64, f64)> = pts.iter().map(|&(sp, m)| (sp, m.efficiency)).collect();
    let th_eta: Vec<(f64, f64)> = dense
        .iter()
        .map(|&sp| th_heave(sp, SMALL, GAMMA).map(|t| (sp, t.efficiency)))
        .collect::<Result<_, _>>()?;
    if let (Some(pv), Some(pt)) = (peak(&sim_v), peak(&theory)) {
        let last = pts[pts.len() - 1];
        let plateau = -last.1.velocity / pv.1;
        let th_last = -th_heave(last.0, SMALL, GAMMA)?.velocity / pt.1;
        let err = 2.0 * rel_v(last.1) * plateau;
        rows.push(Row {
            exp: 2,
            claim: "The speed has an optimum (at Sp ≈ 4), then relaxes to a plateau at high Sp"
                .into(),
            ours: format!(
                "peak at Sp {} (theory {}), |v| = {}; v(Sp {}) / v_peak = {} (theory {})",
                g(pv.0),
                g(pt.0),
                g(pv.1),
                g(last.0),
                pm(plateau, err),
                g(th_last)
            ),
            verdict: Verdict::from(
                (pv.0 / pt.0 - 1.0).abs() < 0.1 && (plateau - th_last).abs() <= 0.02 + 2.0 * err,
            ),
            note: if ctx.mode == Mode::Quick {
                "quick grid: the peak is located coarsely".into()
            } else {
                "peak by a parabola in ln Sp through the three largest points".into()
            },
        });
        if sim_eta.len() >= 2 {
            rows.extend(efficiency_rows(ctx, &sim_eta, &th_eta, pv.0)?);
        }
    }
    Ok(Section {
        exp: 2,
        title: "Velocity against Sp at small amplitude (fig. 3)".into(),
        text: "Heave h0 = 0.01 L, drag ratio 1.5. Markers: simulation; dashed: the exact linear \
               theory, v = h0^2 (1 - xi_perp / xi_par) omega Y(Sp) / (4 sqrt 2 L) per unit \
               time."
            .into(),
        figures: vec![(
            "velocity_sp.svg".into(),
            "Velocity against Sp, h0 = 0.01 L, with the linear theory".into(),
        )],
        csvs: vec!["velocity_sp.csv".into()],
        rows,
    })
}

/// The heave efficiency's rows of experiment 2: a local optimum near the
/// speed's, the minimum after it, and then growth as Sp (no plateau), each
/// with the exact theory's positions.
fn efficiency_rows(
    ctx: &Ctx,
    sim: &[(f64, f64)],
    theory: &[(f64, f64)],
    speed_peak: f64,
) -> Result<Vec<Row>, String> {
    let (max, min) = max_then_min(sim);
    let (th_max, th_min) = max_then_min(theory);
    let at = |p: Option<(f64, f64)>| p.map_or("none".to_string(), |(x, _)| format!("Sp {}", g(x)));
    let optimum = Row {
        exp: 2,
        claim: "Speed and efficiency have optima at different Sp".into(),
        ours: match max {
            Some((x, v)) => format!(
                "local efficiency optimum at Sp {} (theory {}), eta = {}; then a minimum at {} (theory {}); speed peak at Sp {}",
                g(x),
                at(th_max),
                g(v),
                at(min),
                at(th_min),
                g(speed_peak)
            ),
            None => format!("no local efficiency optimum on the grid (theory: {})", at(th_max)),
        },
        verdict: Verdict::from(max.is_some_and(|(x, _)| (x / speed_peak - 1.0).abs() > 0.05)),
        note: if ctx.mode == Mode::Quick {
            "quick grid: the optimum is located coarsely".into()
        } else {
            "optimum and minimum by parabolas in ln Sp through the neighbouring points".into()
        },
    };
    // Local exponent d ln eta / d ln Sp between the two largest Sp.
    let exponent = |p: &[(f64, f64)]| {
        let [a, b] = [p[p.len() - 2], p[p.len() - 1]];
        (b.1 / a.1).ln() / (b.0 / a.0).ln()
    };
    let (k, th_hi) = (sim.len(), th_heave(1000.0, SMALL, GAMMA)?);
    let last = sim[k - 1];
    let th_last = th_heave(last.0, SMALL, GAMMA)?.efficiency;
    let th_pair: Vec<(f64, f64)> = [sim[k - 2].0, last.0]
        .iter()
        .map(|&sp| th_heave(sp, SMALL, GAMMA).map(|t| (sp, t.efficiency)))
        .collect::<Result<_, _>>()?;
    let plateau = Row {
        exp: 2,
        claim: "... then the efficiency relaxes to a plateau".into(),
        ours: format!(
            "no plateau: eta grows as Sp after the minimum, local exponent {} between Sp {} and {} (theory {}); eta(Sp {}) = {} (theory {}), theory eta(1000) / eta({}) = {}",
            g(exponent(sim)),
            g(sim[k - 2].0),
            g(last.0),
            g(exponent(&th_pair)),
            g(last.0),
            g(last.1),
            g(th_last),
            g(last.0),
            g(th_hi.efficiency / th_last)
        ),
        verdict: Verdict::from(exponent(sim).abs() < 0.2),
        note: "simulation and exact theory agree: with the drive's amplitude fixed, U ~ omega while <P> ~ omega^2 h0^2 L / Sp, so xi_par U^2 / <P> ~ Sp".into(),
    };
    Ok(vec![optimum, plateau])
}

// ------------------------------------------------------------- 3. Y(Sp)

fn report_y(ctx: &Ctx) -> Result<Section, String> {
    let dense = logspace(0.2, 100.0, 300);
    let y: Vec<(f64, f64)> = dense
        .iter()
        .map(|&sp| th_heave(sp, 1.0, GAMMA).map(|t| (sp, t.y.unwrap_or(f64::NAN))))
        .collect::<Result<_, _>>()?;
    let lines: Vec<String> = y.iter().map(|(sp, v)| format!("{sp},{v}")).collect();
    ctx.csv("y_sp.csv", "sp,y_theory", &lines)?;
    // Y from the simulated velocity: v per cycle = -Y pi (gamma - 1) h0^2 / (2 sqrt 2).
    let to_y = |v: f64| -2.0 * SQRT_2 * v / (PI * (GAMMA - 1.0) * SMALL * SMALL);
    let grid = sp_grid(ctx.mode);
    let sim: Vec<(f64, f64)> = ok_points(&grid, |sp| ctx.results.get(&heave(ctx.mode, sp, SMALL)))
        .iter()
        .map(|&(sp, m)| (sp, to_y(m.velocity)))
        .collect();
    let fig = Figure::new(
        "Wiggins-Goldstein scaling function Y(Sp)",
        Axis::log("Sp"),
        Axis::linear("Y(Sp)"),
    )
    .curve(Curve::line("Y(Sp), linear theory", "black", y.clone()))
    .curve(Curve::markers(
        "from the simulated velocity",
        COLORS[1],
        sim,
    ));
    ctx.write("y_sp.svg", &fig.render())?;
    let (pk_sp, pk) = peak(&y).ok_or("no Y")?;
    let small = y[0].1 / y[0].0.powi(4);
    let small2 = y[10].1 / y[10].0.powi(4);
    let big = y[y.len() - 1].1;
    Ok(Section {
        exp: 3,
        title: "The scaling function Y(Sp) (fig. Y(sp))".into(),
        text: "Y(Sp) from the exact linear theory, defined by U = h0^2 (1 - xi_perp / xi_par) \
               omega Y(Sp) / (4 sqrt 2 L); markers: Y recovered from the simulated velocities \
               of experiment 2."
            .into(),
        figures: vec![("y_sp.svg".into(), "Y(Sp)".into())],
        csvs: vec!["y_sp.csv".into()],
        rows: vec![Row {
            exp: 3,
            claim: "Y(Sp) (Wiggins and Goldstein): zero as Sp^4 at small Sp, a maximum at intermediate Sp, a plateau at high Sp".into(),
            ours: format!(
                "Y / Sp^4 = {} at Sp {} and {} at Sp {}; maximum Y = {} at Sp {}; Y(100) = {}",
                g(small),
                g(y[0].0),
                g(small2),
                g(y[10].0),
                g(pk),
                g(pk_sp),
                g(big)
            ),
            verdict: Verdict::from(
                (small / small2 - 1.0).abs() < 0.01 && pk > 1.05 * big && (2.0..6.0).contains(&pk_sp),
            ),
            note: "exact theory (no numerical error beyond round-off); plateau value 1 by the definition of Y".into(),
        }],
    })
}

// ----------------------------------------------- 4. equal and swapped drags

fn drag_sps(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![4.0],
        Mode::Full => vec![1.5, 4.0, 10.0],
    }
}

const RATIOS: [f64; 3] = [GAMMA, 1.0, 1.0 / GAMMA];

fn plan_drag(mode: Mode) -> Vec<Job> {
    drag_sps(mode)
        .into_iter()
        .flat_map(|sp| {
            RATIOS.iter().map(move |&r| {
                Job::new(
                    format!("4 drag ratio {} Sp {sp}", g(r)),
                    heave_with(mode, sp, SMALL, r, None),
                )
            })
        })
        .collect()
}

fn report_drag(ctx: &Ctx) -> Result<Section, String> {
    let sps = drag_sps(ctx.mode);
    let mut lines = Vec::new();
    let mut equal_worst: Option<f64> = None;
    let mut swapped = Vec::new();
    let mut curves = Vec::new();
    for (k, &sp) in sps.iter().enumerate() {
        let get = |r: f64| ctx.results.get(&heave_with(ctx.mode, sp, SMALL, r, None));
        let Ok(base) = get(GAMMA) else { continue };
        let mut pts = Vec::new();
        for r in RATIOS {
            let Ok(m) = get(r) else { continue };
            let th = th_heave(sp, SMALL, r)?.velocity;
            let ratio = m.velocity / base.velocity;
            let ratio_err =
                (m.velocity_err + ratio.abs() * base.velocity_err) / base.velocity.abs();
            lines.push(format!(
                "{sp},{r},{},{},{},{},{th},{ratio},{ratio_err},{}",
                m.velocity,
                m.velocity_err,
                m.raw_velocity,
                m.raw_velocity_err,
                (r - 1.0) / (GAMMA - 1.0)
            ));
            pts.push((r, ratio));
            if r == 1.0 {
                let v = m.velocity.abs().max(m.raw_velocity.abs()) / base.velocity.abs();
                equal_worst = Some(equal_worst.map_or(v, |w: f64| w.max(v)));
            } else if r < 1.0 {
                swapped.push((sp, ratio, ratio_err));
            }
        }
        curves.push(Curve::markers(
            &format!("simulation, Sp = {}", g(sp)),
            COLORS[k % COLORS.len()],
            pts,
        ));
    }
    ctx.csv(
        "drag_ratio.csv",
        "sp,drag_ratio,velocity,velocity_err,raw_velocity,raw_velocity_err,theory_velocity,ratio_to_gamma_1.5,ratio_err,theory_ratio",
        &lines,
    )?;
    let mut fig = Figure::new(
        "Velocity against drag ratio, heave h0 = 0.01 L",
        Axis::linear("drag ratio xi_perp / xi_par"),
        Axis::linear("velocity / velocity at drag ratio 1.5"),
    )
    .curve(Curve::dashed(
        "linear theory, (gamma - 1) / 0.5",
        "black",
        vec![(0.5, -1.0), (2.0, 2.0)],
    ));
    for c in curves {
        fig = fig.curve(c);
    }
    ctx.write("drag_ratio.svg", &fig.render())?;
    let sw = swapped
        .iter()
        .map(|(sp, r, e)| format!("{} at Sp {}", pm(*r, *e), g(*sp)))
        .collect::<Vec<_>>()
        .join("; ");
    let sw_ok = !swapped.is_empty()
        && swapped
            .iter()
            .all(|(_, r, e)| *r < 0.0 && (r + 2.0 / 3.0).abs() <= 0.01 + 2.0 * e);
    Ok(Section {
        exp: 4,
        title: "Equal and swapped drag coefficients".into(),
        text: "Heave h0 = 0.01 L at drag ratios 1.5, 1 and 1/1.5; velocities divided by the \
               one at 1.5. The linear theory's velocity is proportional to gamma - 1."
            .into(),
        figures: vec![(
            "drag_ratio.svg".into(),
            "Velocity against drag ratio".into(),
        )],
        csvs: vec!["drag_ratio.csv".into()],
        rows: vec![
            Row {
                exp: 4,
                claim: "Equal drags (xi_perp = xi_par): no swimming (and no numerical swimming)".into(),
                ours: match equal_worst {
                    Some(w) => format!("|v(1)| / |v(1.5)| <= {w:.1e} at Sp {}", sps.iter().map(|s| g(*s)).collect::<Vec<_>>().join(", ")),
                    None => "runs failed".into(),
                },
                verdict: Verdict::from(equal_worst.is_some_and(|w| w < 1e-6)),
                note: "zero to round-off".into(),
            },
            Row {
                exp: 4,
                claim: "Swapped drags reverse the direction; small amplitude: ratio (gamma - 1) / (1.5 - 1) = -2/3".into(),
                ours: if sw.is_empty() { "runs failed".into() } else { format!("v(1/1.5) / v(1.5) = {sw}") },
                verdict: Verdict::from(sw_ok),
                note: String::new(),
            },
        ],
    })
}

// ------------------------------------- 5. large amplitude against Sp

const LARGE_H0: [f64; 4] = [0.01, 0.1, 0.25, 0.5];

fn large_grid(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![2.0, 3.0, 4.0, 5.0, 10.0, 30.0],
        Mode::Full => vec![
            1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 13.0, 16.0, 20.0, 25.0, 30.0,
        ],
    }
}

fn plan_large(mode: Mode) -> Vec<Job> {
    LARGE_H0
        .iter()
        .flat_map(|&h0| {
            large_grid(mode).into_iter().map(move |sp| {
                Job::new(
                    format!("5 large amplitude h0 {h0} Sp {sp}"),
                    heave(mode, sp, h0),
                )
            })
        })
        .collect()
}

fn report_large(ctx: &Ctx) -> Result<Section, String> {
    let grid = large_grid(ctx.mode);
    let mut lines = Vec::new();
    let mut rows = Vec::new();
    let dense = logspace(grid[0] * 0.9, grid[grid.len() - 1] * 1.1, 120);
    let theory: Vec<(f64, f64)> = dense
        .iter()
        .map(|&sp| th_heave(sp, SMALL, GAMMA).map(|t| (sp, -t.velocity / (SMALL * SMALL))))
        .collect::<Result<_, _>>()?;
    let th_peak = peak(&theory).ok_or("no theory")?;
    let last_sp = grid[grid.len() - 1];
    let th_ratio = -th_heave(last_sp, SMALL, GAMMA)?.velocity / (SMALL * SMALL) / th_peak.1;
    let mut fig = Figure::new(
        "Velocity / h0^2 against Sp for several amplitudes (fig. largampli)",
        Axis::log("Sp"),
        Axis::log("-velocity / h0^2 (lengths per cycle)"),
    )
    .curve(Curve::dashed("linear theory", "black", theory));
    let mut prev_ratio = f64::INFINITY;
    for (k, &h0) in LARGE_H0.iter().enumerate() {
        let get = |sp: f64| ctx.results.get(&heave(ctx.mode, sp, h0));
        let pts = ok_points(&grid, get);
        let scale = h0 * h0;
        for &(sp, m) in &pts {
            let th = th_heave(sp, h0, GAMMA)?;
            lines.push(format!(
                "{h0},{sp},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                m.velocity,
                m.velocity_err,
                -m.velocity / scale,
                m.velocity_err / scale,
                -th.velocity / scale,
                m.raw_velocity,
                m.raw_velocity_err,
                m.efficiency,
                m.efficiency_err,
                m.end_angle_deg,
                m.beads,
                m.steps_per_cycle,
                m.cycles_run,
                m.converged
            ));
        }
        let scaled: Vec<(f64, f64)> = pts
            .iter()
            .map(|&(sp, m)| (sp, -m.velocity / scale))
            .collect();
        fig = fig.curve(Curve::line_markers(
            &format!("h0 = {h0} L"),
            COLORS[k % COLORS.len()],
            scaled.clone(),
        ));
        let (Some(pk), Some(&(lsp, lm))) = (peak(&scaled), pts.last()) else {
            rows.push(Row {
                exp: 5,
                claim: format!("h0 = {h0} L"),
                ours: "runs failed".into(),
                verdict: Verdict::Differs,
                note: failed_note(&grid, |sp| status(get(sp))),
            });
            continue;
        };
        let ratio = -lm.velocity / scale / pk.1;
        let err = 2.0 * rel_v(lm) * ratio;
        let eta_pk = peak(
            &pts.iter()
                .map(|&(sp, m)| (sp, m.efficiency))
                .collect::<Vec<_>>(),
        );
        let eta_ratio = eta_pk.map(|p| lm.efficiency / p.1);
        let (claim, ok) = if h0 <= SMALL {
            (
                format!(
                    "h0 = {h0} L: small amplitude, a plateau is reached at high Sp (as the theory)"
                ),
                (ratio - th_ratio).abs() <= 0.02 + 2.0 * err,
            )
        } else {
            (
                format!("h0 = {h0} L: no plateau but a slow steady drop in speed at high Sp, sooner for larger amplitude"),
                ratio + 2.0 * err < th_ratio - 0.05 && ratio < prev_ratio,
            )
        };
        prev_ratio = ratio;
        rows.push(Row {
            exp: 5,
            claim,
            ours: format!(
                "v(Sp {}) / v_peak = {} (theory {}); peak at Sp {}, |v| / h0^2 = {}; efficiency at Sp {} / its peak = {}",
                g(lsp),
                pm(ratio, err),
                g(th_ratio),
                g(pk.0),
                g(pk.1),
                g(lsp),
                eta_ratio.map_or("-".into(), g)
            ),
            verdict: Verdict::from(ok),
            note: format!(
                "end angle amplitude at Sp {}: {} deg.{}",
                g(lsp),
                g(lm.end_angle_deg),
                failed_note(&grid, |sp| status(get(sp)))
            ),
        });
    }
    ctx.csv(
        "large_amplitude.csv",
        "h0,sp,velocity,velocity_err,scaled_speed,scaled_speed_err,theory_scaled_speed,raw_velocity,raw_velocity_err,efficiency,efficiency_err,end_angle_deg,beads,steps_per_cycle,cycles_run,converged",
        &lines,
    )?;
    ctx.write("large_amplitude.svg", &fig.render())?;
    Ok(Section {
        exp: 5,
        title: "Large amplitudes against Sp (fig. largampli)".into(),
        text: "Heave at h0 = 0.01, 0.1, 0.25 and 0.5 L; the speed divided by h0^2 so the curves \
               overlay where the linear theory (dashed) holds. The ratio in the table is the \
               speed at the largest Sp over the curve's peak."
            .into(),
        figures: vec![(
            "large_amplitude.svg".into(),
            "Velocity / h0^2 against Sp".into(),
        )],
        csvs: vec!["large_amplitude.csv".into()],
        rows,
    })
}

// ------------------------------------ 6. velocity against amplitude

const AMP_SP: f64 = 4.0;

fn amp_grid(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![0.01, 0.1, 0.2, 0.3, 0.5, 0.6],
        Mode::Full => vec![
            0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.7, 0.8,
            1.0,
        ],
    }
}

/// The top of the paper's range of amplitudes in fig. "ampli".
const PAPER_MAX_H0: f64 = 0.6;

fn plan_amplitude(mode: Mode) -> Vec<Job> {
    amp_grid(mode)
        .into_iter()
        .map(|h0| Job::new(format!("6 amplitude h0 {h0}"), heave(mode, AMP_SP, h0)))
        .collect()
}

fn report_amplitude(ctx: &Ctx) -> Result<Section, String> {
    let grid = amp_grid(ctx.mode);
    let get = |h0: f64| ctx.results.get(&heave(ctx.mode, AMP_SP, h0));
    let pts = ok_points(&grid, get);
    let mut lines = Vec::new();
    let mut ratios = Vec::new();
    for (i, &(h0, m)) in pts.iter().enumerate() {
        let th = th_heave(AMP_SP, h0, GAMMA)?.velocity;
        let ratio = m.velocity / th;
        let local = if i > 0 {
            let (h1, m1) = pts[i - 1];
            slope((h1, -m1.velocity), (h0, -m.velocity))
        } else {
            f64::NAN
        };
        ratios.push((h0, ratio, rel_v(m) * ratio.abs()));
        lines.push(format!(
            "{h0},{},{},{th},{ratio},{},{local},{},{},{},{}",
            m.velocity,
            m.velocity_err,
            rel_v(m) * ratio.abs(),
            m.efficiency,
            m.efficiency_err,
            m.end_angle_deg,
            m.converged
        ));
    }
    ctx.csv(
        "amplitude.csv",
        "h0,velocity,velocity_err,theory_velocity,ratio_to_theory,ratio_err,local_slope,efficiency,efficiency_err,end_angle_deg,converged",
        &lines,
    )?;
    let th_line: Vec<(f64, f64)> = logspace(grid[0] * 0.9, grid[grid.len() - 1] * 1.1, 50)
        .into_iter()
        .map(|h0| th_heave(AMP_SP, h0, GAMMA).map(|t| (h0, -t.velocity)))
        .collect::<Result<_, _>>()?;
    let mut fig = Figure::new(
        "Velocity against amplitude, heave at Sp = 4 (fig. ampli)",
        Axis::log("h0 / L"),
        Axis::log("-velocity (lengths per cycle)"),
    )
    .curve(Curve::dashed("linear theory (h0^2)", "black", th_line))
    .curve(Curve::markers(
        "simulation",
        COLORS[1],
        pts.iter().map(|&(h0, m)| (h0, -m.velocity)).collect(),
    ));
    if let Some(&(h, m)) = pts.iter().rev().find(|(h0, _)| *h0 <= PAPER_MAX_H0 + 1e-9) {
        let v = -m.velocity;
        fig = fig.curve(Curve::line(
            "slope 1 (guide)",
            "#999999",
            vec![
                (0.25, v * 0.25 / h),
                (grid[grid.len() - 1], v * grid[grid.len() - 1] / h),
            ],
        ));
    }
    ctx.write("amplitude.svg", &fig.render())?;
    // Where the theory stops holding within 10 %.
    let mut threshold = None;
    for w in ratios.windows(2) {
        let (d0, d1) = ((w[0].1 - 1.0).abs(), (w[1].1 - 1.0).abs());
        if d0 <= 0.1 && d1 > 0.1 {
            let f = (0.1 - d0) / (d1 - d0);
            let h = w[0].0 + f * (w[1].0 - w[0].0);
            // The errors of the ratio move the crossing by err / (d ratio / d h0).
            let dr = (d1 - d0) / (w[1].0 - w[0].0);
            let e = w[0].2.max(w[1].2) / dr.abs().max(1e-12);
            threshold = Some((h, e));
            break;
        }
    }
    let in_paper: Vec<&(f64, &Measured)> = pts
        .iter()
        .filter(|(h0, _)| *h0 <= PAPER_MAX_H0 + 1e-9)
        .collect();
    let top = (in_paper.len() >= 2).then(|| {
        let (a, b) = (in_paper[in_paper.len() - 2], in_paper[in_paper.len() - 1]);
        let s = slope((a.0, -a.1.velocity), (b.0, -b.1.velocity));
        (a.0, b.0, s, (rel_v(a.1) + rel_v(b.1)) / (b.0 / a.0).ln())
    });
    let beyond = pts
        .iter()
        .filter(|(h0, _)| *h0 >= 0.8 - 1e-9)
        .collect::<Vec<_>>();
    let beyond = (beyond.len() >= 2).then(|| {
        let (a, b) = (beyond[0], beyond[beyond.len() - 1]);
        (a.0, b.0, slope((a.0, -a.1.velocity), (b.0, -b.1.velocity)))
    });
    let first = (pts.len() >= 2).then(|| {
        slope(
            (pts[0].0, -pts[0].1.velocity),
            (pts[1].0, -pts[1].1.velocity),
        )
    });
    Ok(Section {
        exp: 6,
        title: "Velocity against amplitude at Sp = 4 (fig. ampli)".into(),
        text: "Heave at Sp = 4 from h0 = 0.01 to 0.6 L (the full run adds 0.7 to 1.0 L); dashed: \
               the linear theory's h0^2 law; grey: a line of slope 1 through the point at the top \
               of the paper's range."
            .into(),
        figures: vec![(
            "amplitude.svg".into(),
            "Velocity against amplitude at Sp = 4".into(),
        )],
        csvs: vec!["amplitude.csv".into()],
        rows: vec![
            Row {
                exp: 6,
                claim: "At Sp = 4 the small-deviation theory holds up to about 20 % of the length".into(),
                ours: match threshold {
                    Some((h, e)) => format!("|v / v_theory - 1| reaches 10 % at h0 = {} L", pm(h, e)),
                    None => "no crossing of 10 % in the range".into(),
                },
                verdict: Verdict::from(threshold.is_some_and(|(h, _)| (0.15..=0.25).contains(&h))),
                note: "linear interpolation between the neighbouring amplitudes".into(),
            },
            Row {
                exp: 6,
                claim: "The speed, h0^2 at small amplitude, becomes linear in h0 at higher amplitude".into(),
                ours: format!(
                    "local log-log slope {} at h0 {}-{}; {} between h0 {} and {}{}",
                    first.map_or("-".into(), g),
                    g(grid[0]),
                    g(pts.get(1).map_or(0.0, |p| p.0)),
                    top.map_or("-".into(), |t| pm(t.2, t.3)),
                    top.map_or("-".into(), |t| g(t.0)),
                    top.map_or("-".into(), |t| g(t.1)),
                    beyond.map_or(String::new(), |b| format!("; {} between {} and {} (beyond the paper's range)", g(b.2), g(b.0), g(b.1)))
                ),
                verdict: Verdict::from(top.is_some_and(|t| (t.2 - 1.0).abs() <= 0.25)),
                note: "the exponent falls steadily from 2; \"linear\" judged by the slope at the top of the paper's range (within 0.25 of 1)".into(),
            },
        ],
    })
}

// ----------------------------------- 7. large-amplitude waveform

const LW_SP: f64 = 2.8;
const LW_H0: f64 = 0.6;

fn largewave_spec(mode: Mode) -> SpecInput {
    heave_with(mode, LW_SP, LW_H0, GAMMA, Some(snapshots(mode)))
}

fn plan_largewave(mode: Mode) -> Vec<Job> {
    vec![Job::new("7 large waveform", largewave_spec(mode))]
}

fn report_largewave(ctx: &Ctx) -> Result<Section, String> {
    let o = ctx.results.get(&largewave_spec(ctx.mode));
    let claim = "h0 = 0.6 L at Sp 2.8: shapes far from straight; often not single-valued (not a function y(x))";
    let row = match o {
        Ok(m) if m.waveform.is_some() => {
            let w = m.waveform.as_ref().ok_or("no waveform")?;
            let mut lines = Vec::new();
            let mut folded = 0;
            let mut max_psi: f64 = 0.0;
            let x_ref = w.x.iter().map(|x| x[0]).sum::<f64>() / w.x.len() as f64;
            for (k, (x, y)) in w.x.iter().zip(&w.y).enumerate() {
                let n = x.len();
                let mut back = false;
                for i in 0..n {
                    lines.push(format!(
                        "{k},{},{i},{},{},{}",
                        w.phase[k],
                        i as f64 / (n - 1) as f64,
                        x[i] - x_ref,
                        y[i]
                    ));
                    if i + 1 < n {
                        let (dx, dy) = (x[i + 1] - x[i], y[i + 1] - y[i]);
                        max_psi = max_psi.max(dy.atan2(dx).abs());
                        back |= dx < 0.0;
                    }
                }
                folded += usize::from(back);
            }
            ctx.csv("largewave.csv", "snapshot,phase,bead,s,x,y", &lines)?;
            let mut fig = Figure::new(
                "Waveform: heave h0 = 0.6 L, Sp = 2.8 (fig. largewave)",
                Axis::linear("x / L"),
                Axis::linear("y / L"),
            )
            .equal_aspect()
            .curve(Curve::line(
                &format!("simulation ({} snapshots)", w.y.len()),
                COLORS[0],
                Vec::new(),
            ));
            for c in snapshot_curves(w, COLORS[0], 400) {
                fig = fig.curve(c);
            }
            ctx.write("largewave.svg", &fig.render())?;
            Row {
                exp: 7,
                claim: claim.into(),
                ours: format!(
                    "{folded} of {} snapshots fold back (x decreasing along s somewhere); largest tangent angle {} deg; end angle amplitude {} deg; v = {} lengths per cycle",
                    w.y.len(),
                    g(max_psi.to_degrees()),
                    g(m.end_angle_deg),
                    pm(m.velocity, m.velocity_err)
                ),
                verdict: Verdict::from(folded > 0),
                note: if folded > 0 {
                    format!("{} beads, {} steps per cycle", m.beads, m.steps_per_cycle)
                } else {
                    format!(
                        "every snapshot is a function y(x): the tangent angle stays below 90 deg, the filament swings almost like a rod at this Sp ({} beads, {} steps per cycle)",
                        m.beads, m.steps_per_cycle
                    )
                },
            }
        }
        other => Row {
            exp: 7,
            claim: claim.into(),
            ours: format!("no waveform: {}", status(other)),
            verdict: Verdict::Differs,
            note: "the run failed".into(),
        },
    };
    Ok(Section {
        exp: 7,
        title: "The large-amplitude waveform (fig. largewave)".into(),
        text: "Heave h0 = 0.6 L at Sp = 2.8, snapshots over the last cycle, equal scales on both axes."
            .into(),
        figures: vec![(
            "largewave.svg".into(),
            "Waveform at h0 = 0.6 L, Sp = 2.8".into(),
        )],
        csvs: vec!["largewave.csv".into()],
        rows: vec![row],
    })
}

// -------------------------------------------- 8. torque drive at 60 degrees

const TORQUE_DEG: f64 = 60.0;

fn torque_grid(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![1.5, 2.0, 2.5, 3.0, 3.5, 5.0, 10.0, 20.0],
        Mode::Full => vec![
            1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 4.0, 4.5, 5.0, 6.0, 7.0,
            8.0, 10.0, 12.0, 15.0, 20.0,
        ],
    }
}

fn plan_torque(mode: Mode) -> Vec<Job> {
    torque_grid(mode)
        .into_iter()
        .map(|sp| {
            Job::new(
                format!("8 torque 60 deg Sp {sp}"),
                torque_angle(mode, sp, TORQUE_DEG),
            )
        })
        .collect()
}

fn report_torque(ctx: &Ctx) -> Result<Section, String> {
    let grid = torque_grid(ctx.mode);
    let get = |sp: f64| ctx.results.get(&torque_angle(ctx.mode, sp, TORQUE_DEG));
    let pts = ok_points(&grid, get);
    let theory = |sp: f64| -> Result<(f64, crate::sim::theory::TheoryResult), String> {
        let b = torque_for_angle(sp, TORQUE_DEG).map_err(|e| e.to_string())?;
        linear_theory(DriveKind::Torque, sp, b, GAMMA)
            .map(|t| (b, t))
            .map_err(|e| e.to_string())
    };
    let mut lines = Vec::new();
    for &(sp, m) in &pts {
        let (b, t) = theory(sp)?;
        lines.push(format!(
            "{sp},{},{},{},{},{},{},{},{},{b},{},{},{}",
            m.drive_amplitude,
            m.end_angle_deg,
            m.velocity,
            m.velocity_err,
            m.efficiency,
            m.efficiency_err,
            m.power,
            m.power_err,
            t.velocity,
            t.efficiency,
            m.converged
        ));
    }
    ctx.csv(
        "torque.csv",
        "sp,torque_b,end_angle_deg,velocity,velocity_err,efficiency,efficiency_err,power,power_err,theory_b,theory_velocity,theory_efficiency,converged",
        &lines,
    )?;
    let dense = logspace(grid[0] * 0.9, grid[grid.len() - 1] * 1.1, 100);
    let th: Vec<(f64, f64, f64)> = dense
        .iter()
        .map(|&sp| theory(sp).map(|(_, t)| (sp, -t.velocity, t.efficiency)))
        .collect::<Result<_, _>>()?;
    let fig_v = Figure::new(
        "Torque drive, 60 deg at the driven end: velocity (fig. torque)",
        Axis::log("Sp"),
        Axis::log("-velocity (lengths per cycle)"),
    )
    .curve(Curve::dashed(
        "linear theory, B for 60 deg",
        "black",
        th.iter().map(|t| (t.0, t.1)).collect(),
    ))
    .curve(Curve::markers(
        "simulation",
        COLORS[1],
        pts.iter().map(|&(sp, m)| (sp, -m.velocity)).collect(),
    ));
    ctx.write("torque_velocity.svg", &fig_v.render())?;
    let fig_e = Figure::new(
        "Torque drive, 60 deg at the driven end: efficiency (fig. torque)",
        Axis::log("Sp"),
        Axis::linear("efficiency (%)"),
    )
    .curve(Curve::dashed(
        "linear theory, B for 60 deg",
        "black",
        th.iter().map(|t| (t.0, 100.0 * t.2)).collect(),
    ))
    .curve(Curve::markers(
        "simulation",
        COLORS[2],
        pts.iter()
            .map(|&(sp, m)| (sp, 100.0 * m.efficiency))
            .collect(),
    ));
    ctx.write("torque_efficiency.svg", &fig_e.render())?;
    let v_pts: Vec<(f64, f64)> = pts.iter().map(|&(sp, m)| (sp, -m.velocity)).collect();
    let e_pts: Vec<(f64, f64)> = pts.iter().map(|&(sp, m)| (sp, m.efficiency)).collect();
    let near = |sp: f64| {
        pts.iter()
            .min_by(|a, b| (a.0 / sp).ln().abs().total_cmp(&(b.0 / sp).ln().abs()))
            .map(|p| p.1)
    };
    let mut rows = Vec::new();
    if let (Some(pv), Some(pe)) = (peak(&v_pts), peak(&e_pts)) {
        let ev = near(pv.0).map_or(f64::NAN, rel_v) * pv.1;
        let ee = near(pe.0).map_or(f64::NAN, rel_eta) * pe.1;
        let last = pts[pts.len() - 1];
        rows.push(Row {
            exp: 8,
            claim: "Torque with a 60 deg maximum angle: a peak in speed and in efficiency, at slightly different Sp".into(),
            ours: format!(
                "speed peak at Sp {} (|v| = {} lengths per cycle); efficiency peak at Sp {}",
                g(pv.0),
                pm(pv.1, ev),
                g(pe.0)
            ),
            verdict: Verdict::from((pe.0 / pv.0 - 1.0).abs() > 0.05),
            note: format!(
                "linear theory at the B for 60 deg: speed peak at Sp {}, efficiency peak at Sp {}",
                peak(&th.iter().map(|t| (t.0, t.1)).collect::<Vec<_>>()).map_or("-".into(), |p| g(p.0)),
                peak(&th.iter().map(|t| (t.0, t.2)).collect::<Vec<_>>()).map_or("-".into(), |p| g(p.0))
            ),
        });
        rows.push(Row {
            exp: 8,
            claim: "The peak efficiency is below 1 %".into(),
            ours: format!(
                "peak efficiency {} % at Sp {}; at Sp {} it is {} of the peak",
                pm(100.0 * pe.1, 100.0 * ee),
                g(pe.0),
                g(last.0),
                g(last.1.efficiency / pe.1)
            ),
            verdict: Verdict::from(pe.1 + 2.0 * ee < 0.01),
            note: failed_note(&grid, |sp| status(get(sp))).trim().to_string(),
        });
    }
    Ok(Section {
        exp: 8,
        title: "Torque drive at 60 degrees (fig. torque)".into(),
        text: "A couple B sin(omega t) on the first two beads with B found (per Sp) so that the \
               tangent angle at the driven end swings by ±60 degrees. Dashed: the linear theory \
               at the B that gives 60 degrees in the theory (far outside its small-angle range)."
            .into(),
        figures: vec![
            (
                "torque_velocity.svg".into(),
                "Torque drive: velocity against Sp".into(),
            ),
            (
                "torque_efficiency.svg".into(),
                "Torque drive: efficiency against Sp".into(),
            ),
        ],
        csvs: vec!["torque.csv".into()],
        rows,
    })
}

// ------------------------------- 9. efficiency beyond 60 degrees and L/2

/// One series of the efficiency-beyond study.
struct Setting {
    name: String,
    sps: Vec<f64>,
    spec: Box<dyn Fn(f64) -> SpecInput>,
}

fn beyond_settings(mode: Mode) -> Vec<Setting> {
    let v = |x: &[f64]| x.to_vec();
    let [angles, angle_sps, heaves, heave_sps, factors, factor_sps] = match mode {
        Mode::Quick => [
            v(&[90.0, 120.0]),
            v(&[2.5, 3.5]),
            v(&[0.8]),
            v(&[3.0, 4.0]),
            v(&[1.5]),
            v(&[3.5]),
        ],
        Mode::Full => [
            v(&[75.0, 90.0, 105.0, 120.0]),
            v(&[2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0]),
            v(&[0.6, 0.8, 1.0]),
            v(&[2.0, 3.0, 4.0, 5.0, 6.0, 8.0]),
            v(&[1.25, 1.5, 2.0]),
            v(&[3.0, 3.5, 4.0]),
        ],
    };
    let mut out = Vec::new();
    for a in angles {
        out.push(Setting {
            name: format!("torque {a} deg"),
            sps: angle_sps.clone(),
            spec: Box::new(move |sp| torque_angle(mode, sp, a)),
        });
    }
    for f in factors {
        out.push(Setting {
            name: format!("torque {f} x B_lin(120 deg)"),
            sps: factor_sps.clone(),
            spec: Box::new(move |sp| {
                let b = torque_for_angle(sp, 120.0).unwrap_or(1.0) * f;
                torque_b(mode, sp, b)
            }),
        });
    }
    for h in heaves {
        out.push(Setting {
            name: format!("heave h0 = {h} L"),
            sps: heave_sps.clone(),
            spec: Box::new(move |sp| heave(mode, sp, h)),
        });
    }
    out
}

fn plan_beyond(mode: Mode) -> Vec<Job> {
    beyond_settings(mode)
        .iter()
        .flat_map(|s| {
            s.sps
                .iter()
                .map(|&sp| Job::new(format!("9 {} Sp {sp}", s.name), (s.spec)(sp)))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// A run's answer is unresolved when its estimated error exceeds this (relative).
const UNRESOLVED: f64 = 0.1;

fn report_beyond(ctx: &Ctx) -> Result<Section, String> {
    let mut lines = Vec::new();
    let mut fig = Figure::new(
        "Efficiency beyond 60 deg (torque) and h0 = L/2 (heave)",
        Axis::log("Sp"),
        Axis::linear("efficiency (%)"),
    );
    let mut best: Option<(f64, f64, String, f64)> = None;
    let mut unstable_pts = Vec::new();
    let mut unstable_list = Vec::new();
    for (k, s) in beyond_settings(ctx.mode).iter().enumerate() {
        let mut pts = Vec::new();
        for &sp in &s.sps {
            let o = ctx.results.get(&(s.spec)(sp));
            let st = match o {
                Ok(m) if m.converged && rel_eta(m) <= UNRESOLVED && rel_v(m) <= UNRESOLVED => {
                    "stable".to_string()
                }
                Ok(m) if m.converged => format!(
                    "unresolved (estimated error {})",
                    pct(rel_eta(m).max(rel_v(m)))
                ),
                other => status(other),
            };
            match o {
                Ok(m) => {
                    lines.push(format!(
                        "{},{sp},{st},{},{},{},{},{},{},{}",
                        s.name,
                        m.efficiency,
                        m.efficiency_err,
                        m.velocity,
                        m.velocity_err,
                        m.end_angle_deg,
                        m.drive_amplitude,
                        m.cycles_run
                    ));
                    if st == "stable" {
                        pts.push((sp, 100.0 * m.efficiency));
                        if best.as_ref().is_none_or(|b| m.efficiency > b.0) {
                            best = Some((m.efficiency, m.efficiency_err, s.name.clone(), sp));
                        }
                    } else {
                        unstable_pts.push((sp, 100.0 * m.efficiency));
                        unstable_list.push(format!("{} at Sp {}: {st}", s.name, g(sp)));
                    }
                }
                Err(f) => {
                    lines.push(format!("{},{sp},{st},,,,,,,", s.name));
                    unstable_list.push(format!(
                        "{} at Sp {}: {} ({})",
                        s.name,
                        g(sp),
                        st,
                        f.message
                    ));
                }
            }
        }
        fig = fig.curve(Curve::new(
            &s.name,
            COLORS[k % COLORS.len()],
            Style::LineMarkers,
            pts,
        ));
    }
    fig = fig.curve(Curve::new(
        "unstable or unresolved",
        "black",
        Style::OpenMarkers,
        unstable_pts,
    ));
    ctx.csv(
        "efficiency_beyond.csv",
        "setting,sp,status,efficiency,efficiency_err,velocity,velocity_err,end_angle_deg,drive_amplitude,cycles_run",
        &lines,
    )?;
    ctx.write("efficiency_beyond.svg", &fig.render())?;
    let ours = match &best {
        Some((e, de, name, sp)) => format!(
            "largest efficiency of a stable run {} % ({name}, Sp {}); unstable or unresolved: {}",
            pm(100.0 * e, 100.0 * de),
            g(*sp),
            if unstable_list.is_empty() {
                "none".to_string()
            } else {
                unstable_list.len().to_string()
            }
        ),
        None => "no stable run".into(),
    };
    let agrees = best
        .as_ref()
        .is_some_and(|(e, de, _, _)| (e - 0.02).abs() <= 0.005 + 2.0 * de);
    Ok(Section {
        exp: 9,
        title: "Efficiency beyond 60 degrees and h0 = L/2".into(),
        text: format!(
            "Torque at end-angle amplitudes 75 to 120 degrees (the spec's limit), torque given \
             directly at 1.25 to 2 times the linear theory's B for 120 degrees, and heave at \
             h0 = 0.6 to 1.0 L. A run that fails or does not converge counts as unstable; one \
             whose estimated error exceeds {} as unresolved (open circles). Unstable or \
             unresolved runs: {}.",
            pct(UNRESOLVED),
            if unstable_list.is_empty() {
                "none".to_string()
            } else {
                unstable_list.join("; ")
            }
        ),
        figures: vec![(
            "efficiency_beyond.svg".into(),
            "Efficiency at large amplitudes".into(),
        )],
        csvs: vec!["efficiency_beyond.csv".into()],
        rows: vec![Row {
            exp: 9,
            claim: "Above 60 deg (torque) or beyond h0 = L/2 (heave) the efficiency reaches about 2 % before the motion becomes unstable".into(),
            ours,
            verdict: Verdict::from(agrees),
            note: if agrees {
                String::new()
            } else {
                "power is the drive's work, and at small amplitude the same efficiency matches the exact theory within 1 % (exp. 2); the paper does not give its normalisation (with xi_perp in place of xi_par it would be 1.5 times ours). Beyond 120 deg the driven end flips over (end-angle swing ~220 deg) and the efficiency collapses".into()
            },
        }],
    })
}

// ------------------------------------------------- 10. the actin example

/// The actin filament of the paper's example, and the assumptions.
pub struct Actin {
    pub length_um: f64,
    pub rigidity_pn_um2: f64,
    pub viscosity_pa_s: f64,
    pub radius_um: f64,
    pub frequency_hz: f64,
    pub amplitude: f64,
}

pub const ACTIN: Actin = Actin {
    length_um: 50.0,
    // Persistence length ~16 um times kT = 4.1e-3 pN um.
    rigidity_pn_um2: 0.065,
    viscosity_pa_s: 1e-3,
    radius_um: 0.004,
    frequency_hz: 1.0,
    amplitude: 0.25,
};

impl Actin {
    fn log(&self) -> f64 {
        (self.length_um / self.radius_um).ln()
    }

    /// xi_perp = 4 pi eta / (ln(L / r) + 1/2), pN s / um^2 (Pa s = pN s / um^2).
    pub fn xi_perp(&self) -> f64 {
        4.0 * PI * self.viscosity_pa_s / (self.log() + 0.5)
    }

    /// xi_par = 2 pi eta / (ln(L / r) - 1/2).
    pub fn xi_par(&self) -> f64 {
        2.0 * PI * self.viscosity_pa_s / (self.log() - 0.5)
    }

    /// Sp = L (omega xi_perp / k)^(1/4).
    pub fn sp(&self) -> f64 {
        self.length_um
            * (2.0 * PI * self.frequency_hz * self.xi_perp() / self.rigidity_pn_um2).powf(0.25)
    }

    /// um/s of a velocity in lengths per cycle.
    pub fn um_per_s(&self, v: f64) -> f64 {
        v * self.length_um * self.frequency_hz
    }
}

fn actin_ratios() -> [f64; 2] {
    [GAMMA, ACTIN.xi_perp() / ACTIN.xi_par()]
}

fn plan_actin(mode: Mode) -> Vec<Job> {
    let sp = ACTIN.sp();
    actin_ratios()
        .iter()
        .map(|&r| {
            Job::new(
                format!("10 actin drag ratio {}", g(r)),
                heave_with(mode, sp, ACTIN.amplitude, r, None),
            )
        })
        .collect()
}

fn report_actin(ctx: &Ctx) -> Result<Section, String> {
    let a = &ACTIN;
    let sp = a.sp();
    let mut lines = Vec::new();
    let mut rows = vec![Row {
        exp: 10,
        claim: "Actin, 50 um, 1 Hz, amplitude 25 % of the length: Sp (not stated; much higher than 4)".into(),
        ours: format!(
            "Sp = {} from k = {} pN um^2, eta = 1 mPa s, r = 4 nm, xi_perp = 4 pi eta / (ln(L/r) + 1/2) = {} pN s/um^2",
            g(sp),
            g(a.rigidity_pn_um2),
            g2(a.xi_perp())
        ),
        verdict: Verdict::Info,
        note: format!(
            "k = 0.06 to 0.07 pN um^2 gives Sp {} to {}",
            g(sp * (a.rigidity_pn_um2 / 0.07).powf(0.25)),
            g(sp * (a.rigidity_pn_um2 / 0.06).powf(0.25))
        ),
    }];
    let mut curve_sim = Vec::new();
    for (k, &r) in actin_ratios().iter().enumerate() {
        let th = th_heave(sp, a.amplitude, r)?;
        let th_um = a.um_per_s(th.velocity);
        let o = ctx
            .results
            .get(&heave_with(ctx.mode, sp, a.amplitude, r, None));
        let (sim_um, sim_err, st) = match o {
            Ok(m) => (
                a.um_per_s(m.velocity),
                a.um_per_s(m.velocity_err),
                status(o),
            ),
            Err(_) => (f64::NAN, f64::NAN, status(o)),
        };
        lines.push(format!(
            "{sp},{r},{},{th_um},{sim_um},{sim_err},{},{st}",
            a.amplitude,
            sim_um / th_um
        ));
        curve_sim.push((r, sim_um.abs()));
        let ratio = sim_um / th_um;
        let ratio_err = (sim_err / th_um).abs();
        if k == 0 {
            rows.push(Row {
                exp: 10,
                claim: "Small-deviation estimate of the speed: about 1.7 um/s".into(),
                ours: format!(
                    "{} um/s (linear theory at Sp {}, drag ratio 1.5, h0 = 0.25 L)",
                    g(th_um.abs()),
                    g(sp)
                ),
                verdict: Verdict::from((th_um.abs() / 1.7 - 1.0).abs() <= 0.1),
                note: "assumed drag ratio 1.5 (the paper's); velocity towards the driven end"
                    .into(),
            });
            rows.push(Row {
                exp: 10,
                claim: "The simulation gives about a quarter of that estimate".into(),
                ours: format!(
                    "{} um/s, {} of the estimate",
                    pm(sim_um.abs(), sim_err),
                    pm(ratio, ratio_err)
                ),
                verdict: Verdict::from((ratio - 0.25).abs() <= 0.06 + 2.0 * ratio_err),
                note: "same scene as exp. 5 at h0 = 0.25 near Sp 30 (converged in beads and steps); the paper's phrase \"a reduction by a factor 1/4\" may also mean to 3/4".into(),
            });
        } else {
            rows.push(Row {
                exp: 10,
                claim: "(not in the paper) with the slender-body drag ratio instead of 1.5".into(),
                ours: format!(
                    "drag ratio {} (xi_par = 2 pi eta / (ln(L/r) - 1/2)): estimate {} um/s, simulation {} um/s ({} of it)",
                    g(r),
                    g(th_um.abs()),
                    pm(sim_um.abs(), sim_err),
                    g(ratio)
                ),
                verdict: Verdict::Info,
                note: String::new(),
            });
        }
    }
    ctx.csv(
        "actin.csv",
        "sp,drag_ratio,amplitude,theory_um_per_s,simulation_um_per_s,simulation_err_um_per_s,ratio,status",
        &lines,
    )?;
    // The actin point on the h0 = 0.25 curve of exp. 5 (speed in um/s against Sp).
    let grid = large_grid(ctx.mode);
    let curve: Vec<(f64, f64)> =
        ok_points(&grid, |s| ctx.results.get(&heave(ctx.mode, s, a.amplitude)))
            .iter()
            .map(|&(s, m)| (s, -a.um_per_s(m.velocity)))
            .collect();
    let th_curve: Vec<(f64, f64)> = logspace(grid[0], grid[grid.len() - 1] * 1.1, 80)
        .into_iter()
        .map(|s| th_heave(s, a.amplitude, GAMMA).map(|t| (s, -a.um_per_s(t.velocity))))
        .collect::<Result<_, _>>()?;
    let fig = Figure::new(
        "Actin, 50 um at 1 Hz, h0 = 0.25 L: speed if only Sp varied",
        Axis::log("Sp"),
        Axis::log("speed (um/s)"),
    )
    .curve(Curve::dashed("linear theory", "black", th_curve))
    .curve(Curve::line_markers(
        "simulation, h0 = 0.25 L",
        COLORS[0],
        curve,
    ))
    .curve(Curve::markers(
        "actin, Sp from lab values",
        COLORS[1],
        vec![(sp, curve_sim.first().map_or(f64::NAN, |c| c.1))],
    ));
    ctx.write("actin.svg", &fig.render())?;
    Ok(Section {
        exp: 10,
        title: "The actin example".into(),
        text: format!(
            "A 50 um actin filament (bending rigidity {} pN um^2, i.e. persistence length about \
             16 um), radius 4 nm, in water (1 mPa s), driven by heave at 1 Hz with h0 = 0.25 L. \
             Drag per length from slender-body theory for a rod of length L and radius r \
             (Batchelor 1970, Cox 1970, as quoted by Lauga and Powers, Rep. Prog. Phys. 72, \
             096601 (2009)): xi_perp = 4 pi eta / (ln(L/r) + 1/2), xi_par = 2 pi eta / \
             (ln(L/r) - 1/2). The speed is v L f with v in lengths per cycle. The paper's drag \
             ratio 1.5 is assumed for the comparison; the slender-body ratio {} is shown too. \
             The plot puts the actin point on the h0 = 0.25 L curve of experiment 5 in um/s.",
            g(a.rigidity_pn_um2),
            g(a.xi_perp() / a.xi_par())
        ),
        figures: vec![("actin.svg".into(), "The actin example".into())],
        csvs: vec!["actin.csv".into()],
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_of_a_parabola_in_ln_x() {
        let pts: Vec<(f64, f64)> = [1.0f64, 1.5, 2.25, 3.375, 5.0625]
            .iter()
            .map(|&x| (x, 1.0 - (x.ln() - 3f64.ln()).powi(2)))
            .collect();
        let (x, y) = peak(&pts).expect("a peak");
        assert!((x - 3.0).abs() < 1e-9 && (y - 1.0).abs() < 1e-9, "{x} {y}");
        assert_eq!(peak(&[(1.0, 2.0), (2.0, 1.0)]), Some((1.0, 2.0)));
        // Samples too far apart for a parabola: the largest sample.
        assert_eq!(
            peak(&[(1.0, 1.0), (4.0, 2.0), (16.0, 1.5)]),
            Some((4.0, 2.0))
        );
    }

    #[test]
    fn first_harmonic_recovers_the_complex_amplitude() {
        let omega = 3.0;
        let h = Complex::new(0.3, -0.4);
        let t: Vec<f64> = (0..10)
            .map(|k| 0.1 + k as f64 * 2.0 * PI / omega / 10.0)
            .collect();
        let w = Waveform {
            phase: vec![0.0; 10],
            t: t.clone(),
            x: vec![vec![0.0]; 10],
            y: t.iter()
                .map(|&t| vec![(h * Complex::from_polar(1.0, omega * t)).re])
                .collect(),
        };
        let y1 = first_harmonic(&w, omega);
        assert!((y1[0] - h).norm() < 1e-12, "{:?}", y1[0]);
    }

    #[test]
    fn actin_sperm_number_and_the_paper_estimate() {
        let sp = ACTIN.sp();
        assert!((29.0..30.5).contains(&sp), "Sp {sp}");
        let v = th_heave(sp, 0.25, GAMMA).expect("theory").velocity;
        // The paper: about 1.7 um/s from the small-deviation model.
        assert!(
            (ACTIN.um_per_s(v).abs() - 1.7).abs() < 0.1,
            "{}",
            ACTIN.um_per_s(v)
        );
    }

    #[test]
    fn snapshots_divide_the_steps_per_cycle() {
        for mode in [Mode::Quick, Mode::Full] {
            let (_, steps) = resolution(mode, 4.0, false);
            assert_eq!(steps % snapshots(mode), 0);
        }
    }
}
