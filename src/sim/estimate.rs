//! Numerical error of a result, and resolution chosen to meet a tolerance.
//!
//! How the error is estimated (docs/model.md). Next to the main run at
//! (n beads, N steps per cycle), companion runs of the same spec run (in
//! parallel on rayon for a lone solve, paired by cost): at 2N steps, at
//! N/2 steps (implicit integrator only: the paper's may be unstable there),
//! at 2n - 1 beads (twice the links) and at (n - 1)/2 + 1 beads (half).
//! The fine ones carry the correction:
//! a coarse companion is often outside the asymptotic range (at Sp 20 a
//! 35-bead filament puts under two links in the damping length L / Sp),
//! while a fine one is as trustworthy as the main run; the coarse ones
//! only check the order. With p the order of convergence and r = 2 the
//! refinement ratio, Richardson extrapolation gives the main run's error as
//! (q_fine - q_main) r^p / (r^p - 1):
//! - `time`: p = 2 (BDF2 and the paper's leapfrog are second order);
//! - `space`: p the discretisation's order ([`Discretisation::order`]):
//!   1 for the paper's bead model, with equal drag xi L / n on every bead,
//!   so the estimate is twice the change; 2 for the trapezoid model, a
//!   third of the change (both measured in `tests/sim/convergence_order.rs`);
//! - `transient`: the change of the cycle averages still to come, from the
//!   geometric decay of successive cycle differences (`observe`): the main
//!   run's, and the companions' as far as the corrections carry them (a
//!   companion that starts from a resampled shape settles onto its own
//!   periodic state, so its transient need not cancel the main run's).
//!
//! The estimate is the sum of the three magnitudes (each an absolute error
//! in the quantity's own unit), and `extrapolated` adds the two Richardson
//! corrections to the main run's values. Efficiency's parts follow from
//! those of velocity and power (eta ~ U^2 / P). What is left after
//! extrapolation: in n the spread of the fine and coarse order-p
//! extrapolations over 2^(p+1) - 1 (they differ at the next order), in dt
//! the spread of the (N/2, N) and (N, 2N) extrapolations over 2^3 - 1 but
//! at least an eighth of the correction (half of it without the half-steps
//! companion), and in both the difference the observed order makes when it
//! is not the assumed one.
//!
//! Which values are reported: the extrapolated ones, unless they cannot be
//! trusted ([`Ladders::distrust`]: a run that did not settle, differences
//! between resolutions that change sign, an observed order far from the
//! assumed one; a ladder whose three velocities are all below the still
//! floor, equal drags' round-off, counts as unobserved); then the raw
//! ones, with the reason. Richardson's step
//! shrinks the error for any positive order when the convergence is
//! monotone, which is why only orders far off are refused. The raw error
//! is the correction plus what is left after it (the correction alone
//! falls short of the error as often as not), and takes the observed order
//! where that makes it larger (a pre-asymptotic order below the accepted
//! range counts as the range's lower end).
//!
//! Tolerance-driven resolution: when a spec gives `tolerance` and leaves
//! `beads` and/or `steps_per_cycle` out, [`solve`] starts coarse and refines
//! each left-out resolution by the factor its error part predicts, until
//! the estimated relative error of the reported velocity and power is
//! below the tolerance (the velocity's relative to [`STILL_VELOCITY`] of
//! its natural scale when it is smaller), or a limit (beads, steps,
//! cycles, run time) stops it, which the result says (`met: false` and
//! the reason). A step that
//! fails, or whose main run turns [`erratic`] (too long for the stroke),
//! doubles the steps without waiting for the iteration's end. A half-steps
//! companion that turns erratic is stopped and left out, at any resolution.
//! A step grows at most 4x in one refinement while its ladder shows an
//! order below 1.5, and the step counts chosen are even, so that the
//! half-steps companion can run (`even`). Each refinement's runs start
//! from the previous iteration's final shape, resampled (unless a time
//! series is asked for):
//! the result's `spec.start` is the first iteration's, and its absolute
//! positions (a waveform's x) carry the earlier runs' drift.

use crate::sim::error::{SimError, SpecError};
use crate::sim::filament::resample;
#[cfg(doc)]
use crate::sim::model::Discretisation;
use crate::sim::model::{Scene, MAX_BEADS};
use crate::sim::observe::erratic;
#[cfg(doc)]
use crate::sim::observe::STILL_VELOCITY;
use crate::sim::run::{run_from, run_with, CompanionRole, CompanionRun, Progress, RunResult};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Most steps per cycle the refinement will choose.
pub const MAX_ADAPTIVE_STEPS: usize = 20_000;
/// Most refinements of the resolution.
const MAX_REFINEMENTS: usize = 8;
/// Wall-time budget of a tolerance-driven solve.
pub const ADAPTIVE_TIME_BUDGET_S: f64 = 600.0;

/// Whether companion runs may run in parallel with the main run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parallel {
    /// rayon::join: for a lone job on an idle machine (the CLI).
    Yes,
    /// One after another: inside a pool whose threads are job workers.
    No,
}

/// Absolute errors (or values) of the three cycle averages.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, Default)]
pub struct Triple {
    pub velocity: f64,
    pub power: f64,
    pub efficiency: f64,
}

/// Which values `cycle_averages` reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reported {
    /// The main run's own values (no trustworthy extrapolation).
    Raw,
    /// The main run plus the Richardson corrections in dt and n (the default).
    Extrapolated,
}

