//! Experiment 3: Wiggins and Goldstein's Y(Sp).

use super::*;

experiment!(YOfSp, plan_y, YRuns, report_y);

/// The runs of experiment 3: experiment 2's h0 = 0.01 on its Sp grid,
/// planned again (the same runs), to recover Y from their velocities.
pub(super) struct YRuns(Series);

pub(super) fn plan_y(mode: Mode, runs: &mut Plan) -> YRuns {
    YRuns(plan_small(mode, runs))
}

/// A line of `y_sp.csv`.
#[derive(Serialize, Default)]
pub(super) struct YRow {
    sp: f64,
    y_theory: f64,
}

pub(super) fn report_y(runs: &YRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let y = theory_at(&logspace(0.2, 100.0, 300), |sp| {
        Ok(th_heave(sp, 1.0, GAMMA)?.y.unwrap_or(f64::NAN))
    })?;
    let lines: Vec<YRow> = y
        .iter()
        .map(|&(sp, y_theory)| YRow { sp, y_theory })
        .collect();
    ctx.csv("y_sp.csv", &lines)?;
    // Y from the simulated velocity: v per cycle = -Y pi (gamma - 1) h0^2 / (2 sqrt 2).
    let to_y = |v: f64| -2.0 * SQRT_2 * v / (PI * (GAMMA - 1.0) * SMALL * SMALL);
    let sim = column(&ok_points(&runs.0.outcomes(ctx.results)), |m| {
        to_y(m.velocity)
    });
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
    ctx.write("y_sp.svg", fig.render())?;
    let (pk_sp, pk) = peak(&y).ok_or(ReproduceError::NoPeak {
        curve: "the linear theory's Y(Sp)",
    })?;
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
