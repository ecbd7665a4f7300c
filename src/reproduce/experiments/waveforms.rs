//! Experiment 1: the small-amplitude waveforms (the paper's fig. 2).

use super::*;

experiment!(Waveforms, plan_waveforms, WaveformRuns, report_waveforms);

pub(super) const WAVE_SP: [f64; 3] = [2.46, 4.29, 22.61];

/// The runs of experiment 1: a waveform at each Sp of [`WAVE_SP`].
pub(super) struct WaveformRuns(Series);

pub(super) fn plan_waveforms(mode: Mode, runs: &mut Plan) -> WaveformRuns {
    WaveformRuns(Series::plan(runs, WAVE_SP, |sp| {
        (
            format!("1 waveform Sp {sp}"),
            heave_with(mode, sp, SMALL, GAMMA, Some(snapshots(mode))),
        )
    }))
}

/// Shape measures of a waveform's first harmonic Y1(s) (or of the theory's H(s)).
pub(super) struct ShapeStats {
    /// Interior minimum of |Y1| / h0 and where.
    min_amp: f64,
    min_at: f64,
    /// Phase change along the filament, unwrapped, radians.
    phase_change: f64,
    /// First s where |Y1| < h0 / e, if any.
    decay_at: Option<f64>,
}

pub(super) fn shape_stats(s: &[f64], y1: &[Complex<f64>], h0: f64) -> ShapeStats {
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

/// Snapshot curves of a waveform, x shifted so the driven end's mean x is 0,
/// at most `max_points` vertices each.
pub(super) fn snapshot_curves(w: &Waveform, color: &'static str, max_points: usize) -> Vec<Curve> {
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

/// A line of `waveform_sp*.csv` and of `largewave.csv` (experiment 7):
/// one bead of one snapshot; `y_linear_theory` only in the former.
#[derive(Serialize, Default)]
pub(super) struct SnapshotRow {
    pub snapshot: usize,
    pub phase: f64,
    pub bead: usize,
    pub s: f64,
    pub x: f64,
    pub y: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y_linear_theory: Option<f64>,
}

pub(super) fn report_waveforms(runs: &WaveformRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let mut rows = Vec::new();
    let mut figures = Vec::new();
    let mut csvs = Vec::new();
    let h0 = SMALL;
    for (idx, (sp, o)) in runs.0.outcomes(ctx.results).into_iter().enumerate() {
        let claim = match idx {
            0 => "Sp 2.46: bending dominates; the filament pivots about a fixed point (almost reciprocal motion)",
            1 => "Sp 4.29: a damped wave travels along the filament (not reciprocal)",
            _ => "Sp 22.61: the travelling wave is damped within a short length",
        };
        let Some((m, w)) = with_waveform(o) else {
            rows.push(no_waveform(1, claim, o));
            continue;
        };
        let n = w.x.first().map_or(0, Vec::len);
        let s: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let shape = LinearShape::new(DriveKind::Heave, sp, h0)?;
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
                lines.push(SnapshotRow {
                    snapshot: k,
                    phase: w.phase[k],
                    bead: i,
                    s: s[i],
                    x: x[i] - x_ref,
                    y: y[i],
                    y_linear_theory: Some(shape.displacement(s[i], w.t[k])),
                });
            }
        }
        ctx.csv(&format!("{file}.csv"), &lines)?;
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
        ctx.write(&format!("{file}.svg"), fig.render())?;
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