/// The error estimate reported beside the cycle averages.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ErrorEstimate {
    /// Which values `cycle_averages` reports.
    pub reported: Reported,
    /// Why the raw values are reported although companions ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Total estimated absolute error of the reported values (sum of the
    /// parts' magnitudes).
    pub velocity: f64,
    pub power: f64,
    pub efficiency: f64,
    /// From the step size.
    pub time: Triple,
    /// From the number of beads; absent when no companion could be run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub space: Option<Triple>,
    /// Change of the cycle averages still to come.
    pub transient: Triple,
    /// Main run plus the Richardson corrections in dt and n.
    pub extrapolated: Triple,
    /// Estimated absolute error of the extrapolated values.
    pub extrapolated_error: Triple,
    /// The main run's own values and their estimated error.
    pub raw: Triple,
    pub raw_error: Triple,
    /// Observed orders of convergence in n (expected 1) and in dt
    /// (expected 2) of the velocity, when the differences are above the
    /// runs' settling noise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order_beads: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order_steps: Option<f64>,
}

impl ErrorEstimate {
    /// The estimated errors of the reported velocity, power and efficiency.
    pub fn total(&self) -> Triple {
        Triple {
            velocity: self.velocity,
            power: self.power,
            efficiency: self.efficiency,
        }
    }
}

/// How the resolution was chosen, when the solver chose it.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Resolution {
    pub beads: usize,
    pub steps_per_cycle: usize,
    /// Resolutions tried, the last one reported.
    pub iterations: usize,
    /// Whether the estimated relative error of velocity and power is below the tolerance.
    pub met: bool,
    /// Estimated relative error achieved (velocity, power).
    pub relative_error_velocity: f64,
    pub relative_error_power: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub total_run_time_s: f64,
}

/// A result with its error estimate.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Estimated {
    #[serde(flatten)]
    pub run: RunResult,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_estimate: Option<ErrorEstimate>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resolution: Option<Resolution>,
    /// Dimensional values, for a spec in physical units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physical: Option<crate::sim::physical::PhysicalReport>,
}

impl Estimated {
    /// Adds the dimensional values of the reported cycle averages.
    fn with_physical(mut self, scene: &Scene) -> Self {
        let c = &self.run.cycle_averages;
        self.physical = scene
            .physical()
            .map(|p| p.report(c.velocity, [c.velocity_x, c.velocity_y], c.power));
        self
    }
}

/// Largest bead count whose space companion (twice the links) fits.
pub const MAX_ESTIMATED_BEADS: usize = (MAX_BEADS - 1) / 2 + 1;

fn companion(scene: &Scene, beads: usize, steps: usize) -> Result<Scene, SpecError> {
    // The paper's step is bounded by its stability limit, which tightens
    // with n: a space companion takes at least its own default step count.
    let steps = match scene.integrator() {
        crate::sim::model::IntegratorKind::Paper => {
            steps.max(crate::sim::integrate::paper::default_steps_per_cycle(
                scene.sp(),
                scene.drag_ratio(),
                beads,
                scene.mass(),
            ))
        }
        crate::sim::model::IntegratorKind::Implicit => steps,
    };
    scene
        .without_outputs()
        .with_error_estimate(false)
        .with_resolution(beads, steps)
}

fn companion_info(role: CompanionRole, r: &RunResult) -> CompanionRun {
    CompanionRun {
        role,
        beads: r.numerics.beads,
        steps_per_cycle: r.numerics.steps_per_cycle,
        cycles_run: r.cycle_averages.cycles_run,
        run_time_s: r.numerics.run_time_s,
    }
}

type Outcome = Result<RunResult, SimError>;

/// The main run and its companions: twice the steps, half the steps (the
/// implicit integrator only: the paper's may not be stable there), twice
/// the links (when they fit), half the links (when there are enough).
struct Runs {
    main: RunResult,
    time_fine: RunResult,
    time_coarse: Option<RunResult>,
    space_fine: Option<RunResult>,
    space_coarse: Option<RunResult>,
}

impl Runs {
    /// The companions with their roles, in the order they are reported.
    fn companions(&self) -> impl Iterator<Item = (CompanionRole, &RunResult)> {
        [
            (CompanionRole::Time, Some(&self.time_fine)),
            (CompanionRole::TimeCoarse, self.time_coarse.as_ref()),
            (CompanionRole::Space, self.space_fine.as_ref()),
            (CompanionRole::SpaceCoarse, self.space_coarse.as_ref()),
        ]
        .into_iter()
        .filter_map(|(role, r)| r.map(|r| (role, r)))
    }
}

/// Fewest steps per cycle a coarse time companion runs at.
const MIN_COARSE_STEPS: usize = 10;

/// Runs a scene from its own `start`, or from `shape` resampled to its
/// bead count.
fn run_at(
    scene: &Scene,
    shape: Option<&[f64]>,
    monitor: &(dyn Fn(&Progress) -> bool + Sync),
) -> Outcome {
    match shape {
        Some(r) => run_from(scene, resample(r, scene.beads()), monitor),
        None => run_with(scene, monitor),
    }
}

