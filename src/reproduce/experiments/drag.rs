//! Experiment 4: equal and swapped drags.

use super::*;

experiment!(Drag, plan_drag, DragRuns, report_drag);

pub(super) fn drag_sps(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![4.0],
        Mode::Full => vec![1.5, 4.0, 10.0],
    }
}

pub(super) const RATIOS: [f64; 3] = [GAMMA, 1.0, 1.0 / GAMMA];

/// The runs of experiment 4: at each Sp, h0 = 0.01 at each of [`RATIOS`]
/// (the first, the paper's 1.5, is the one the others are divided by).
pub(super) struct DragRuns(Vec<(f64, Series)>);

pub(super) fn plan_drag(mode: Mode, runs: &mut Plan) -> DragRuns {
    DragRuns(
        drag_sps(mode)
            .into_iter()
            .map(|sp| {
                let by_ratio = Series::plan(runs, RATIOS, |r| {
                    (
                        format!("4 drag ratio {} Sp {sp}", g(r)),
                        heave_with(mode, sp, SMALL, r, None),
                    )
                });
                (sp, by_ratio)
            })
            .collect(),
    )
}

/// A line of `drag_ratio.csv`.
#[derive(Serialize, Default)]
pub(super) struct DragRow {
    sp: f64,
    drag_ratio: f64,
    velocity: f64,
    velocity_err: f64,
    raw_velocity: f64,
    raw_velocity_err: f64,
    theory_velocity: f64,
    #[serde(rename = "ratio_to_gamma_1.5")]
    ratio_to_gamma: f64,
    ratio_err: f64,
    theory_ratio: f64,
}

pub(super) fn report_drag(runs: &DragRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let sps: Vec<f64> = runs.0.iter().map(|(sp, _)| *sp).collect();
    let mut lines = Vec::new();
    let mut equal_worst: Option<f64> = None;
    let mut swapped = Vec::new();
    let mut curves = Vec::new();
    for (k, (sp, by_ratio)) in runs.0.iter().enumerate() {
        let sp = *sp;
        let outcomes = by_ratio.outcomes(ctx.results);
        let Some((_, Ok(base))) = outcomes.first().copied() else {
            continue;
        };
        let mut pts = Vec::new();
        for (r, o) in outcomes {
            let Ok(m) = o else { continue };
            let th = th_heave(sp, SMALL, r)?.velocity;
            let ratio = m.velocity / base.velocity;
            let ratio_err =
                (m.velocity_err + ratio.abs() * base.velocity_err) / base.velocity.abs();
            lines.push(DragRow {
                sp,
                drag_ratio: r,
                velocity: m.velocity,
                velocity_err: m.velocity_err,
                raw_velocity: m.raw_velocity,
                raw_velocity_err: m.raw_velocity_err,
                theory_velocity: th,
                ratio_to_gamma: ratio,
                ratio_err,
                theory_ratio: (r - 1.0) / (GAMMA - 1.0),
            });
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
    ctx.csv("drag_ratio.csv", &lines)?;
    // The theory's ratio (gamma - 1) / 0.5 is a line: its ends suffice.
    let theory = vec![(0.5, -1.0), (2.0, 2.0)];
    let mut fig = against_theory(
        "Velocity against drag ratio, heave h0 = 0.01 L",
        Axis::linear("drag ratio xi_perp / xi_par"),
        Axis::linear("velocity / velocity at drag ratio 1.5"),
        ("linear theory, (gamma - 1) / 0.5", theory),
    );
    for c in curves {
        fig = fig.curve(c);
    }
    ctx.write("drag_ratio.svg", fig.render())?;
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
