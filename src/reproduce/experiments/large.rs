//! Experiment 5: large amplitudes against Sp ("largampli").

use super::*;

experiment!(Large, plan_large, LargeRuns, report_large);

pub(super) const LARGE_H0: [f64; 4] = [0.01, 0.1, 0.25, 0.5];

pub(super) fn large_grid(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![2.0, 3.0, 4.0, 5.0, 10.0, 30.0],
        Mode::Full => vec![
            1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 13.0, 16.0, 20.0, 25.0, 30.0,
        ],
    }
}

/// The runs of experiment 5: for each of [`LARGE_H0`], that amplitude on
/// the Sp grid.
pub(super) struct LargeRuns(Vec<(f64, Series)>);

/// Heave at `h0` on the Sp grid (experiment 10 plans h0 = 0.25 too).
pub(super) fn plan_large_h0(mode: Mode, runs: &mut Plan, h0: f64) -> Series {
    Series::plan(runs, large_grid(mode), |sp| {
        (
            format!("5 large amplitude h0 {h0} Sp {sp}"),
            heave(mode, sp, h0),
        )
    })
}

pub(super) fn plan_large(mode: Mode, runs: &mut Plan) -> LargeRuns {
    LargeRuns(
        LARGE_H0
            .iter()
            .map(|&h0| (h0, plan_large_h0(mode, runs, h0)))
            .collect(),
    )
}

/// A line of `large_amplitude.csv`.
#[derive(Serialize, Default)]
pub(super) struct LargeRow {
    h0: f64,
    sp: f64,
    velocity: f64,
    velocity_err: f64,
    scaled_speed: f64,
    scaled_speed_err: f64,
    theory_scaled_speed: f64,
    raw_velocity: f64,
    raw_velocity_err: f64,
    efficiency: f64,
    efficiency_err: f64,
    end_angle_deg: f64,
    beads: usize,
    steps_per_cycle: usize,
    cycles_run: usize,
    converged: bool,
}

pub(super) fn report_large(runs: &LargeRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let grid = large_grid(ctx.mode);
    let mut lines = Vec::new();
    let mut rows = Vec::new();
    let dense = logspace(grid[0] * 0.9, grid[grid.len() - 1] * 1.1, 120);
    let theory = theory_at(&dense, |sp| {
        Ok(-th_heave(sp, SMALL, GAMMA)?.velocity / (SMALL * SMALL))
    })?;
    let th_peak = peak(&theory).ok_or(ReproduceError::NoPeak {
        curve: "the linear theory's velocity / h0^2",
    })?;
    let last_sp = grid[grid.len() - 1];
    let th_ratio = -th_heave(last_sp, SMALL, GAMMA)?.velocity / (SMALL * SMALL) / th_peak.1;
    let mut fig = against_theory(
        "Velocity / h0^2 against Sp for several amplitudes (fig. largampli)",
        Axis::log("Sp"),
        Axis::log("-velocity / h0^2 (lengths per cycle)"),
        ("linear theory", theory),
    );
    let mut prev_ratio = f64::INFINITY;
    for (k, (h0, series)) in runs.0.iter().enumerate() {
        let h0 = *h0;
        let outcomes = series.outcomes(ctx.results);
        let pts = ok_points(&outcomes);
        let scale = h0 * h0;
        for &(sp, m) in &pts {
            let th = th_heave(sp, h0, GAMMA)?;
            lines.push(LargeRow {
                h0,
                sp,
                velocity: m.velocity,
                velocity_err: m.velocity_err,
                scaled_speed: -m.velocity / scale,
                scaled_speed_err: m.velocity_err / scale,
                theory_scaled_speed: -th.velocity / scale,
                raw_velocity: m.raw_velocity,
                raw_velocity_err: m.raw_velocity_err,
                efficiency: m.efficiency,
                efficiency_err: m.efficiency_err,
                end_angle_deg: m.end_angle_deg,
                beads: m.beads,
                steps_per_cycle: m.steps_per_cycle,
                cycles_run: m.cycles_run,
                converged: m.converged,
            });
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
                note: failed_note(&outcomes),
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
                failed_note(&outcomes)
            ),
        });
    }
    ctx.csv("large_amplitude.csv", &lines)?;
    ctx.write("large_amplitude.svg", fig.render())?;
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
