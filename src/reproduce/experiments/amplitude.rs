//! Experiment 6: the velocity against amplitude ("ampli").

use super::*;

experiment!(Amplitude, plan_amplitude, AmplitudeRuns, report_amplitude);

pub(super) const AMP_SP: f64 = 4.0;

pub(super) fn amp_grid(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![0.01, 0.1, 0.2, 0.3, 0.5, 0.6],
        Mode::Full => vec![
            0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.7, 0.8,
            1.0,
        ],
    }
}

/// The top of the paper's range of amplitudes in fig. "ampli".
pub(super) const PAPER_MAX_H0: f64 = 0.6;

/// The runs of experiment 6: heave at Sp [`AMP_SP`] on the h0 grid.
pub(super) struct AmplitudeRuns(Series);

pub(super) fn plan_amplitude(mode: Mode, runs: &mut Plan) -> AmplitudeRuns {
    AmplitudeRuns(Series::plan(runs, amp_grid(mode), |h0| {
        (format!("6 amplitude h0 {h0}"), heave(mode, AMP_SP, h0))
    }))
}

/// A line of `amplitude.csv`.
#[derive(Serialize, Default)]
pub(super) struct AmplitudeRow {
    h0: f64,
    velocity: f64,
    velocity_err: f64,
    theory_velocity: f64,
    ratio_to_theory: f64,
    ratio_err: f64,
    local_slope: f64,
    efficiency: f64,
    efficiency_err: f64,
    end_angle_deg: f64,
    converged: bool,
}

pub(super) fn report_amplitude(runs: &AmplitudeRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let grid = runs.0.xs();
    let pts = ok_points(&runs.0.outcomes(ctx.results));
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
        lines.push(AmplitudeRow {
            h0,
            velocity: m.velocity,
            velocity_err: m.velocity_err,
            theory_velocity: th,
            ratio_to_theory: ratio,
            ratio_err: rel_v(m) * ratio.abs(),
            local_slope: local,
            efficiency: m.efficiency,
            efficiency_err: m.efficiency_err,
            end_angle_deg: m.end_angle_deg,
            converged: m.converged,
        });
    }
    ctx.csv("amplitude.csv", &lines)?;
    let dense = logspace(grid[0] * 0.9, grid[grid.len() - 1] * 1.1, 50);
    let th_line = theory_at(&dense, |h0| Ok(-th_heave(AMP_SP, h0, GAMMA)?.velocity))?;
    let sim = column(&pts, |m| -m.velocity);
    let mut fig = against_theory(
        "Velocity against amplitude, heave at Sp = 4 (fig. ampli)",
        Axis::log("h0 / L"),
        Axis::log("-velocity (lengths per cycle)"),
        ("linear theory (h0^2)", th_line),
    )
    .curve(Curve::markers("simulation", COLORS[1], sim));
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
    ctx.write("amplitude.svg", fig.render())?;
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
