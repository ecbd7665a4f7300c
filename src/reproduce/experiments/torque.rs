//! Experiment 8: the torque drive at 60 degrees.

use super::*;

experiment!(Torque, plan_torque, TorqueRuns, report_torque);

pub(super) const TORQUE_DEG: f64 = 60.0;

pub(super) fn torque_grid(mode: Mode) -> Vec<f64> {
    match mode {
        Mode::Quick => vec![1.5, 2.0, 2.5, 3.0, 3.5, 5.0, 10.0, 20.0],
        Mode::Full => vec![
            1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 4.0, 4.5, 5.0, 6.0, 7.0,
            8.0, 10.0, 12.0, 15.0, 20.0,
        ],
    }
}

/// The runs of experiment 8: the torque for [`TORQUE_DEG`] on the Sp grid.
pub(super) struct TorqueRuns(Series);

pub(super) fn plan_torque(mode: Mode, runs: &mut Plan) -> TorqueRuns {
    TorqueRuns(Series::plan(runs, torque_grid(mode), |sp| {
        (
            format!("8 torque 60 deg Sp {sp}"),
            torque_angle(mode, sp, TORQUE_DEG),
        )
    }))
}

/// A line of `torque.csv`.
#[derive(Serialize, Default)]
pub(super) struct TorqueRow {
    sp: f64,
    torque_b: f64,
    end_angle_deg: f64,
    velocity: f64,
    velocity_err: f64,
    efficiency: f64,
    efficiency_err: f64,
    power: f64,
    power_err: f64,
    theory_b: f64,
    theory_velocity: f64,
    theory_efficiency: f64,
    converged: bool,
}

pub(super) fn report_torque(runs: &TorqueRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let grid = runs.0.xs();
    let outcomes = runs.0.outcomes(ctx.results);
    let pts = ok_points(&outcomes);
    let theory = |sp: f64| -> Result<(f64, TheoryResult), TheoryError> {
        let b = torque_for_angle(sp, TORQUE_DEG)?;
        linear_theory(DriveKind::Torque, sp, b, GAMMA).map(|t| (b, t))
    };
    let mut lines = Vec::new();
    for &(sp, m) in &pts {
        let (b, t) = theory(sp)?;
        lines.push(TorqueRow {
            sp,
            torque_b: m.drive_amplitude,
            end_angle_deg: m.end_angle_deg,
            velocity: m.velocity,
            velocity_err: m.velocity_err,
            efficiency: m.efficiency,
            efficiency_err: m.efficiency_err,
            power: m.power,
            power_err: m.power_err,
            theory_b: b,
            theory_velocity: t.velocity,
            theory_efficiency: t.efficiency,
            converged: m.converged,
        });
    }
    ctx.csv("torque.csv", &lines)?;
    let dense = logspace(grid[0] * 0.9, grid[grid.len() - 1] * 1.1, 100);
    let th_v = theory_at(&dense, |sp| Ok(-theory(sp)?.1.velocity))?;
    let th_e = theory_at(&dense, |sp| Ok(theory(sp)?.1.efficiency))?;
    let v_pts = column(&pts, |m| -m.velocity);
    let e_pts = column(&pts, |m| m.efficiency);
    let percent = |p: &[Point]| p.iter().map(|&(x, y)| (x, 100.0 * y)).collect::<Vec<_>>();
    // The speed and the efficiency (in %), each against the theory at the
    // B for 60 deg.
    for (file, quantity, y, th, sim, color) in [
        (
            "torque_velocity.svg",
            "velocity",
            Axis::log("-velocity (lengths per cycle)"),
            th_v.clone(),
            v_pts.clone(),
            COLORS[1],
        ),
        (
            "torque_efficiency.svg",
            "efficiency",
            Axis::linear("efficiency (%)"),
            percent(&th_e),
            percent(&e_pts),
            COLORS[2],
        ),
    ] {
        let title = format!("Torque drive, 60 deg at the driven end: {quantity} (fig. torque)");
        let fig = against_theory(
            &title,
            Axis::log("Sp"),
            y,
            ("linear theory, B for 60 deg", th),
        )
        .curve(Curve::markers("simulation", color, sim));
        ctx.write(file, fig.render())?;
    }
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
                peak(&th_v).map_or("-".into(), |p| g(p.0)),
                peak(&th_e).map_or("-".into(), |p| g(p.0))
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
            note: failed_note(&outcomes).trim().to_string(),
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
