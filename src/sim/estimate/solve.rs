//! The tolerance-driven solve: when a spec gives `tolerance` and leaves
//! `beads` and/or `steps_per_cycle` out, [`solve`] starts coarse and
//! refines each left-out resolution by the factor its error part predicts,
//! until the estimated relative error of the reported velocity and power is
//! below the tolerance, or a limit stops it (module docs of [`super`]).

use super::companions::run_all;
use super::richardson::assess;
use super::watchdog::Watchdog;
use super::{
    estimate_at, package, Estimated, Observables, Parallel, Reported, Resolution,
    MAX_ESTIMATED_BEADS,
};
use crate::sim::error::SimError;
use crate::sim::model::{least_rpy_beads, Discretisation, Drive, Scene};
use crate::sim::run::{End, Monitor, Progress};
use std::time::Instant;

/// Most steps per cycle the refinement will choose.
pub const MAX_ADAPTIVE_STEPS: usize = 20_000;
/// The runs of a solve settle to the tolerance over this: what a run has
/// still to settle counts in the estimate at the weights the corrections
/// give it (their sizes add up to over 4), so it must stay well below the
/// tolerance.
const SETTLE_SHARE: f64 = 20.0;
/// Most refinements of the resolution.
const MAX_REFINEMENTS: usize = 8;
/// Wall-time budget of a tolerance-driven solve.
pub const ADAPTIVE_TIME_BUDGET_S: f64 = 600.0;

/// Starting resolution of a tolerance-driven solve: coarse, but with the
/// drive's damping length L / Sp spanning a few links (three with the
/// second-order trapezoid model, four with the paper's), at least
/// [`fewest_start_links`], and a step that keeps BDF2 out of the range
/// where it is not asymptotic ([`crate::sim::model::default_steps_per_cycle`]).
fn start_resolution(scene: &Scene) -> (usize, usize) {
    let links_per_damping_length = match scene.discretisation() {
        Discretisation::Trapezoid => 3.0,
        Discretisation::Paper => 4.0,
    };
    let beads = if scene.adaptive_beads() {
        ((links_per_damping_length * scene.sp()).ceil() as usize + 1)
            .max(fewest_start_links(scene.tolerance(), scene.discretisation().order()) + 1)
            .max(least_rpy_beads(scene.hydrodynamics()))
            .min(bead_cap(scene))
    } else {
        scene.beads()
    };
    let steps = if scene.adaptive_steps() {
        let stroke = match scene.drive() {
            Drive::Heave { amplitude } => stroke_steps(scene.sp(), amplitude),
            Drive::Torque { .. } | Drive::TorqueAngle { .. } => 0,
        };
        even(
            start_steps(scene.sp())
                .max(stroke)
                .max(scene.output_limits().0),
        )
    } else {
        scene.steps_per_cycle()
    };
    (beads, steps)
}

/// Fewest links a solve starts with: 20 at tight tolerances, and fewer
/// above, as 10 (1e-2 / tol)^(1 / (p + 1)) down to 10 at 1e-2, p the
/// discretisation's order in n (the trapezoid model's 2: 20 from 1.25e-3
/// down). What is left of the error in n after extrapolation shrinks at
/// order p + 1, so a looser tolerance is met as soon with fewer links
/// (docs/numerics.md, "The tolerance-driven solve").
fn fewest_start_links(tol: f64, order: f64) -> usize {
    (10.0 * (1e-2 / tol).powf(1.0 / (order + 1.0)))
        .clamp(10.0, 20.0)
        .round() as usize
}

/// Most beads the solver chooses: those of the space companion's limit,
/// and of the waveform's bound on snapshots x beads.
fn bead_cap(scene: &Scene) -> usize {
    let fine_fits = (scene.max_beads() - 1) / 2 + 1;
    MAX_ESTIMATED_BEADS
        .min(fine_fits)
        .min(scene.output_limits().1)
}

/// Fewest steps per cycle a tolerance-driven solve starts at.
const START_STEPS: usize = 50;

/// The even number at or above `steps`. The solver chooses even step
/// counts so that the half-steps companion can run: without it the time
/// error left after extrapolation is taken as half the correction, not the
/// spread of two extrapolations, which is typically several times larger,
/// and a resolution that meets the tolerance would be refined once more.
fn even(steps: usize) -> usize {
    steps + steps % 2
}

