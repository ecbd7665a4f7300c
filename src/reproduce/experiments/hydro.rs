//! Experiment 11, past the paper: what hydrodynamic interactions change.
//! Heave h0 0.1 against Sp with the RPY bead model at a = 0.03 and 0.01
//! beside local drag at the same filament's gamma(a) (docs/model.md,
//! "Hydrodynamics"), each to a tolerance; and the small-amplitude shape
//! of the RPY filament against the local linear theory's (whose shape
//! does not depend on the drag ratio).

use super::*;
use crate::sim::drag::rpy::local_drag_ratio;
use crate::sim::model::{HydrodynamicsInput, HydrodynamicsModel};

experiment!(Hydro, plan_hydro, HydroRuns, report_hydro);

/// The radii a / L compared.
const RADII: [f64; 2] = [0.03, 0.01];
/// The heave amplitude of the Sp series.
const H0: f64 = 0.1;
/// The small amplitude, radius and Sp of the shape's run.
const SHAPE: (f64, f64, f64) = (0.01, 0.03, 4.0);

fn hydro_sps(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![2.0, 4.0, 8.0],
        Mode::Full => vec![1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0],
    }
}

fn tolerance(mode: Mode) -> f64 {
    match mode {
        Mode::Quick => 1e-2,
        Mode::Full => 3e-3,
    }
}

/// The RPY model of radius `a`.
fn rpy(a: f64) -> HydrodynamicsInput {
    HydrodynamicsInput {
        model: HydrodynamicsModel::Rpy,
        radius: Some(a),
    }
}

/// Heave h0 at `sp` to the mode's tolerance: RPY of radius `a`, or local
/// drag at gamma(a).
fn hydro_spec(mode: Mode, sp: f64, a: f64, interactions: bool) -> SpecInput {
    let base = SpecInput {
        tolerance: Some(tolerance(mode)),
        ..SpecInput::new(DriveInput::Heave { amplitude: H0 }, sp)
    };
    if interactions {
        SpecInput {
            hydrodynamics: Some(rpy(a)),
            ..base
        }
    } else {
        SpecInput {
            drag_ratio: Some(local_drag_ratio(a)),
            ..base
        }
    }
}

/// The runs of experiment 11: per radius, the RPY and the local series,
/// and the small-amplitude shape's run.
pub(super) struct HydroRuns {
    series: Vec<(f64, Series, Series)>,
    shape: RunId,
}

pub(super) fn plan_hydro(mode: Mode, runs: &mut Plan) -> HydroRuns {
    let sps = hydro_sps(mode);
    let series = RADII
        .iter()
        .map(|&a| {
            let plan_one = |runs: &mut Plan, on: bool| {
                let name = if on { "RPY" } else { "local" };
                Series::plan(runs, sps.clone(), |sp| {
                    (
                        format!("11 {name} a {a} Sp {sp}"),
                        hydro_spec(mode, sp, a, on),
                    )
                })
            };
            let with = plan_one(runs, true);
            let without = plan_one(runs, false);
            (a, with, without)
        })
        .collect();
    let (h0, a, sp) = SHAPE;
    let spec = SpecInput {
        beads: Some(41),
        steps_per_cycle: Some(200),
        hydrodynamics: Some(rpy(a)),
        outputs: Some(OutputsRequest {
            waveform: Some(WaveformRequest { snapshots: 20 }),
            time_series: None,
        }),
        ..SpecInput::new(DriveInput::Heave { amplitude: h0 }, sp)
    };
    let shape = runs.add(format!("11 RPY shape a {a} Sp {sp} h0 {h0}"), spec);
    HydroRuns { series, shape }
}

/// A line of `hydrodynamics.csv`.
#[derive(Serialize, Default)]
pub(super) struct HydroRow {
    model: String,
    radius: f64,
    drag_ratio: f64,
    sp: f64,
    velocity: f64,
    velocity_err: f64,
    efficiency: f64,
    efficiency_err: f64,
    power: f64,
    power_err: f64,
    beads: usize,
    steps_per_cycle: usize,
}

/// The peak of |velocity| and of the efficiency over Sp, and the
/// velocity at Sp 4, of one series' succeeded runs.
struct Summary {
    fastest: Option<Point>,
    most_efficient: Option<Point>,
    at_sp4: Option<(f64, f64)>,
}

fn summary(points: &[(f64, &Measured)]) -> Summary {
    let speed: Vec<Point> = points
        .iter()
        .map(|(sp, m)| (*sp, m.velocity.abs()))
        .collect();
    let eff: Vec<Point> = points.iter().map(|(sp, m)| (*sp, m.efficiency)).collect();
    Summary {
        fastest: peak(&speed),
        most_efficient: peak(&eff),
        at_sp4: points
            .iter()
            .find(|(sp, _)| *sp == 4.0)
            .map(|(_, m)| (m.velocity, m.velocity_err)),
    }
}