/// The main run and its companions, each from the scene's `start` or, when
/// given, from `shape` (resampled).
fn run_all(
    scene: &Scene,
    monitor: &(dyn Fn(&Progress) -> bool + Sync),
    parallel: Parallel,
    shape: Option<&[f64]>,
) -> Result<Runs, SimError> {
    // Fail fast: companions are not worth running for a main run that cannot start.
    crate::sim::run::preflight(scene)?;
    let run = |s: &Scene, m: &(dyn Fn(&Progress) -> bool + Sync)| run_at(s, shape, m);
    let quiet = |p: &Progress| {
        monitor(&Progress {
            companion: true,
            ..*p
        })
    };
    let n = scene.beads();
    let steps = scene.steps_per_cycle();
    let time_scene = companion(scene, n, 2 * steps)?;
    let implicit = scene.integrator() == crate::sim::model::IntegratorKind::Implicit;
    let time_coarse = (implicit && steps / 2 >= MIN_COARSE_STEPS && steps.is_multiple_of(2))
        .then(|| companion(scene, n, steps / 2))
        .transpose()?;
    let fine = (2 * (n - 1) < MAX_BEADS)
        .then(|| companion(scene, 2 * (n - 1) + 1, steps))
        .transpose()?;
    let coarse = (n >= 7)
        .then(|| companion(scene, (n - 1) / 2 + 1, steps))
        .transpose()?;
    let opt = |s: &Option<Scene>| s.as_ref().map(|s| run(s, &quiet)).transpose();
    // An erratic half-steps companion is left out (the estimate then takes
    // half the time correction as what is left of it) rather than run to
    // the cycle limit: at the hard corner one ran 400 cycles for 14 s.
    let coarse_watch = Watchdog::default();
    let coarse_run = || {
        let watched = |p: &Progress| !coarse_watch.trips(p) && quiet(p);
        match time_coarse.as_ref().map(|s| run(s, &watched)) {
            Some(Err(SimError::Cancelled { .. })) if coarse_watch.tripped() => Ok(None),
            other => other.transpose(),
        }
    };
    let (main, time_fine, time_coarse, space_fine, space_coarse): (Outcome, Outcome, _, _, _) =
        match parallel {
            Parallel::Yes => {
                // Costs in units of the main run: 2 for a fine companion,
                // 1/2 for a coarse one. This thread runs the main run (first,
                // for the progress it reports) and the fine time companion
                // (3); another steals the fine space companion and the
                // coarse ones (3). Stealing, not a fixed split: on a shared
                // machine one core may be slower.
                let ((m, t), (f, (tc, c))) = rayon::join(
                    || rayon::join(|| run(scene, monitor), || run(&time_scene, &quiet)),
                    || rayon::join(|| opt(&fine), || rayon::join(coarse_run, || opt(&coarse))),
                );
                (m, t, tc, f, c)
            }
            Parallel::No => {
                // A main run that fails ends the estimate at once.
                let m = run(scene, monitor)?;
                let t = run(&time_scene, &quiet);
                (Ok(m), t, coarse_run(), opt(&fine), opt(&coarse))
            }
        };
    Ok(Runs {
        main: main?,
        time_fine: time_fine?,
        time_coarse: time_coarse?,
        space_fine: space_fine?,
        space_coarse: space_coarse?,
    })
}

/// (velocity, power) of a run.
fn vp(r: &RunResult) -> [f64; 2] {
    [r.cycle_averages.velocity, r.cycle_averages.power]
}

/// Efficiency of a (velocity, power) pair in the scene's units.
fn eta(scene: &Scene, q: [f64; 2]) -> f64 {
    crate::sim::observe::efficiency(q[0], q[1], scene.drag_ratio(), scene.period())
}

/// A (velocity, power) error pair with efficiency's error, from
/// d eta / eta = 2 dU / U - dP / P, taken in magnitude.
fn triple(scene: &Scene, at: [f64; 2], d: [f64; 2]) -> Triple {
    let e = eta(scene, at);
    let rel = |i: usize| if at[i] != 0.0 { d[i] / at[i] } else { 0.0 };
    Triple {
        velocity: d[0].abs(),
        power: d[1].abs(),
        efficiency: (e * (2.0 * rel(0).abs() + rel(1).abs())).abs(),
    }
}

fn sum(parts: &[Triple]) -> Triple {
    parts.iter().fold(Triple::default(), |a, t| Triple {
        velocity: a.velocity + t.velocity,
        power: a.power + t.power,
        efficiency: a.efficiency + t.efficiency,
    })
}

/// Relative change still to come of a run's (velocity, power), capped at
/// 100 %: a run that did not settle has no finite tail estimate and counts
/// as wholly uncertain rather than infinite (null in JSON).
fn unsettled(r: &RunResult) -> [f64; 2] {
    let cap = |x: f64| if x.is_finite() { x.min(1.0) } else { 1.0 };
    let (v, p) = r.remaining.0;
    [cap(v), cap(p)]
}

/// Richardson's weight on (q_time - q_main) in dt, order 2: 2^2 / (2^2 - 1).
const TIME_WEIGHT: f64 = 4.0 / 3.0;

/// A run's change still to come in (velocity, power), in their units: the
/// velocity's is relative to the velocity or to `still` when that is
/// larger (`observe::settled`).
fn unsettled_abs(r: &RunResult, still: f64) -> [f64; 2] {
    let (u, q) = (unsettled(r), vp(r));
    [u[0] * q[0].abs().max(still), u[1] * q[1].abs()]
}

/// The space companion that carries the correction, and its weight w in
/// x = ... + w (q_space - m): the fine one, (2^p) / (2^p - 1), or without it
/// the coarse one, -1 / (2^p - 1).
type SpaceCorrection<'a> = Option<(&'a RunResult, f64)>;