/// 50 steps per cycle, unless a step is then between 0.5 and 3.1 times the
/// slowest bending mode's relaxation time (2 pi 238 / (Sp^4 N), docs of
/// `default_steps_per_cycle`): then enough steps to bring it to 0.5.
fn start_steps(sp: f64) -> usize {
    let ratio = |n: usize| 2.0 * std::f64::consts::PI * 238.0 / (sp.powi(4) * n as f64);
    let x = ratio(START_STEPS);
    if (0.5..3.1).contains(&x) {
        ((START_STEPS as f64) * x / 0.5).ceil() as usize
    } else {
        START_STEPS
    }
}

/// Fewest steps per cycle a heave of amplitude `h0` at Sp `sp` settles at:
/// 50 (Sp / 10)^2 (h0 / 0.5)^3. Below it the stroke is too large and fast
/// for the step and the cycle averages jump about (docs/numerics.md, "The
/// tolerance-driven solve", has the table the rule was read from); a start
/// there would only be stopped as erratic after twelve cycles.
fn stroke_steps(sp: f64, h0: f64) -> usize {
    (START_STEPS as f64 * (sp / 10.0).powi(2) * (h0 / 0.5).powi(3)).ceil() as usize
}

/// A run failure that a shorter step can cure.
fn step_failure(e: &SimError) -> bool {
    matches!(
        e,
        SimError::NoConvergence { .. }
            | SimError::Singular { .. }
            | SimError::NonFinite { .. }
            | SimError::ConstraintDrift { .. }
    )
}

fn can_refine_steps(scene: &Scene, steps: usize, iterations: usize) -> bool {
    scene.adaptive_steps() && steps < MAX_ADAPTIVE_STEPS && iterations < MAX_REFINEMENTS
}

/// Growth of a resolution with error `err` (relative) towards `target`, for
/// order p, within [1.5, `most`].
fn growth(err: f64, target: f64, order: f64, most: f64) -> f64 {
    (err / target).powf(1.0 / order).clamp(1.5, most)
}

/// Most a resolution grows in one refinement: 8x, but 4x for the steps when
/// their ladder shows an order below 1.5. Such runs are not yet in BDF2's
/// asymptotic range, and the growth that order 2 predicts from their
/// estimate is a guess that overshoots (docs/numerics.md).
fn most_step_growth(order_steps: Option<f64>) -> f64 {
    match order_steps {
        Some(p) if p < 1.5 => 4.0,
        _ => 8.0,
    }
}

