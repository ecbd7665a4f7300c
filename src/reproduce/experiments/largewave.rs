//! Experiment 7: the large-amplitude waveform ("largewave").

use super::*;

experiment!(LargeWave, plan_largewave, LargeWaveRuns, report_largewave);

pub(super) const LW_SP: f64 = 2.8;
pub(super) const LW_H0: f64 = 0.6;

/// The run of experiment 7: heave h0 = [`LW_H0`] at Sp [`LW_SP`], with
/// its waveform.
pub(super) struct LargeWaveRuns(RunId);

pub(super) fn plan_largewave(mode: Mode, runs: &mut Plan) -> LargeWaveRuns {
    LargeWaveRuns(runs.add(
        "7 large waveform",
        heave_with(mode, LW_SP, LW_H0, GAMMA, Some(snapshots(mode))),
    ))
}

pub(super) fn report_largewave(runs: &LargeWaveRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let o = ctx.results.get(runs.0);
    let claim = "h0 = 0.6 L at Sp 2.8: shapes far from straight; often not single-valued (not a function y(x))";
    let row = match with_waveform(o) {
        Some((m, w)) => {
            let mut lines = Vec::new();
            let mut folded = 0;
            let mut max_psi: f64 = 0.0;
            let x_ref = w.x.iter().map(|x| x[0]).sum::<f64>() / w.x.len() as f64;
            for (k, (x, y)) in w.x.iter().zip(&w.y).enumerate() {
                let n = x.len();
                let mut back = false;
                for i in 0..n {
                    lines.push(SnapshotRow {
                        snapshot: k,
                        phase: w.phase[k],
                        bead: i,
                        s: i as f64 / (n - 1) as f64,
                        x: x[i] - x_ref,
                        y: y[i],
                        y_linear_theory: None,
                    });
                    if i + 1 < n {
                        let (dx, dy) = (x[i + 1] - x[i], y[i + 1] - y[i]);
                        max_psi = max_psi.max(dy.atan2(dx).abs());
                        back |= dx < 0.0;
                    }
                }
                folded += usize::from(back);
            }
            ctx.csv("largewave.csv", &lines)?;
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
            ctx.write("largewave.svg", fig.render())?;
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
        None => no_waveform(7, claim, o),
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