/// The transient parts of the (extrapolated, raw) values. Each run's
/// cycle averages carry their own change still to come, and the Richardson
/// corrections are differences of runs, so the companions' transients enter
/// the correction as much as the main run's: a companion started from a
/// resampled shape settles onto its own periodic state, not the main
/// run's, so the two need not cancel. The extrapolated value is
/// m + 4/3 (q_time - m) + w (q_space - m) ([`SpaceCorrection`]), whose
/// transient is bounded by its weights' magnitudes; the raw value's is the
/// main run's own, plus what the same transients do to the two corrections
/// at these weights (the raw error may take a larger factor from an
/// observed order, and the remainders a small share more: not counted).
fn transients(r: &Runs, space: SpaceCorrection, still: f64) -> ([f64; 2], [f64; 2]) {
    let abs = |run: &RunResult| unsettled_abs(run, still);
    let (em, et) = (abs(&r.main), abs(&r.time_fine));
    let (es, space_weight) = space.map_or(([0.0; 2], 0.0), |(run, w)| (abs(run), w));
    let w = space_weight.abs();
    let main_weight = (1.0 - TIME_WEIGHT - space_weight).abs();
    let x = [0, 1].map(|i| main_weight * em[i] + TIME_WEIGHT * et[i] + w * es[i]);
    let raw = [0, 1].map(|i| em[i] + TIME_WEIGHT * (et[i] + em[i]) + w * (es[i] + em[i]));
    (x, raw)
}

/// Accepted observed orders in n, around the discretisation's order p:
/// [p / 2, p + 2] ([0.5, 3] for the paper's model, [1, 4] for the trapezoid
/// one), and in dt (expected 2). Richardson's step with the assumed order
/// shrinks the error for any positive observed order when the convergence
/// is monotone, and the estimate then adds the difference the observed
/// order makes ([`order_mismatch`]); only orders this far off mean the runs
/// are not in the asymptotic range at all.
fn order_beads_range(p: f64) -> (f64, f64) {
    (0.5 * p, p + 2.0)
}
const ORDER_STEPS: (f64, f64) = (0.5, 4.0);
/// A difference counts as observed when it is this many times the two
/// runs' settling noise.
const OBSERVABLE: f64 = 5.0;

/// How one quantity converges along a ladder of three runs whose
/// resolution doubles from `coarse` to `main` to `fine`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ladder {
    /// No ladder, or differences at the settling noise.
    Unobserved,
    /// The observed order.
    Order(f64),
    /// The differences change sign (not monotone): `coarse_diff` is
    /// q_main - q_coarse.
    SignChange { coarse_diff: f64 },
}

impl Ladder {
    /// `floor`: the quantity's still floor (`Scene::still_velocity` for the
    /// velocity, 0 for the power). Three values below it are zero to the
    /// precision the solver measures them in, so their differences are
    /// round-off and their ladder says nothing (equal drags: the velocity is
    /// zero by symmetry, and its ladder must not make the power's
    /// extrapolation distrusted).
    fn of(coarse: &RunResult, main: &RunResult, fine: &RunResult, i: usize, floor: f64) -> Ladder {
        let (c, m, f) = (vp(coarse)[i], vp(main)[i], vp(fine)[i]);
        let noise = |a: &RunResult, b: &RunResult| {
            OBSERVABLE * m.abs() * (unsettled(a)[i] + unsettled(b)[i]).max(1e-12)
        };
        let (dc, df) = (m - c, f - m);
        let still = [c, m, f].iter().all(|q| q.abs() < floor);
        if still || dc.abs() <= noise(coarse, main) || df.abs() <= noise(main, fine) {
            Ladder::Unobserved
        } else if dc * df <= 0.0 {
            Ladder::SignChange { coarse_diff: dc }
        } else {
            Ladder::Order((dc / df).log2())
        }
    }

    fn order(self) -> Option<f64> {
        match self {
            Ladder::Order(p) => Some(p),
            _ => None,
        }
    }

    /// Why this ladder makes the extrapolation untrustworthy, if it does.
    fn distrust(self, range: (f64, f64), what: &str) -> Option<String> {
        match self {
            Ladder::SignChange { .. } => {
                Some(format!("the differences between {what} change sign"))
            }
            Ladder::Order(p) if !(range.0..=range.1).contains(&p) => Some(format!(
                "observed order {p:.2} in {what} is outside [{}, {}]",
                range.0, range.1
            )),
            _ => None,
        }
    }

    /// The main run's error from this ladder: `assumed` is the estimate
    /// from the assumed order; an observed lower order, or a sign change,
    /// can only make it larger. Orders below `floor` (or negative: growing
    /// differences) are pre-asymptotic and say nothing of the error's
    /// size, which is then taken as that of an order-`floor` power law.
    fn raw_error(self, assumed: f64, diff_fine: f64, floor: f64) -> f64 {
        let observed = match self {
            Ladder::Unobserved => 0.0,
            Ladder::Order(p) => {
                let q = 2f64.powf(p.max(floor));
                (diff_fine * q / (q - 1.0)).abs()
            }
            Ladder::SignChange { coarse_diff } => coarse_diff.abs(),
        };
        assumed.abs().max(observed)
    }
}

/// The ladders of (velocity, power) in n and in dt.
#[derive(Debug, Clone, Copy)]
struct Ladders {
    beads: [Ladder; 2],
    steps: [Ladder; 2],
}