fn rows_of(model: &str, a: f64, points: &[(f64, &Measured)], out: &mut Vec<HydroRow>) {
    for (sp, m) in points {
        out.push(HydroRow {
            model: model.into(),
            radius: a,
            drag_ratio: local_drag_ratio(a),
            sp: *sp,
            velocity: m.velocity,
            velocity_err: m.velocity_err,
            efficiency: m.efficiency,
            efficiency_err: m.efficiency_err,
            power: m.power,
            power_err: m.power_err,
            beads: m.beads,
            steps_per_cycle: m.steps_per_cycle,
        });
    }
}

/// A series as a curve with its error bars.
fn curve(
    name: &str,
    color: &'static str,
    dashed: bool,
    pts: &[(f64, &Measured)],
    y: fn(&Measured) -> (f64, f64),
) -> Curve {
    let (points, errors): (Vec<Point>, Vec<f64>) = pts
        .iter()
        .map(|(sp, m)| {
            let (v, e) = y(m);
            ((*sp, v), e)
        })
        .unzip();
    let c = if dashed {
        Curve::dashed(name, color, points)
    } else {
        Curve::line_markers(name, color, points)
    };
    c.with_errors(errors)
}

/// "value unit at Sp x" of a peak, the value times `scale`.
fn peak_text(p: Option<Point>, scale: f64, unit: &str) -> String {
    p.map_or("-".into(), |(x, y)| {
        format!("{}{unit} at Sp {}", g(y * scale), g(x))
    })
}

pub(super) fn report_hydro(runs: &HydroRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let mut lines = Vec::new();
    let mut rows = Vec::new();
    let mut speed = Figure::new(
        "Heave h0 = 0.1: RPY beside local drag at gamma(a)",
        Axis::log("Sp"),
        Axis::linear("-velocity (L per cycle)"),
    );
    let mut eff = Figure::new(
        "Heave h0 = 0.1: efficiency, RPY beside local drag at gamma(a)",
        Axis::log("Sp"),
        Axis::linear("efficiency (%)"),
    );
    for (k, (a, with, without)) in runs.series.iter().enumerate() {
        let w_out = with.outcomes(ctx.results);
        let l_out = without.outcomes(ctx.results);
        let (w, l) = (ok_points(&w_out), ok_points(&l_out));
        rows_of("rpy", *a, &w, &mut lines);
        rows_of("local", *a, &l, &mut lines);
        let color = COLORS[k];
        let gamma = local_drag_ratio(*a);
        speed = speed
            .curve(curve(&format!("RPY a = {a}"), color, false, &w, |m| {
                (-m.velocity, m.velocity_err)
            }))
            .curve(curve(
                &format!("local, gamma {}", g(gamma)),
                color,
                true,
                &l,
                |m| (-m.velocity, m.velocity_err),
            ));
        eff = eff
            .curve(curve(&format!("RPY a = {a}"), color, false, &w, |m| {
                (100.0 * m.efficiency, 100.0 * m.efficiency_err)
            }))
            .curve(curve(
                &format!("local, gamma {}", g(gamma)),
                color,
                true,
                &l,
                |m| (100.0 * m.efficiency, 100.0 * m.efficiency_err),
            ));
        let (sw, sl) = (summary(&w), summary(&l));
        let at4 = match (sw.at_sp4, sl.at_sp4) {
            (Some((v, e)), Some((vl, el))) => format!(
                "; at Sp 4 {} against {} ({} of local)",
                pm(v, e),
                pm(vl, el),
                pct(v / vl)
            ),
            _ => String::new(),
        };
        rows.push(Row {
            exp: 11,
            claim: format!(
                "(past the paper) hydrodynamic interactions at a = {a} against local drag at gamma = {}",
                g(gamma)
            ),
            ours: format!(
                "fastest: RPY {}, local {}; most efficient: RPY {}, local {}{at4}",
                peak_text(sw.fastest, 1.0, " L per cycle"),
                peak_text(sl.fastest, 1.0, " L per cycle"),
                peak_text(sw.most_efficient, 100.0, " %"),
                peak_text(sl.most_efficient, 100.0, " %"),
            ),
            verdict: Verdict::Info,
            note: format!(
                "each run to tolerance {} (its estimated error the bars); {}{}",
                g(tolerance(ctx.mode)),
                failed_note(&w_out),
                failed_note(&l_out)
            ),
        });
    }
    ctx.csv("hydrodynamics.csv", &lines)?;
    ctx.write("hydrodynamics_velocity.svg", speed.render())?;
    ctx.write("hydrodynamics_efficiency.svg", eff.render())?;
    let mut figures = vec![
        (
            "hydrodynamics_velocity.svg".to_string(),
            "Swimming speed against Sp: RPY (solid) and local drag at gamma(a) (dashed)"
                .to_string(),
        ),
        (
            "hydrodynamics_efficiency.svg".to_string(),
            "Efficiency against Sp: RPY (solid) and local drag at gamma(a) (dashed)".to_string(),
        ),
    ];
    shape_row(runs.shape, ctx, &mut rows, &mut figures)?;
    Ok(Section {
        exp: 11,
        title: "Past the paper: what hydrodynamic interactions change".into(),
        text: "Heave h0 = 0.1 L against Sp, with hydrodynamic interactions between the beads \
               (the RPY model at radius a) beside local drag at the same filament's drag ratio \
               gamma(a) = 2 (ln(L/a) - 1/2) / (ln(L/a) + 1/2); the units keep xi_perp = 1 in \
               both, so Sp means the same. Every run is solved to the tolerance; the bars are \
               the estimated errors. The last row compares the small-amplitude shape of the RPY \
               filament (its first harmonic, amplitude and phase along s) with the local linear \
               theory's, which does not depend on the drag ratio."
            .into(),
        figures,
        csvs: vec!["hydrodynamics.csv".into(), "hydrodynamics_shape.csv".into()],
        rows,
    })
}

