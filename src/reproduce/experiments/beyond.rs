//! Experiment 9: the efficiency beyond 60 degrees and L/2.

use super::*;

experiment!(Beyond, plan_beyond, BeyondRuns, report_beyond);

/// One series of the efficiency-beyond study.
pub(super) struct Setting {
    name: String,
    sps: Vec<f64>,
    spec: Box<dyn Fn(f64) -> SpecInput>,
}

pub(super) fn beyond_settings(mode: Mode) -> Vec<Setting> {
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

/// The runs of experiment 9: each setting's name and its runs on its Sp grid.
pub(super) struct BeyondRuns(Vec<(String, Series)>);

pub(super) fn plan_beyond(mode: Mode, runs: &mut Plan) -> BeyondRuns {
    BeyondRuns(
        beyond_settings(mode)
            .into_iter()
            .map(|s| {
                let series = Series::plan(runs, s.sps, |sp| {
                    (format!("9 {} Sp {sp}", s.name), (s.spec)(sp))
                });
                (s.name, series)
            })
            .collect(),
    )
}

/// A run's answer is unresolved when its estimated error exceeds this (relative).
pub(super) const UNRESOLVED: f64 = 0.1;

/// A line of `efficiency_beyond.csv`; a run that failed leaves its
/// numbers empty.
#[derive(Serialize, Default)]
pub(super) struct BeyondRow {
    setting: String,
    sp: f64,
    status: String,
    efficiency: Option<f64>,
    efficiency_err: Option<f64>,
    velocity: Option<f64>,
    velocity_err: Option<f64>,
    end_angle_deg: Option<f64>,
    drive_amplitude: Option<f64>,
    cycles_run: Option<usize>,
}

pub(super) fn report_beyond(runs: &BeyondRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let mut lines = Vec::new();
    let mut fig = Figure::new(
        "Efficiency beyond 60 deg (torque) and h0 = L/2 (heave)",
        Axis::log("Sp"),
        Axis::linear("efficiency (%)"),
    );
    let mut best: Option<(f64, f64, String, f64)> = None;
    let mut unstable_pts = Vec::new();
    let mut unstable_list = Vec::new();
    for (k, (name, series)) in runs.0.iter().enumerate() {
        let mut pts = Vec::new();
        for (sp, o) in series.outcomes(ctx.results) {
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
                    lines.push(BeyondRow {
                        setting: name.clone(),
                        sp,
                        status: st.clone(),
                        efficiency: Some(m.efficiency),
                        efficiency_err: Some(m.efficiency_err),
                        velocity: Some(m.velocity),
                        velocity_err: Some(m.velocity_err),
                        end_angle_deg: Some(m.end_angle_deg),
                        drive_amplitude: Some(m.drive_amplitude),
                        cycles_run: Some(m.cycles_run),
                    });
                    if st == "stable" {
                        pts.push((sp, 100.0 * m.efficiency));
                        if best.as_ref().is_none_or(|b| m.efficiency > b.0) {
                            best = Some((m.efficiency, m.efficiency_err, name.clone(), sp));
                        }
                    } else {
                        unstable_pts.push((sp, 100.0 * m.efficiency));
                        unstable_list.push(format!("{} at Sp {}: {st}", name, g(sp)));
                    }
                }
                Err(f) => {
                    lines.push(BeyondRow {
                        setting: name.clone(),
                        sp,
                        status: st.clone(),
                        ..BeyondRow::default()
                    });
                    unstable_list.push(format!("{} at Sp {}: {} ({})", name, g(sp), st, f.message));
                }
            }
        }
        fig = fig.curve(Curve::new(
            name,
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
    ctx.csv("efficiency_beyond.csv", &lines)?;
    ctx.write("efficiency_beyond.svg", fig.render())?;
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