impl Ladders {
    /// `still`: the velocity's still floor ([`Ladder::of`]).
    fn of(r: &Runs, still: f64) -> Ladders {
        let floors = [still, 0.0];
        let three = |c: Option<&RunResult>, f: Option<&RunResult>| {
            let at = |i: usize| match (c, f) {
                (Some(c), Some(f)) => Ladder::of(c, &r.main, f, i, floors[i]),
                _ => Ladder::Unobserved,
            };
            [at(0), at(1)]
        };
        Ladders {
            beads: three(r.space_coarse.as_ref(), r.space_fine.as_ref()),
            steps: three(r.time_coarse.as_ref(), Some(&r.time_fine)),
        }
    }

    /// Why the extrapolation cannot be trusted, if it cannot (module docs).
    fn distrust(&self, r: &Runs, beads_range: (f64, f64)) -> Option<String> {
        if !r.main.cycle_averages.converged {
            return Some("the main run did not settle".into());
        }
        if let Some((role, _)) = r.companions().find(|(_, c)| !c.cycle_averages.converged) {
            return Some(format!(
                "the {} companion did not settle within its cycles",
                role.name()
            ));
        }
        let named = ["velocity", "power"];
        (0..2).find_map(|i| {
            let what = |res| format!("{res} of the {}", named[i]);
            self.beads[i]
                .distrust(beads_range, &what("bead counts"))
                .or_else(|| self.steps[i].distrust(ORDER_STEPS, &what("step counts")))
        })
    }
}

/// What is left of the error after a Richardson step that assumed order
/// `assumed` when the observed order is `observed`: the difference between
/// the two extrapolations, (q_fine - q_main) (1 / (2^p - 1) - 1 / (2^a - 1)).
fn order_mismatch(diff_fine: f64, assumed: f64, observed: Option<f64>) -> f64 {
    observed.map_or(0.0, |p| {
        (diff_fine * (1.0 / (2f64.powf(p) - 1.0) - 1.0 / (2f64.powf(assumed) - 1.0))).abs()
    })
}

/// The estimate from the runs (module docs): the extrapolated values are
/// reported unless [`Ladders::distrust`] finds a reason not to trust them.
fn assess(scene: &Scene, r: &Runs) -> ErrorEstimate {
    let m = vp(&r.main);
    let by = |f: &dyn Fn(usize) -> f64| [f(0), f(1)];
    let still = scene.still_velocity(m[1]);
    let lad = Ladders::of(r, still);
    let dt_fine = by(&|i| vp(&r.time_fine)[i] - m[i]);
    let dn_fine = r.space_fine.as_ref().map(|f| by(&|i| vp(f)[i] - m[i]));
    // Richardson corrections of the main run (extrapolated minus main).
    // In n the order is the discretisation's: q_fine - q_main is 1 / (2^p - 1)
    // of the main run's error, q_main - q_coarse is 2^p / (2^p - 1) of it.
    let p = scene.discretisation().order();
    let beads_range = order_beads_range(p);
    let rp = 2f64.powf(p) - 1.0;
    let t = by(&|i| dt_fine[i] * TIME_WEIGHT);
    let s_fine = dn_fine.map(|d| by(&|i| d[i] * (rp + 1.0) / rp));
    let s_coarse = r
        .space_coarse
        .as_ref()
        .map(|c| by(&|i| (m[i] - vp(c)[i]) / rp));
    let s = s_fine.or(s_coarse);
    let s0 = s.unwrap_or([0.0, 0.0]);
    let x = by(&|i| m[i] + t[i] + s0[i]);
    // The run `s` came from (s_fine exists exactly when the fine companion does).
    let correction = (r.space_fine.as_ref().map(|f| (f, (rp + 1.0) / rp)))
        .or_else(|| r.space_coarse.as_ref().map(|c| (c, -1.0 / rp)));
    let (x_unsettled, raw_unsettled) = transients(r, correction, still);
    let raw_transient = triple(scene, m, raw_unsettled);
    let dn = |i: usize| dn_fine.map_or(0.0, |d| d[i]);
    // The main run's errors, made larger where the observed convergence
    // says the assumed order understates them.
    let raw_t = by(&|i| lad.steps[i].raw_error(t[i], dt_fine[i], ORDER_STEPS.0));
    let raw_s = s.map(|s| by(&|i| lad.beads[i].raw_error(s[i], dn(i), beads_range.0)));
    // Left after extrapolation. In n: the spread of the two order-p
    // extrapolations over 2^(p+1) - 1 (they differ at the next order), or
    // half the correction with one of them only; and, where the observed
    // order is not p, the difference it makes. In dt likewise: with the
    // half-steps companion, the spread of the (N/2, N) and (N, 2N)
    // extrapolations over 2^3 - 1, but never below an eighth of the
    // correction (two extrapolations can agree by chance); half the
    // correction without it.
    let s_left = match (s_fine, s_coarse) {
        (Some(f), Some(c)) => by(&|i| (f[i] - c[i]) / (2.0 * rp + 1.0)),
        (Some(one), None) | (None, Some(one)) => by(&|i| one[i] / 2.0),
        (None, None) => [0.0, 0.0],
    };
    let s_left = by(&|i| s_left[i].abs() + order_mismatch(dn(i), p, lad.beads[i].order()));
    let t_spread = |i: usize| match &r.time_coarse {
        Some(c) => ((t[i] - (m[i] - vp(c)[i]) / 3.0) / 7.0)
            .abs()
            .max(t[i].abs() / 8.0),
        None => (t[i] / 2.0).abs(),
    };
    let t_left = by(&|i| t_spread(i) + order_mismatch(dt_fine[i], 2.0, lad.steps[i].order()));
    // The raw value's error is the correction plus what is left after it:
    // the correction alone is as likely to fall short of the error as to
    // exceed it.
    let raw_time = triple(scene, m, by(&|i| raw_t[i] + t_left[i]));
    let raw_space = raw_s.map(|s| triple(scene, m, by(&|i| s[i] + s_left[i])));
    let raw_total = sum(&[raw_time, raw_space.unwrap_or_default(), raw_transient]);
    let x_time = triple(scene, x, t_left);
    let x_space = s.map(|_| triple(scene, x, s_left));
    let x_transient = triple(scene, x, x_unsettled);
    let x_total = sum(&[x_time, x_space.unwrap_or_default(), x_transient]);
    let reason = lad.distrust(r, beads_range).or_else(|| {
        s.is_none()
            .then(|| "no space companion could run (too few or too many beads)".into())
    });
    let reported = match reason {
        None => Reported::Extrapolated,
        Some(_) => Reported::Raw,
    };
    let (time, space, transient, total) = match reported {
        Reported::Extrapolated => (x_time, x_space, x_transient, x_total),
        Reported::Raw => (raw_time, raw_space, raw_transient, raw_total),
    };
    ErrorEstimate {
        reported,
        reason,
        velocity: total.velocity,
        power: total.power,
        efficiency: total.efficiency,
        time,
        space,
        transient,
        extrapolated: Triple {
            velocity: x[0],
            power: x[1],
            efficiency: eta(scene, x),
        },
        extrapolated_error: x_total,
        raw: Triple {
            velocity: m[0],
            power: m[1],
            efficiency: r.main.cycle_averages.efficiency,
        },
        raw_error: raw_total,
        order_beads: lad.beads[0].order(),
        order_steps: lad.steps[0].order(),
    }
}