/// A line of `hydrodynamics_shape.csv`.
#[derive(Serialize, Default)]
pub(super) struct ShapeRow {
    s: f64,
    amplitude_rpy: f64,
    phase_rpy: f64,
    amplitude_local_theory: f64,
    phase_local_theory: f64,
}

/// The RPY filament's small-amplitude shape against the local theory's.
fn shape_row(
    id: RunId,
    ctx: &Ctx,
    rows: &mut Vec<Row>,
    figures: &mut Vec<(String, String)>,
) -> Result<(), ReproduceError> {
    let (h0, a, sp) = SHAPE;
    let claim = format!("(past the paper) the small-amplitude shape with RPY at a = {a}, Sp {sp}, against the local theory's");
    let o = ctx.results.get(id);
    let Some((_, w)) = with_waveform(o) else {
        rows.push(no_waveform(11, &claim, o));
        return Ok(());
    };
    let n = w.x.first().map_or(0, Vec::len);
    let s: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let shape = LinearShape::new(DriveKind::Heave, sp, h0)?;
    let y1 = first_harmonic(w, sp.powi(4));
    let theory: Vec<Complex<f64>> = s.iter().map(|&si| shape.derivative(si, 0)).collect();
    let lines: Vec<ShapeRow> = s
        .iter()
        .zip(y1.iter().zip(&theory))
        .map(|(&si, (r, t))| ShapeRow {
            s: si,
            amplitude_rpy: r.norm() / h0,
            phase_rpy: r.arg(),
            amplitude_local_theory: t.norm() / h0,
            phase_local_theory: t.arg(),
        })
        .collect();
    ctx.csv("hydrodynamics_shape.csv", &lines)?;
    let unwrap = |ph: Vec<f64>| -> Vec<Point> {
        let mut out: Vec<Point> = Vec::with_capacity(ph.len());
        let mut shift = 0.0;
        for (k, p) in ph.iter().enumerate() {
            if let Some(&(_, prev)) = out.last() {
                let d: f64 = p + shift - prev;
                shift -= (d / (2.0 * PI)).round() * 2.0 * PI;
            }
            out.push((s[k], p + shift));
        }
        out
    };
    let amp = |c: &[Complex<f64>]| -> Vec<Point> {
        s.iter().zip(c).map(|(&x, y)| (x, y.norm() / h0)).collect()
    };
    let fig = Figure::new(
        &format!("Small-amplitude shape, Sp {sp}: amplitude |Y1| / h0 and phase (rad)"),
        Axis::linear("s / L"),
        Axis::linear("amplitude / h0, phase (rad)"),
    )
    .curve(Curve::line(
        &format!("RPY a = {a}, amplitude"),
        COLORS[0],
        amp(&y1),
    ))
    .curve(Curve::dashed(
        "local theory, amplitude",
        "black",
        amp(&theory),
    ))
    .curve(Curve::line(
        &format!("RPY a = {a}, phase"),
        COLORS[1],
        unwrap(y1.iter().map(|c| c.arg()).collect()),
    ))
    .curve(Curve::dashed(
        "local theory, phase",
        "#7f7f7f",
        unwrap(theory.iter().map(|c| c.arg()).collect()),
    ));
    ctx.write("hydrodynamics_shape.svg", fig.render())?;
    figures.push((
        "hydrodynamics_shape.svg".into(),
        format!("First harmonic along s at h0 = {h0}, Sp {sp}: RPY a = {a} against the local linear theory"),
    ));
    let tail = |c: &[Complex<f64>]| c.last().map_or(0.0, |z| z.norm() / h0);
    let phase_change =
        |p: Vec<Point>| p.last().map_or(0.0, |l| l.1) - p.first().map_or(0.0, |f| f.1);
    rows.push(Row {
        exp: 11,
        claim,
        ours: format!(
            "tail amplitude {} h0 (local theory {}); phase change along the filament {} rad (theory {})",
            g(tail(&y1)),
            g(tail(&theory)),
            g(phase_change(unwrap(y1.iter().map(|c| c.arg()).collect()))),
            g(phase_change(unwrap(theory.iter().map(|c| c.arg()).collect()))),
        ),
        verdict: Verdict::Info,
        note: format!("{n} beads, 200 steps per cycle; shape error not estimated"),
    });
    Ok(())
}
