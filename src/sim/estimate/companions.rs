//! The companion runs of the error estimate: the main run at (n beads, N
//! steps per cycle) and, beside it, the same scene at 2N steps, at N/2
//! steps (implicit integrator only: the paper's may be unstable there), at
//! 2n - 1 beads (twice the links), at (n - 1)/2 + 1 beads (half), and at
//! half the links and half the steps together. A
//! lone solve runs them in parallel on rayon, paired by cost; inside a pool
//! whose threads are job workers they run one after another.
//!
//! Every run keeps its end state ([`Run`]): its shape, where a refinement
//! starts, and its tail, the change still to come that the estimate counts.

use super::watchdog::Watchdog;
use super::{Observables, Parallel};
use crate::sim::error::{SimError, SpecError};
use crate::sim::model::{IntegratorKind, Scene};
use crate::sim::run::{
    preflight, resume, start, CompanionRole, CompanionRun, End, Monitor, Progress, Run,
};
use std::sync::atomic::{AtomicBool, Ordering};

fn companion(scene: &Scene, beads: usize, steps: usize) -> Result<Scene, SpecError> {
    // The paper's step is bounded by its stability limit, which tightens
    // with n: a space companion takes at least its own default step count.
    let steps = match scene.integrator() {
        IntegratorKind::Paper => steps.max(crate::sim::integrate::paper::default_steps_per_cycle(
            scene.sp(),
            scene.drag_ratio(),
            beads,
            scene.mass(),
        )),
        IntegratorKind::Implicit => steps,
    };
    scene
        .without_outputs()
        .with_error_estimate(false)
        .with_resolution(beads, steps)
}

pub(super) fn companion_info(role: CompanionRole, run: &Run) -> CompanionRun {
    let r = &run.report;
    CompanionRun {
        role,
        beads: r.numerics.beads,
        steps_per_cycle: r.numerics.steps_per_cycle,
        cycles_run: r.cycle_averages.cycles_run,
        run_time_s: r.numerics.run_time_s,
        values: Some(Observables {
            velocity: r.cycle_averages.velocity,
            power: r.cycle_averages.power,
            efficiency: r.cycle_averages.efficiency,
        }),
        max_angle_deg: r.drive.angle_matched.map(|_| r.drive.max_angle_deg),
    }
}

type Outcome = Result<Run, SimError>;

/// The main run and its companions: twice the steps, half the steps (the
/// implicit integrator only: the paper's may not be stable there), twice
/// the links (when they fit), half the links (when there are enough), and
/// half of both (when both halves run), which measures how the errors in
/// the links and in the steps act together.
pub(super) struct Runs {
    pub main: Run,
    pub time_fine: Run,
    pub time_coarse: Option<Run>,
    pub space_fine: Option<Run>,
    pub space_coarse: Option<Run>,
    pub coarse: Option<Run>,
    /// Whether a half-steps companion turned erratic and was left out.
    pub erratic_half_steps: bool,
}

impl Runs {
    /// The companions with their roles, in the order they are reported.
    pub fn companions(&self) -> impl Iterator<Item = (CompanionRole, &Run)> {
        [
            (CompanionRole::Time, Some(&self.time_fine)),
            (CompanionRole::TimeCoarse, self.time_coarse.as_ref()),
            (CompanionRole::Space, self.space_fine.as_ref()),
            (CompanionRole::SpaceCoarse, self.space_coarse.as_ref()),
            (CompanionRole::Coarse, self.coarse.as_ref()),
        ]
        .into_iter()
        .filter_map(|(role, r)| r.map(|r| (role, r)))
    }
}

/// Fewest steps per cycle a coarse time companion runs at.
const MIN_COARSE_STEPS: usize = 10;

/// Runs a scene from its own `start`, or from where an earlier run ended.
fn run_at(scene: &Scene, from: Option<&End>, monitor: &Monitor) -> Outcome {
    match from {
        Some(end) => resume(scene, end, monitor),
        None => start(scene, monitor),
    }
}