fn package(runs: Runs, estimate: ErrorEstimate) -> Estimated {
    let infos = runs
        .companions()
        .map(|(role, r)| companion_info(role, r))
        .collect();
    let mut main = runs.main;
    main.numerics.companion_runs = infos;
    if estimate.reported == Reported::Extrapolated {
        // The lab-frame components and every per-cycle output stay the
        // main run's (docs/model.md).
        let c = &mut main.cycle_averages;
        c.velocity = estimate.extrapolated.velocity;
        c.power = estimate.extrapolated.power;
        c.efficiency = estimate.extrapolated.efficiency;
    }
    Estimated {
        run: main,
        error_estimate: Some(estimate),
        resolution: None,
        physical: None,
    }
}

/// Runs a scene and, unless it asks not to, its companions.
pub fn estimate_at(
    scene: &Scene,
    monitor: &(dyn Fn(&Progress) -> bool + Sync),
    parallel: Parallel,
) -> Result<Estimated, SimError> {
    if !scene.error_estimate() {
        let e = Estimated {
            run: run_with(scene, monitor)?,
            error_estimate: None,
            resolution: None,
            physical: None,
        };
        return Ok(e.with_physical(scene));
    }
    let runs = run_all(scene, monitor, parallel, None)?;
    let est = assess(scene, &runs);
    Ok(package(runs, est).with_physical(scene))
}

/// Starting resolution of a tolerance-driven solve: coarse, but with the
/// drive's damping length L / Sp spanning a few links (three with the
/// second-order trapezoid model, four with the paper's), at least
/// [`fewest_start_links`], and a step that keeps BDF2 out of the range
/// where it is not asymptotic ([`crate::sim::model::default_steps_per_cycle`]).
fn start_resolution(scene: &Scene) -> (usize, usize) {
    let links_per_damping_length = match scene.discretisation() {
        crate::sim::model::Discretisation::Trapezoid => 3.0,
        crate::sim::model::Discretisation::Paper => 4.0,
    };
    let beads = if scene.adaptive_beads() {
        ((links_per_damping_length * scene.sp()).ceil() as usize + 1)
            .max(fewest_start_links(scene.tolerance(), scene.discretisation().order()) + 1)
            .min(bead_cap(scene))
    } else {
        scene.beads()
    };
    let steps = if scene.adaptive_steps() {
        even(start_steps(scene.sp()).max(scene.output_limits().0))
    } else {
        scene.steps_per_cycle()
    };
    (beads, steps)
}

/// Fewest links a solve starts with: 20 at tight tolerances, and fewer
/// above, as 10 (1e-2 / tol)^(1 / (p + 1)) down to 10 at 1e-2, p the
/// discretisation's order in n (the trapezoid model's 2: 20 from 1.25e-3
/// down). What is left of the error in n after extrapolation shrinks at
/// order p + 1, so a looser tolerance is met as soon with fewer links: heave h0 0.1 at Sp 4 and
/// tolerance 1e-2 meets it at 13 beads (estimated 0.46 %, against the
/// continuum 0.10 %) in 64 % of the instructions of 21 (callgrind, whole
/// process: 27.8M against 43.2M).
fn fewest_start_links(tol: f64, order: f64) -> usize {
    (10.0 * (1e-2 / tol).powf(1.0 / (order + 1.0)))
        .clamp(10.0, 20.0)
        .round() as usize
}

