//! Experiment 2: the velocity against Sp with the linear theory (fig. 3).

use super::*;

experiment!(Velocity, plan_velocity, VelocityRuns, report_velocity);

pub(super) fn sp_grid(mode: Mode) -> Vec<f64> {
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
pub(super) const SIDE_H0: [f64; 2] = [0.005, 0.02];

/// The runs of experiment 2: h0 = 0.01 on the Sp grid, and h0 = 0.005,
/// 0.01, 0.02 at the largest Sp.
pub(super) struct VelocityRuns {
    small: Series,
    sp_last: f64,
    side: Series,
}

/// h0 = 0.01 on the Sp grid (experiment 3 plans them too).
pub(super) fn plan_small(mode: Mode, runs: &mut Plan) -> Series {
    Series::plan(runs, sp_grid(mode), |sp| {
        (format!("2 velocity Sp {sp}"), heave(mode, sp, SMALL))
    })
}

pub(super) fn plan_velocity(mode: Mode, runs: &mut Plan) -> VelocityRuns {
    let small = plan_small(mode, runs);
    let grid = small.xs();
    let sp_last = grid[grid.len() - 1];
    let side = Series::plan(runs, [SIDE_H0[0], SMALL, SIDE_H0[1]], |h0| {
        (
            format!("2 velocity Sp {sp_last} h0 {h0}"),
            heave(mode, sp_last, h0),
        )
    });
    VelocityRuns {
        small,
        sp_last,
        side,
    }
}

/// Relative deviations from the linear theory at the largest Sp for
/// h0 = 0.005, 0.01, 0.02, as text, and the exponent of their growth with h0.
pub(super) fn nonlinear_note(runs: &VelocityRuns, ctx: &Ctx) -> Result<String, TheoryError> {
    let sp = runs.sp_last;
    let mut devs = Vec::new();
    for (h0, o) in runs.side.outcomes(ctx.results) {
        if let Ok(m) = o {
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
    // What both readings say: where, at which amplitudes, within what error.
    let (sp, err) = (g(sp), pct(err));
    let h0s = format!(
        "h0 = {}, {} and {}",
        g(devs[0].0),
        g(devs[1].0),
        g(devs[2].0)
    );
    Ok(if nonlinear {
        format!(
            "At Sp {sp} the deviation is {list} at {h0s} (each ± {err} or less): it grows as h0^{}, the nonlinear correction (~(h0 Sp)^2), not numerical error.",
            g2(p)
        )
    } else {
        format!(
            "At Sp {sp} the deviations at {h0s} ({list}) are within the estimated numerical error (± {err})."
        )
    })
}

/// A line of `velocity_sp.csv`.
#[derive(Serialize, Default)]
pub(super) struct VelocityRow {
    sp: f64,
    velocity: f64,
    velocity_err: f64,
    raw_velocity: f64,
    raw_velocity_err: f64,
    theory_velocity: f64,
    relative_deviation: f64,
    power: f64,
    power_err: f64,
    theory_power: f64,
    efficiency: f64,
    efficiency_err: f64,
    theory_efficiency: f64,
    beads: usize,
    steps_per_cycle: usize,
    cycles_run: usize,
    converged: bool,
}

pub(super) fn report_velocity(runs: &VelocityRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let grid = runs.small.xs();
    let outcomes = runs.small.outcomes(ctx.results);
    let pts = ok_points(&outcomes);
    let mut lines = Vec::new();
    let mut worst: f64 = 0.0;
    let mut worst_est: f64 = 0.0;
    for &(sp, m) in &pts {
        let th = th_heave(sp, SMALL, GAMMA)?;
        let dev = m.velocity / th.velocity - 1.0;
        worst = worst.max(dev.abs());
        worst_est = worst_est.max(rel_v(m));
        lines.push(VelocityRow {
            sp,
            velocity: m.velocity,
            velocity_err: m.velocity_err,
            raw_velocity: m.raw_velocity,
            raw_velocity_err: m.raw_velocity_err,
            theory_velocity: th.velocity,
            relative_deviation: dev,
            power: m.power,
            power_err: m.power_err,
            theory_power: th.power,
            efficiency: m.efficiency,
            efficiency_err: m.efficiency_err,
            theory_efficiency: th.efficiency,
            beads: m.beads,
            steps_per_cycle: m.steps_per_cycle,
            cycles_run: m.cycles_run,
            converged: m.converged,
        });
    }
    ctx.csv("velocity_sp.csv", &lines)?;
    let dense = logspace(0.45, 33.0, 160);
    let theory = theory_at(&dense, |sp| Ok(-th_heave(sp, SMALL, GAMMA)?.velocity))?;
    let sim_v = column(&pts, |m| -m.velocity);
    let fig = against_theory(
        "Velocity against Sp, heave h0 = 0.01 L (fig. 3)",
        Axis::log("Sp"),
        Axis::log("-velocity (lengths per cycle)"),
        ("linear theory", theory.clone()),
    )
    .curve(Curve::markers("simulation", COLORS[1], sim_v.clone()));
    ctx.write("velocity_sp.svg", fig.render())?;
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
        note: format!("{}{}", nonlinear_note(runs, ctx)?, failed_note(&outcomes)),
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
    let sim_eta = column(&pts, |m| m.efficiency);
    let th_eta = theory_at(&dense, |sp| Ok(th_heave(sp, SMALL, GAMMA)?.efficiency))?;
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
pub(super) fn efficiency_rows(
    ctx: &Ctx,
    sim: &[(f64, f64)],
    theory: &[(f64, f64)],
    speed_peak: f64,
) -> Result<Vec<Row>, TheoryError> {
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
    let th_pair = theory_at(&[sim[k - 2].0, last.0], |sp| {
        Ok(th_heave(sp, SMALL, GAMMA)?.efficiency)
    })?;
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