/// Runs a scene with its error estimate; when the resolution is left to
/// the solver, refines it until the extrapolated values meet the tolerance
/// (module docs) and reports those.
pub fn solve(scene: &Scene, monitor: &Monitor, parallel: Parallel) -> Result<Estimated, SimError> {
    if !(scene.adaptive_beads() || scene.adaptive_steps()) {
        return estimate_at(scene, monitor, parallel);
    }
    let started = Instant::now();
    let tol = scene.tolerance();
    let (mut beads, mut steps) = start_resolution(scene);
    let bead_cap = bead_cap(scene).max(beads);
    let budget = scene
        .with_tolerance(tol / SETTLE_SHARE)?
        .with_error_estimate(true);
    let mut iterations = 0;
    // Where the next iteration's runs start: the last one's final shape,
    // already near the periodic state, so their transient is short (a
    // time series keeps the spec's start: it shows the transient).
    let mut from: Option<End> = None;
    let warm = scene.outputs().time_series.is_none();
    loop {
        let s = budget.with_resolution(beads, steps)?;
        iterations += 1;
        let refinable = can_refine_steps(scene, steps, iterations);
        let watch = Watchdog::default();
        let watched = |p: &Progress| {
            let stop = refinable
                && if p.companion {
                    watch.tripped()
                } else {
                    watch.trips(p)
                };
            !stop && monitor(p)
        };
        let runs = match run_all(&s, &watched, parallel, from.as_ref()) {
            // A step too long for the nonlinear solve, or for the stroke
            // (the cycle averages jump about), is a resolution the solver
            // chose: refine the step and try again.
            Err(e) if (step_failure(&e) || watch.tripped()) && refinable => {
                steps = (2 * steps).min(MAX_ADAPTIVE_STEPS);
                continue;
            }
            other => other?,
        };
        let est = assess(&s, &runs);
        if warm {
            from = Some(runs.main.end.clone());
        }
        let x = est.extrapolated;
        let still = scene.still_velocity(x.power);
        let rel = |e: f64, v: f64| e / v.abs().max(1e-300);
        let rel_v = |e: f64| rel(e, x.velocity.abs().max(still));
        let (ev, ep) = (rel_v(est.velocity), rel(est.power, x.power));
        let worst = |o: Observables| rel_v(o.velocity).max(rel(o.power, x.power));
        // The cross term shrinks as either resolution is refined: half of
        // it counts against each.
        let cross = est.cross.map_or(0.0, worst) / 2.0;
        let (tv, sv) = (
            worst(est.time) + cross,
            est.space.map_or(0.0, worst) + cross,
        );
        let met = ev <= tol && ep <= tol;
        let target = 0.4 * tol;
        // What is left after extrapolation shrinks at the next order, the
        // raw values' error at the scheme's own.
        let next = match est.reported {
            Reported::Extrapolated => 1.0,
            Reported::Raw => 0.0,
        };
        let (mut next_beads, mut next_steps) = (beads, steps);
        if scene.adaptive_beads() && sv > target {
            let g = growth(sv, target, s.discretisation().order() + next, 8.0);
            next_beads = ((((beads - 1) as f64) * g).ceil() as usize + 1).min(bead_cap);
        }
        if scene.adaptive_steps() && tv > target {
            let most = most_step_growth(est.order_steps);
            next_steps =
                even(((steps as f64) * growth(tv, target, 2.0 + next, most)).ceil() as usize)
                    .min(MAX_ADAPTIVE_STEPS);
        }
        let elapsed = started.elapsed().as_secs_f64();
        let stuck = (next_beads, next_steps) == (beads, steps);
        let reason = if met {
            None
        } else if stuck {
            Some(format!(
                "resolution limit reached (beads <= {bead_cap}, steps_per_cycle <= {MAX_ADAPTIVE_STEPS}) or the error is not from resolution (transient: raise cycles)"
            ))
        } else if iterations >= MAX_REFINEMENTS {
            Some(format!("{MAX_REFINEMENTS} refinements made"))
        } else if elapsed > ADAPTIVE_TIME_BUDGET_S {
            Some(format!(
                "run time budget of {ADAPTIVE_TIME_BUDGET_S} s used"
            ))
        } else {
            beads = next_beads;
            steps = next_steps;
            continue;
        };
        let mut e = package(runs, est);
        e.run.spec.tolerance = Some(tol);
        e.resolution = Some(Resolution {
            beads,
            steps_per_cycle: steps,
            iterations,
            met,
            relative_error_velocity: ev,
            relative_error_power: ep,
            reason,
            total_run_time_s: elapsed,
        });
        return Ok(e.with_physical(scene));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::run::CompanionRole;

    #[test]
    fn growth_follows_the_order_within_bounds() {
        assert!((growth(16.0, 1.0, 2.0, 8.0) - 4.0).abs() < 1e-12);
        assert_eq!(growth(1000.0, 1.0, 1.0, 8.0), 8.0);
        assert_eq!(growth(1000.0, 1.0, 1.0, 4.0), 4.0);
        assert_eq!(growth(1.01, 1.0, 1.0, 8.0), 1.5);
        assert_eq!(most_step_growth(Some(0.8)), 4.0);
        assert_eq!(most_step_growth(Some(2.0)), 8.0);
        assert_eq!(most_step_growth(None), 8.0);
        assert_eq!(fewest_start_links(1e-2, 2.0), 10);
        assert_eq!(fewest_start_links(2e-3, 2.0), 17);
        assert_eq!(fewest_start_links(1e-3, 2.0), 20);
        assert_eq!(fewest_start_links(1.0, 2.0), 10);
        assert_eq!(fewest_start_links(4e-3, 1.0), 16);
    }

    /// At Sp 2 a start of 50 steps would sit in BDF2's pre-asymptotic
    /// band, and the step that takes it out is 187 steps: the solver makes
    /// it 188, so that its first iteration has a half-steps companion.
    #[test]
    fn the_solver_chooses_even_step_counts() {
        assert_eq!((even(187), even(188), even(0)), (188, 188, 0));
        let s = Scene::from_json(
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 2, "tolerance": 1e-3}"#,
        )
        .expect("scene");
        assert_eq!(start_steps(2.0), 187);
        // The hard corner (heave h0 0.5, Sp 30) settles from 400 steps.
        assert_eq!(stroke_steps(30.0, 0.5), 450);
        assert_eq!(stroke_steps(4.0, 0.1), 1);
        let (_, steps) = start_resolution(&s);
        assert_eq!(steps, 188);
        let e = solve(&s, &|_| true, Parallel::No).expect("solve");
        let roles: Vec<_> = e
            .run
            .numerics
            .companion_runs
            .iter()
            .map(|c| c.role)
            .collect();
        assert!(roles.contains(&CompanionRole::TimeCoarse), "{roles:?}");
        assert_eq!(e.run.numerics.steps_per_cycle % 2, 0);
    }
}