/// Most beads the solver chooses: those of the space companion's limit,
/// and of the waveform's bound on snapshots x beads.
fn bead_cap(scene: &Scene) -> usize {
    MAX_ESTIMATED_BEADS.min(scene.output_limits().1)
}

/// Fewest steps per cycle a tolerance-driven solve starts at.
const START_STEPS: usize = 50;

/// The even number at or above `steps`. The solver chooses even step
/// counts so that the half-steps companion can run: without it the time
/// error left after extrapolation is taken as half the correction, not the
/// spread of two extrapolations, typically 4 to 10 times larger, and a
/// resolution that meets the tolerance is refined once more (heave h0 0.1
/// at Sp 3.15, tolerance 1e-3: the time part alone was estimated at
/// 1.16e-3 at 159 steps, so a third iteration ran 272; at 160 steps the
/// whole estimate is 5.3e-4, and the solve stops there in 26 ms, not 39).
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

/// Watches one run's cycle velocities and trips once they are
/// [`erratic`]: the step is then too long for the stroke, and running on
/// to the cycle limit would spend minutes on a state no result uses. The
/// solver watches each iteration's main run (and stops its companions with
/// it); [`run_all`] watches the half-steps companion, which a step that
/// suits the main run can leave too long.
#[derive(Default)]
struct Watchdog {
    velocities: Mutex<Vec<f64>>,
    tripped: AtomicBool,
}

impl Watchdog {
    /// Records the cycle `p` reports and says whether the run is tripped.
    fn trips(&self, p: &Progress) -> bool {
        if let Ok(mut v) = self.velocities.lock() {
            v.push(p.last.velocity);
            if erratic(&v) {
                self.tripped.store(true, Ordering::Relaxed);
            }
        }
        self.tripped()
    }