/// The main run and its companions, each from the scene's `start` or, when
/// given, from where an earlier run ended.
pub(super) fn run_all(
    scene: &Scene,
    monitor: &Monitor,
    parallel: Parallel,
    from: Option<&End>,
) -> Result<Runs, SimError> {
    // Fail fast: companions are not worth running for a main run that cannot start.
    preflight(scene)?;
    let run = |s: &Scene, m: &Monitor| run_at(s, from, m);
    let quiet = |p: &Progress| {
        monitor(&Progress {
            companion: true,
            ..*p
        })
    };
    let n = scene.beads();
    let steps = scene.steps_per_cycle();
    let time_scene = companion(scene, n, 2 * steps)?;
    let implicit = scene.integrator() == IntegratorKind::Implicit;
    let halves = implicit && steps / 2 >= MIN_COARSE_STEPS && steps.is_multiple_of(2);
    let time_coarse = halves.then(|| companion(scene, n, steps / 2)).transpose()?;
    let fine = (2 * (n - 1) < scene.max_beads())
        .then(|| companion(scene, 2 * (n - 1) + 1, steps))
        .transpose()?;
    let coarse_beads = (n - 1) / 2 + 1;
    let space_coarse = (n >= 7)
        .then(|| companion(scene, coarse_beads, steps))
        .transpose()?;
    let both_coarse = (halves && n >= 7)
        .then(|| companion(scene, coarse_beads, steps / 2))
        .transpose()?;
    let opt = |s: &Option<Scene>| s.as_ref().map(|s| run(s, &quiet)).transpose();
    // A half-steps companion that turns erratic is left out (the estimate
    // then takes half the time correction as what is left of it) rather
    // than run to the cycle limit, which it would not reach settled.
    let erratic = AtomicBool::new(false);
    let half_steps = |s: &Option<Scene>| {
        let watch = Watchdog::default();
        let watched = |p: &Progress| !watch.trips(p) && quiet(p);
        match s.as_ref().map(|s| run(s, &watched)) {
            Some(Err(SimError::Cancelled { .. })) if watch.tripped() => {
                erratic.store(true, Ordering::Relaxed);
                Ok(None)
            }
            other => other.transpose(),
        }
    };
    let (main, time_fine, time_coarse, space_fine, space_coarse, coarse): (
        Outcome,
        Outcome,
        _,
        _,
        _,
        _,
    ) = match parallel {
        Parallel::Yes => {
            // Costs in units of the main run: 2 for a fine companion,
            // 1/2 for a coarse one, 1/4 for half of both. This thread
            // runs the main run (first, for the progress it reports) and
            // the fine time companion (3); another steals the fine space
            // companion and the coarse ones (3.25). Stealing, not a
            // fixed split: on a shared machine one core may be slower.
            let coarse_ones = || {
                rayon::join(
                    || half_steps(&time_coarse),
                    || rayon::join(|| opt(&space_coarse), || half_steps(&both_coarse)),
                )
            };
            let ((m, t), (f, (tc, (sc, c)))) = rayon::join(
                || rayon::join(|| run(scene, monitor), || run(&time_scene, &quiet)),
                || rayon::join(|| opt(&fine), coarse_ones),
            );
            (m, t, tc, f, sc, c)
        }
        Parallel::No => {
            // A main run that fails ends the estimate at once.
            let m = run(scene, monitor)?;
            let t = run(&time_scene, &quiet);
            let tc = half_steps(&time_coarse);
            (
                Ok(m),
                t,
                tc,
                opt(&fine),
                opt(&space_coarse),
                half_steps(&both_coarse),
            )
        }
    };
    Ok(Runs {
        main: main?,
        time_fine: time_fine?,
        time_coarse: time_coarse?,
        space_fine: space_fine?,
        space_coarse: space_coarse?,
        coarse: coarse?,
        erratic_half_steps: erratic.load(Ordering::Relaxed),
    })
}