    fn tripped(&self) -> bool {
        self.tripped.load(Ordering::Relaxed)
    }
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
/// estimate is a guess: at heave h0 0.25, Sp 20 the step ladder at 50 steps
/// per cycle shows order 0.8, and 400 steps (8x) left the time error a
/// tenth of what was asked, where 200 meet the tolerance.
fn most_step_growth(order_steps: Option<f64>) -> f64 {
    match order_steps {
        Some(p) if p < 1.5 => 4.0,
        _ => 8.0,
    }
}

/// Runs a scene with its error estimate; when the resolution is left to
/// the solver, refines it until the extrapolated values meet the tolerance
/// (module docs) and reports those.
pub fn solve(
    scene: &Scene,
    monitor: &(dyn Fn(&Progress) -> bool + Sync),
    parallel: Parallel,
) -> Result<Estimated, SimError> {
    if !(scene.adaptive_beads() || scene.adaptive_steps()) {
        return estimate_at(scene, monitor, parallel);
    }
    let started = Instant::now();
    let tol = scene.tolerance();
    let (mut beads, mut steps) = start_resolution(scene);
    let bead_cap = bead_cap(scene).max(beads);
    // The cycle-to-cycle part gets a tenth of the budget.
    let budget = scene.with_tolerance(tol / 10.0)?.with_error_estimate(true);
    let mut iterations = 0;
    // Where the next iteration's runs start: the last one's final shape,
    // already near the periodic state, so their transient is short (a
    // time series keeps the spec's start: it shows the transient).
    let mut shape: Option<Vec<f64>> = None;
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
        let runs = match run_all(&s, &watched, parallel, shape.as_deref()) {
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
            shape = Some(runs.main.final_positions.0.clone());
        }
        let x = est.extrapolated;
        let still = scene.still_velocity(x.power);
        let rel = |e: f64, v: f64| e / v.abs().max(1e-300);
        let rel_v = |e: f64| rel(e, x.velocity.abs().max(still));
        let (ev, ep) = (rel_v(est.velocity), rel(est.power, x.power));
        let space = est.space.unwrap_or_default();
        let (tv, sv) = (
            rel_v(est.time.velocity).max(rel(est.time.power, x.power)),
            rel_v(space.velocity).max(rel(space.power, x.power)),
        );
        let met = ev <= tol && ep <= tol;
        let target = 0.4 * tol;
        let (mut next_beads, mut next_steps) = (beads, steps);
        if scene.adaptive_beads() && sv > target {
            // What is left after extrapolation shrinks at the next order.
            let g = growth(sv, target, s.discretisation().order() + 1.0, 8.0);
            next_beads = ((((beads - 1) as f64) * g).ceil() as usize + 1).min(bead_cap);
        }
        if scene.adaptive_steps() && tv > target {
            let most = most_step_growth(est.order_steps);
            next_steps = even(((steps as f64) * growth(tv, target, 2.0, most)).ceil() as usize)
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

    /// Real runs of a small scene (13 beads, 50 steps per cycle), whose
    /// values the tests then set, so that the estimate can be checked
    /// against errors known exactly.
    fn runs_of_a_small_scene() -> (Scene, Runs) {
        let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4,
                       "beads": 13, "steps_per_cycle": 50}"#;
        let scene = Scene::from_json(spec).unwrap();
        let runs = run_all(&scene, &|_| true, Parallel::No, None).unwrap();
        (scene, runs)
    }

    /// Sets a run's velocity and power to q and its change still to come
    /// to `remaining` (relative).
    fn set(r: &mut RunResult, q: f64, remaining: f64) {
        r.cycle_averages.velocity = q;
        r.cycle_averages.power = q;
        r.remaining.0 = (remaining, remaining);
    }

    /// Runs whose values follow q(h) = 1 + h^2 + b h^3 in the link length
    /// h (second order, the trapezoid model's, with a third-order term),
    /// with no time error and no transient.
    fn power_law_in_beads(b: f64) -> (Scene, Runs) {
        let (scene, mut r) = runs_of_a_small_scene();
        let h = 1.0 / 12.0;
        let q = |h: f64| 1.0 + h * h + b * h * h * h;
        set(&mut r.main, q(h), 0.0);
        set(&mut r.time_fine, q(h), 0.0);
        set(r.time_coarse.as_mut().unwrap(), q(h), 0.0);
        set(r.space_fine.as_mut().unwrap(), q(h / 2.0), 0.0);
        set(r.space_coarse.as_mut().unwrap(), q(2.0 * h), 0.0);
        (scene, r)
    }

    #[test]
    fn what_is_left_in_beads_bounds_the_extrapolation_error_without_inflating_it() {
        for b in [0.5, -0.5, 2.0] {
            let (scene, runs) = power_law_in_beads(b);
            let e = assess(&scene, &runs);
            assert_eq!(e.reported, Reported::Extrapolated, "b = {b}");
            let truth = (e.extrapolated.velocity - 1.0).abs();
            let left = e.space.unwrap().velocity;
            // The spread of the fine and coarse extrapolations over 7 is the
            // fine one's error exactly for this law, and the observed order's
            // difference (orders 1.92 to 2.22 here) adds about twice as much again:
            // 2.9 to 3.5 times the error. The spread undivided would give 9.
            assert!(
                left >= truth && left <= 5.0 * truth,
                "b = {b}: left {left:e}, true error {truth:e}"
            );
        }
    }

    /// Which run of [`power_law_in_beads`] a transient is put on.
    #[derive(Clone, Copy, Debug)]
    enum Which {
        Main,
        TimeFine,
        SpaceFine,
        SpaceCoarse,
    }

    fn run_of(r: &mut Runs, which: Which) -> &mut RunResult {
        match which {
            Which::Main => &mut r.main,
            Which::TimeFine => &mut r.time_fine,
            Which::SpaceFine => r.space_fine.as_mut().unwrap(),
            Which::SpaceCoarse => r.space_coarse.as_mut().unwrap(),
        }
    }

    #[test]
    fn the_companions_transients_count_in_the_estimate() {
        // The extrapolated velocity's weights (trapezoid, p = 2): with the
        // fine space companion m (1 - 4/3 - 4/3) + 4/3 q_time + 4/3 q_fine;
        // without it, m (1 - 4/3 + 1/3) + 4/3 q_time - 1/3 q_coarse.
        let cases = [
            (true, Which::TimeFine, 4.0 / 3.0),
            (true, Which::SpaceFine, 4.0 / 3.0),
            (true, Which::Main, 5.0 / 3.0),
            (false, Which::SpaceCoarse, 1.0 / 3.0),
            (false, Which::Main, 0.0),
        ];
        for (with_fine, which, weight) in cases {
            let (scene, mut runs) = power_law_in_beads(0.5);
            if !with_fine {
                runs.space_fine = None;
            }
            let quiet = assess(&scene, &runs);
            let eps = 1e-6;
            let q = run_of(&mut runs, which).cycle_averages.velocity;
            set(run_of(&mut runs, which), q, eps);
            let e = assess(&scene, &runs);
            assert_eq!(e.reported, Reported::Extrapolated, "{which:?}");
            let expected = weight * eps * q.abs();
            let added = e.transient.velocity - quiet.transient.velocity;
            assert!(
                (added - expected).abs() <= 1e-9 * eps,
                "{which:?} (fine space companion: {with_fine}): transient grew by {added:e}, expected {expected:e}"
            );
            assert!(e.velocity >= quiet.velocity + 0.999 * expected);
        }
    }

    #[test]
    fn results_read_back_from_json_as_themselves() {
        // The service stores a result as JSON and reads it back as this
        // type: every optional part, present or absent, must survive.
        for spec in [
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 5,
                "steps_per_cycle": 20, "cycles": 3, "error_estimate": false}"#,
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "tolerance": 1e-2,
                "outputs": {"waveform": {"snapshots": 4}, "time_series": {"samples_per_cycle": 5}}}"#,
            r#"{"drive": {"kind": "torque", "max_angle_deg": 30}, "beads": 11, "steps_per_cycle": 40,
                "cycles": 6, "physical": {"length_um": 10, "bending_rigidity_pn_um2": 0.04,
                "frequency_hz": 1, "viscosity_mpa_s": 1, "radius_nm": 4}}"#,
        ] {
            let scene = Scene::from_json(spec).expect("scene");
            let e = solve(&scene, &|_| true, Parallel::No).expect("run");
            let json = serde_json::to_string(&e).expect("serialise");
            let back: Estimated = serde_json::from_str(&json).expect("read back");
            assert_eq!(back, e, "{spec}");
            assert_eq!(serde_json::to_string(&back).expect("again"), json);
        }
    }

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

    #[test]
    fn efficiency_error_follows_velocity_and_power() {
        let s = Scene::from_json(r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4}"#)
            .expect("scene");
        let t = triple(&s, [0.01, 2.0], [0.0001, 0.02]);
        let e = eta(&s, [0.01, 2.0]);
        assert!(
            (t.efficiency - e * (2.0 * 0.01 + 0.01)).abs() < 1e-15 * e.max(1.0),
            "{t:?}"
        );
    }
}
