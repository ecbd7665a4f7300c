//! The loop that drives an integrator cycle after cycle, and its result.
//!
//! A run steps whole periods, measures each cycle's averages
//! (`observe::CycleMeter`), and stops when they have settled
//! (`observe::settled`) or `cycles` is reached. For a torque drive given
//! by `max_angle_deg` the torque amplitude B is found on the way: start
//! from the linear theory's B, run until settled, measure the end angle's
//! amplitude, correct B by a secant step and go on from the current state,
//! until the angle matches to `tolerance`.
//!
//! [`run_many`] runs scenes on the rayon pool. Each scene runs on one
//! thread with no shared state, so its result does not depend on the
//! pool's size, bit for bit.

use crate::sim::drag::DragLaw;
use crate::sim::error::SimError;
use crate::sim::error::SpecError;
use crate::sim::filament::{from_link_angles, max_link_error, resample, straight};
use crate::sim::integrate::implicit::local::LocalStep;
use crate::sim::integrate::implicit::rpy::RpyStep;
use crate::sim::integrate::implicit::Implicit;
use crate::sim::integrate::paper::{self, Paper};
use crate::sim::integrate::{Forcing, Integrator, Params};
use crate::sim::model::{Drive, HydrodynamicsModel, IntegratorKind, Scene, SpecInput, Start};
use crate::sim::observe::{
    is_sample_step, remaining_change, settled, CycleAngles, CycleAverage, CycleMeter, Observables,
    TimeSeries, Waveform, WaveformRecorder,
};
use crate::sim::theory::{torque_for_angle, DriveKind, LinearShape};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Most secant corrections of the torque amplitude.
const MAX_ANGLE_ITERATIONS: usize = 12;
/// The angle search matches the end angle to the scene's tolerance over
/// this (relative): the velocity and the power go as the angle squared at
/// small amplitude, so what is left of the mismatch moves them by a fifth
/// of the tolerance at most.
const ANGLE_SHARE: f64 = 10.0;

/// The drive as run.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct DriveReport {
    pub kind: DriveKind,
    /// h0 / L (heave) or B L / k (torque), the value used.
    pub amplitude: f64,
    /// Measured amplitude of the tangent angle at s = 0 over the last cycle, degrees.
    pub max_angle_deg: f64,
    /// Torque given by angle: corrections of B made, and whether the angle
    /// matched: what is left of its mismatch moves the velocity and the
    /// power (as the angle squared) by less than the tolerance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_iterations: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_matched: Option<bool>,
}

/// Averages of the last cycle, and how the run ended.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct CycleAverages {
    /// Swimming velocity along the mean axis (`observe`), lengths per cycle.
    pub velocity: f64,
    /// Lab-frame centroid displacement per cycle, lengths per cycle.
    pub velocity_x: f64,
    pub velocity_y: f64,
    /// Mean drive power, k^2 / (xi_perp L^5) (docs/model.md).
    pub power: f64,
    /// xi_par L U^2 / <P>, U the swimming velocity per unit time.
    pub efficiency: f64,
    pub cycles_run: usize,
    pub converged: bool,
    /// Mean angle of the filament's principal axis over the last cycle,
    /// radians from the x axis, pointing from the driven to the free end.
    pub axis_angle: f64,
}

/// How the answer was computed.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Numerics {
    pub integrator: IntegratorKind,
    pub beads: usize,
    pub dt: f64,
    pub steps_per_cycle: usize,
    pub steps: u64,
    pub run_time_s: f64,
    /// Largest relative link-length error at the start and the end of every cycle
    /// (every step is checked against 1e-9 and fails beyond it).
    pub max_link_error: f64,
    /// Paper integrator: bead mass and the stability bound on dt.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bead_mass: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stability_bound: Option<f64>,
    /// The error estimate's companion runs, with their run times.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub companion_runs: Vec<CompanionRun>,
}

/// Which companion of the error estimate a run is (`estimate`): twice or
/// half the steps per cycle, twice or half the links, or half of both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompanionRole {
    Time,
    TimeCoarse,
    Space,
    SpaceCoarse,
    Coarse,
}

impl CompanionRole {
    /// The role as the result names it (`numerics.companion_runs[].role`).
    pub fn name(self) -> &'static str {
        match self {
            CompanionRole::Time => "time",
            CompanionRole::TimeCoarse => "time_coarse",
            CompanionRole::Space => "space",
            CompanionRole::SpaceCoarse => "space_coarse",
            CompanionRole::Coarse => "coarse",
        }
    }
}

/// Run time and resolution of one companion run of the error estimate.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct CompanionRun {
    pub role: CompanionRole,
    pub beads: usize,
    pub steps_per_cycle: usize,
    pub cycles_run: usize,
    pub run_time_s: f64,
    /// Its velocity, power and efficiency: the rungs the estimate
    /// extrapolates from (absent in results stored by earlier versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Observables>,
    /// A torque given by angle: the end angle it reached, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angle_deg: Option<f64>,
}

/// The drag law as run (docs/model.md, "Hydrodynamics").
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct HydrodynamicsReport {
    pub model: HydrodynamicsModel,
    /// Local drag: xi_perp / xi_par.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_ratio: Option<f64>,
    /// RPY: the beads' radius a / L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// RPY: the fluid's viscosity, (ln(L / a) + 1/2) / (4 pi) in the units
    /// where xi_perp = 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<f64>,
    /// RPY: gamma(a), the drag ratio of the local law of the same filament
    /// (the efficiency's xi_par is xi_perp / gamma(a)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local_drag_ratio: Option<f64>,
}

impl HydrodynamicsReport {
    fn of(scene: &Scene) -> HydrodynamicsReport {
        let h = scene.hydrodynamics();
        let (drag_ratio, viscosity, local_drag_ratio) = match scene.drag_law() {
            DragLaw::Local(_) => (Some(scene.drag_ratio()), None, None),
            DragLaw::Rpy(m) => (None, Some(m.viscosity), Some(scene.drag_ratio())),
        };
        HydrodynamicsReport {
            model: h.model(),
            drag_ratio,
            radius: h.radius(),
            viscosity,
            local_drag_ratio,
        }
    }
}

/// Everything a run returns. Optional outputs are absent unless asked for.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct RunResult {
    pub spec: SpecInput,
    /// The drag law as run (absent in results stored by earlier versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hydrodynamics: Option<HydrodynamicsReport>,
    pub drive: DriveReport,
    pub cycle_averages: CycleAverages,
    /// Every cycle's averages, in order.
    pub cycles: Vec<CycleAverage>,
    pub numerics: Numerics,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub waveform: Option<Waveform>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_series: Option<TimeSeries>,
}

/// A finished run as the solver sees it: the result it reports, and the
/// state a refinement of the same scene goes on from.
#[derive(Debug, Clone)]
pub struct Run {
    pub report: RunResult,
    /// Where the run ended: where a finer run of the same scene may start
    /// (`estimate::solve`).
    pub end: End,
    /// Estimated relative change of the cycle averages still to come
    /// (`observe::remaining_change`), infinite when it did not settle.
    pub tail: Observables,
}

/// The state a run ended in.
#[derive(Debug, Clone, PartialEq)]
pub struct End {
    /// Bead positions.
    pub shape: Vec<f64>,
    /// The drive's amplitude (`DriveReport::amplitude`): for a torque
    /// given by angle, the B found.
    pub amplitude: f64,
}

/// What watches a run: called after every cycle, it cancels the run by
/// returning false.
pub type Monitor<'a> = dyn Fn(&Progress) -> bool + Sync + 'a;

/// Progress after each cycle, for a caller that shows or cancels.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub cycles_done: usize,
    pub max_cycles: usize,
    pub last: CycleAverage,
    /// True for the companion runs of an error estimate (not the main run).
    pub companion: bool,
}

/// Runs a scene to its settled cycle averages.
pub fn run(scene: &Scene) -> Result<RunResult, SimError> {
    run_with(scene, &|_| true)
}

/// Runs many scenes in parallel on the current rayon pool, results in order.
pub fn run_many(scenes: &[Scene]) -> Vec<Result<RunResult, SimError>> {
    scenes.par_iter().map(run).collect()
}

/// The integrator parameters of a scene.
pub fn params_for(scene: &Scene) -> Params {
    Params {
        beads: scene.beads(),
        dl: scene.link_length(),
        bending: scene.bending_constant(),
        dt: scene.dt(),
    }
}

/// The drive's theory kind and its first amplitude (B from the linear
/// theory when the torque is given by angle).
fn initial_forcing(scene: &Scene) -> Result<Forcing, SimError> {
    let omega = scene.omega();
    Ok(match scene.drive() {
        Drive::Heave { amplitude } => Forcing::Heave {
            h0: amplitude,
            omega,
        },
        Drive::Torque { amplitude } => Forcing::Torque {
            b: amplitude,
            omega,
        },
        Drive::TorqueAngle { max_angle_deg } => Forcing::Torque {
            b: torque_for_angle(scene.sp(), max_angle_deg)?,
            omega,
        },
    })
}

/// Initial bead positions.
fn initial_shape(scene: &Scene, forcing: Forcing) -> Result<Vec<f64>, SimError> {
    match scene.start() {
        Start::Straight => Ok(straight(scene.beads())),
        Start::Linear => {
            let (kind, amp) = match forcing {
                Forcing::Heave { h0, .. } => (DriveKind::Heave, h0),
                Forcing::Torque { b, .. } => (DriveKind::Torque, b),
            };
            let shape = LinearShape::new(kind, scene.sp(), amp)?;
            let dl = scene.link_length();
            // Link angles from the slope at the link midpoints at t = 0;
            // the first bead sits where the drive puts it.
            let angles: Vec<f64> = (0..scene.beads() - 1)
                .map(|l| shape.derivative((l as f64 + 0.5) * dl, 1).re.atan())
                .collect();
            Ok(from_link_angles(
                [0.0, shape.displacement(0.0, 0.0)],
                &angles,
            ))
        }
    }
}

/// The scene's integrator from the positions `r0`, driven by `forcing`.
pub fn integrator(
    scene: &Scene,
    forcing: Forcing,
    r0: Vec<f64>,
) -> Result<Box<dyn Integrator>, SimError> {
    let p = params_for(scene);
    // The one place the drag law picks the integrator's linear algebra.
    Ok(match (scene.integrator(), scene.drag_law()) {
        (IntegratorKind::Implicit, DragLaw::Local(d)) => {
            Box::new(Implicit::new(p, LocalStep::new(d, &p), forcing, r0))
        }
        (IntegratorKind::Implicit, DragLaw::Rpy(m)) => {
            Box::new(Implicit::new(p, RpyStep::new(m, &p, &forcing), forcing, r0))
        }
        (IntegratorKind::Paper, DragLaw::Local(d)) => {
            Box::new(Paper::new(p, d, forcing, r0, scene.mass(), scene.period())?)
        }
        (IntegratorKind::Paper, DragLaw::Rpy(_)) => {
            return Err(
                SpecError::new("integrator", "the paper's integrator runs local drag only").into(),
            )
        }
    })
}

/// Secant search for the torque amplitude that gives the requested angle.
struct AngleSearch {
    target: f64,
    tol: f64,
    prev: Option<(f64, f64)>,
    iterations: usize,
    matched: bool,
}

impl AngleSearch {
    /// The search a scene needs: for a torque given by angle, to match it
    /// to a tenth of the scene's tolerance ([`ANGLE_SHARE`]).
    fn of(scene: &Scene) -> Option<AngleSearch> {
        match scene.drive() {
            Drive::TorqueAngle { max_angle_deg } => Some(AngleSearch {
                target: max_angle_deg.to_radians(),
                tol: scene.tolerance() / ANGLE_SHARE,
                prev: None,
                iterations: 0,
                matched: false,
            }),
            _ => None,
        }
    }

    /// Whether what is left of the mismatch of `measured` moves the
    /// velocity and the power, as the angle squared, by less than the
    /// scene's tolerance.
    fn effect_within(&self, measured: f64, scene: &Scene) -> bool {
        2.0 * self.mismatch(measured) <= scene.tolerance()
    }

    /// The relative mismatch of a measured angle.
    fn mismatch(&self, measured: f64) -> f64 {
        (measured - self.target).abs() / self.target
    }

    /// Next B, or None when the measured angle matches (or we gave up).
    fn next(&mut self, b: f64, measured: f64) -> Option<f64> {
        if self.mismatch(measured) <= self.tol {
            self.matched = true;
            return None;
        }
        if self.iterations >= MAX_ANGLE_ITERATIONS || measured <= 0.0 {
            return None;
        }
        self.iterations += 1;
        let proportional = b * self.target / measured;
        let next = match self.prev {
            Some((b0, a0)) if (measured - a0).abs() > 1e-14 => {
                let s = b + (self.target - measured) * (b - b0) / (measured - a0);
                if s > 0.0 && s.is_finite() {
                    s
                } else {
                    proportional
                }
            }
            _ => proportional,
        };
        self.prev = Some((b, measured));
        Some(next)
    }
}

/// Builds the scene's integrator without stepping it: the errors a run
/// would meet before its first step (a step above the paper's bound, a
/// theory that cannot start the torque search), found at once.
pub fn preflight(scene: &Scene) -> Result<(), SimError> {
    let forcing = initial_forcing(scene)?;
    let r0 = initial_shape(scene, forcing)?;
    integrator(scene, forcing, r0).map(drop)
}

/// Runs a scene, calling `monitor` after every cycle; the run stops with
/// `SimError::Cancelled` when the monitor returns false.
pub fn run_with(scene: &Scene, monitor: &Monitor) -> Result<RunResult, SimError> {
    start(scene, monitor).map(|r| r.report)
}

/// Runs a scene from its `start`, keeping the end state.
pub fn start(scene: &Scene, monitor: &Monitor) -> Result<Run, SimError> {
    let forcing = initial_forcing(scene)?;
    let r0 = initial_shape(scene, forcing)?;
    drive_from(scene, forcing, r0, Origin::Cold, monitor)
}

/// Goes on from where an earlier run of the same filament ended: its end
/// shape, resampled to this scene's beads, and its drive amplitude,
/// where a torque given by angle starts its search (the earlier run's B
/// is nearer than the linear theory's).
pub fn resume(scene: &Scene, end: &End, monitor: &Monitor) -> Result<Run, SimError> {
    let forcing = match (scene.drive(), initial_forcing(scene)?) {
        (Drive::TorqueAngle { .. }, Forcing::Torque { omega, .. }) => Forcing::Torque {
            b: end.amplitude,
            omega,
        },
        (_, forcing) => forcing,
    };
    let r0 = resample(&end.shape, scene.beads());
    drive_from(scene, forcing, r0, Origin::Warm, monitor)
}

/// The scene's initial bead positions (`start`), rotated by `angle`
/// radians about the driven bead: a start the spec does not offer, for
/// checking that results do not depend on the initial orientation.
pub fn rotated_start(scene: &Scene, angle: f64) -> Result<Vec<f64>, SimError> {
    let mut r = initial_shape(scene, initial_forcing(scene)?)?;
    let (c, s) = (angle.cos(), angle.sin());
    let (x0, y0) = (r[0], r[1]);
    for p in r.chunks_exact_mut(2) {
        let (dx, dy) = (p[0] - x0, p[1] - y0);
        p[0] = x0 + c * dx - s * dy;
        p[1] = y0 + s * dx + c * dy;
    }
    Ok(r)
}

/// Runs a scene from the bead positions `r0` (2 n values, links of the
/// scene's length), calling `monitor` after every cycle. The cycles run
/// until settled (`observe::settled`); a torque given by angle then lets
/// the [`AngleSearch`] correct B and settles again, until it matches.
pub fn run_from(scene: &Scene, r0: Vec<f64>, monitor: &Monitor) -> Result<Run, SimError> {
    drive_from(scene, initial_forcing(scene)?, r0, Origin::Cold, monitor)
}

/// Where a run's first shape comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Origin {
    /// A shape that is no periodic state of the scene (at rest, the
    /// linear theory's, one given): the first cycle's change from it is the
    /// start-up's jolt rather than the decay of the modes that remain, and
    /// the settling rule leaves it out.
    Cold,
    /// An earlier run's end, near its periodic state already.
    Warm,
}

/// [`run_from`] with the drive's first amplitude given.
fn drive_from(
    scene: &Scene,
    forcing: Forcing,
    r0: Vec<f64>,
    origin: Origin,
    monitor: &Monitor,
) -> Result<Run, SimError> {
    let started = Instant::now();
    let mut cycles = Cycles::new(scene, forcing, r0)?;
    let mut search = AngleSearch::of(scene);
    // The first cycle whose change from the one before says how far the
    // run has settled.
    let mut settling_from = match origin {
        Origin::Cold => 1,
        Origin::Warm => 0,
    };
    let mut converged = false;
    for cycle in 0..scene.cycles() {
        let avg = cycles.run_one()?;
        let progress = Progress {
            cycles_done: cycle + 1,
            max_cycles: scene.cycles(),
            last: avg,
            companion: false,
        };
        if !monitor(&progress) {
            return Err(SimError::Cancelled { cycles: cycle + 1 });
        }
        let still = scene.still_velocity(avg.power);
        if !settled(
            settling(&cycles.history, settling_from),
            scene.tolerance(),
            still,
        ) {
            continue;
        }
        let next = match (search.as_mut(), cycles.forcing) {
            (Some(s), Forcing::Torque { b, omega }) => s
                .next(b, cycles.angles.end_amplitude)
                .map(|b| Forcing::Torque { b, omega }),
            _ => None,
        };
        match next {
            Some(forcing) => {
                cycles.set_forcing(forcing);
                settling_from = cycles.history.len();
            }
            None => {
                converged = search.as_ref().is_none_or(|s| s.matched);
                break;
            }
        }
    }
    cycles.finish(scene, search.as_ref(), converged, settling_from, started)
}

/// The cycles whose changes say how far a run has settled: those from
/// `from` on (`Origin`; after a new torque, from the first at it).
fn settling(history: &[CycleAverage], from: usize) -> &[CycleAverage] {
    &history[from.min(history.len())..]
}

/// The cycle driver: an integrator stepped a period at a time, with every
/// cycle's averages and the outputs the scene asks for.
struct Cycles {
    integ: Box<dyn Integrator>,
    forcing: Forcing,
    nsteps: usize,
    period: f64,
    dt: f64,
    dl: f64,
    drag_ratio: f64,
    waveform: Option<WaveformRecorder>,
    samples: Option<usize>,
    series: Option<TimeSeries>,
    history: Vec<CycleAverage>,
    /// The last cycle's axis and end-angle amplitude.
    angles: CycleAngles,
    max_link: f64,
}

impl Cycles {
    fn new(scene: &Scene, forcing: Forcing, r0: Vec<f64>) -> Result<Cycles, SimError> {
        let nsteps = scene.steps_per_cycle();
        let max_link = max_link_error(&r0, scene.link_length());
        let outputs = scene.outputs();
        let samples = outputs.time_series.as_ref().map(|t| t.samples_per_cycle);
        Ok(Cycles {
            integ: integrator(scene, forcing, r0)?,
            forcing,
            nsteps,
            period: scene.period(),
            dt: scene.dt(),
            dl: scene.link_length(),
            drag_ratio: scene.drag_ratio(),
            waveform: (outputs.waveform.as_ref())
                .map(|w| WaveformRecorder::new(w.snapshots, nsteps)),
            samples,
            series: samples.map(|_| TimeSeries::default()),
            history: Vec::new(),
            angles: CycleAngles {
                axis: 0.0,
                end_amplitude: 0.0,
            },
            max_link,
        })
    }

    fn set_forcing(&mut self, forcing: Forcing) {
        self.forcing = forcing;
        self.integ.set_forcing(forcing);
    }

    /// Steps one period, recording the outputs, and returns its averages.
    fn run_one(&mut self) -> Result<CycleAverage, SimError> {
        let (integ, nsteps) = (&mut self.integ, self.nsteps);
        let mut meter = CycleMeter::begin(integ.positions());
        if let Some(w) = self.waveform.as_mut() {
            w.record(0, nsteps, integ.time(), integ.positions());
        }
        for j in 1..=nsteps {
            let work = integ.step()?;
            let r = integ.positions();
            meter.record(r, work);
            if let Some(w) = self.waveform.as_mut() {
                w.record(j, nsteps, integ.time(), r);
            }
            if let (Some(ts), Some(s)) = (self.series.as_mut(), self.samples) {
                if is_sample_step(j, s, nsteps) {
                    ts.push(integ.time(), r, integ.drive_force(), work / self.dt);
                }
            }
        }
        self.max_link = self
            .max_link
            .max(max_link_error(integ.positions(), self.dl));
        if let Some(w) = self.waveform.as_mut() {
            w.end_cycle();
        }
        let (avg, angles) = meter.finish(integ.positions(), self.period, self.drag_ratio);
        self.history.push(avg);
        self.angles = angles;
        Ok(avg)
    }

    /// The run's result and end state.
    fn finish(
        self,
        scene: &Scene,
        search: Option<&AngleSearch>,
        converged: bool,
        settling_from: usize,
        started: Instant,
    ) -> Result<Run, SimError> {
        let history = self.history;
        let last = *history.last().ok_or(SimError::Cancelled { cycles: 0 })?;
        let (kind, amplitude) = match self.forcing {
            Forcing::Heave { h0, .. } => (DriveKind::Heave, h0),
            Forcing::Torque { b, .. } => (DriveKind::Torque, b),
        };
        let (bead_mass, stability_bound) = match (scene.integrator(), scene.drag_law()) {
            (IntegratorKind::Paper, DragLaw::Local(d)) => {
                let p = params_for(scene);
                let m = paper::bead_mass(&p, &d, scene.mass(), scene.omega());
                (Some(m), Some(paper::stability_bound(&p, m)))
            }
            _ => (None, None),
        };
        let still_end = scene.still_velocity(last.power);
        let tol = scene.tolerance();
        let tail = remaining_change(settling(&history, settling_from), tol, still_end)
            .or_else(|| remaining_change(&history, tol, still_end))
            .unwrap_or(Observables {
                velocity: f64::INFINITY,
                power: f64::INFINITY,
                efficiency: f64::INFINITY,
            });
        let report = RunResult {
            spec: scene.to_input(),
            hydrodynamics: Some(HydrodynamicsReport::of(scene)),
            drive: DriveReport {
                kind,
                amplitude,
                max_angle_deg: self.angles.end_amplitude.to_degrees(),
                angle_iterations: search.map(|s| s.iterations),
                angle_matched: search.map(|s| s.effect_within(self.angles.end_amplitude, scene)),
            },
            cycle_averages: CycleAverages {
                velocity: last.velocity,
                velocity_x: last.velocity_x,
                velocity_y: last.velocity_y,
                power: last.power,
                efficiency: last.efficiency,
                cycles_run: history.len(),
                converged,
                axis_angle: self.angles.axis,
            },
            numerics: Numerics {
                integrator: scene.integrator(),
                beads: scene.beads(),
                dt: self.dt,
                steps_per_cycle: self.nsteps,
                steps: (history.len() * self.nsteps) as u64,
                run_time_s: started.elapsed().as_secs_f64(),
                max_link_error: self.max_link,
                bead_mass,
                stability_bound,
                companion_runs: Vec::new(),
            },
            waveform: self.waveform.and_then(WaveformRecorder::into_last),
            cycles: history,
            time_series: self.series,
        };
        Ok(Run {
            report,
            end: End {
                shape: self.integ.positions().to_vec(),
                amplitude,
            },
            tail,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::filament::link_angle;
    use std::sync::Mutex;

    /// A small, quick scene: 12 beads, 40 steps per cycle.
    fn small(extra: &str) -> Scene {
        let spec = format!(
            r#"{{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": 4,
                 "beads": 12, "steps_per_cycle": 40{extra}}}"#
        );
        Scene::from_json(&spec).expect("valid")
    }

    #[test]
    fn a_run_stops_at_the_cycles_asked_when_it_has_not_settled() {
        let scene = small(r#", "cycles": 3, "tolerance": 1e-12"#);
        let r = run(&scene).expect("runs");
        assert_eq!(r.cycle_averages.cycles_run, 3);
        assert!(!r.cycle_averages.converged);
        assert_eq!(r.cycles.len(), 3);
        assert_eq!(r.numerics.steps, 3 * 40);
        assert_eq!(r.numerics.steps_per_cycle, 40);
        assert_eq!(r.spec, scene.to_input());
        let last = r.cycles.last().expect("a cycle");
        assert_eq!(r.cycle_averages.velocity, last.velocity);
        assert_eq!(r.cycle_averages.power, last.power);
    }

    #[test]
    fn a_run_stops_once_settled_before_the_cap() {
        let r = run(&small(r#", "cycles": 200, "tolerance": 1e-3"#)).expect("runs");
        let c = &r.cycle_averages;
        assert!(c.converged, "{c:?}");
        assert!(c.cycles_run < 200 && c.cycles_run >= 2, "{c:?}");
        assert!(c.power > 0.0, "{c:?}");
    }

    #[test]
    fn the_monitor_sees_every_cycle_and_cancels_the_run() {
        let scene = small(r#", "cycles": 5, "tolerance": 1e-12"#);
        let seen = Mutex::new(Vec::new());
        let r = run_with(&scene, &|p| {
            seen.lock()
                .expect("lock")
                .push((p.cycles_done, p.max_cycles, p.companion));
            true
        })
        .expect("runs");
        let seen = seen.into_inner().expect("lock");
        assert_eq!(seen, (1..=5).map(|c| (c, 5, false)).collect::<Vec<_>>());
        assert_eq!(r.cycle_averages.cycles_run, 5);
        let calls = Mutex::new(0);
        let e = run_with(&scene, &|p| {
            *calls.lock().expect("lock") += 1;
            p.cycles_done < 2
        })
        .expect_err("cancelled");
        assert_eq!(e, SimError::Cancelled { cycles: 2 });
        assert_eq!(*calls.lock().expect("lock"), 2);
    }

    #[test]
    fn optional_outputs_come_only_when_asked() {
        let plain = run(&small(r#", "cycles": 2"#)).expect("runs");
        assert!(plain.waveform.is_none() && plain.time_series.is_none());
        let scene = small(
            r#", "cycles": 3, "tolerance": 1e-12,
               "outputs": {"waveform": {"snapshots": 5}, "time_series": {"samples_per_cycle": 4}}"#,
        );
        let r = run(&scene).expect("runs");
        let w = r.waveform.expect("waveform");
        assert_eq!((w.phase.len(), w.x.len(), w.y.len()), (5, 5, 5));
        assert!(w.x.iter().chain(&w.y).all(|b| b.len() == 12));
        // The last cycle's snapshots, from its start, in order.
        assert_eq!(w.phase[0], 0.0);
        assert!(
            w.phase.windows(2).all(|p| p[0] < p[1] && p[1] < 1.0),
            "{:?}",
            w.phase
        );
        let period = scene.period();
        assert!((w.t[0] - 2.0 * period).abs() < 1e-12 * period, "{:?}", w.t);
        let ts = r.time_series.expect("time series");
        assert_eq!(ts.t.len(), 3 * 4);
        assert_eq!(ts.power.len(), ts.t.len());
        assert!(ts.t.windows(2).all(|t| t[0] < t[1]));
        assert!(
            (ts.t[11] - 3.0 * period).abs() < 1e-12 * period,
            "{:?}",
            ts.t
        );
    }

    #[test]
    fn the_paper_integrator_reports_its_mass_and_bound() {
        let paper = Scene::from_json(
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 12,
                "integrator": "paper", "cycles": 2}"#,
        )
        .expect("valid");
        let r = run(&paper).expect("runs");
        let (m, bound) = (r.numerics.bead_mass, r.numerics.stability_bound);
        assert!(m.is_some_and(|m| m > 0.0), "{m:?}");
        assert!(bound.is_some_and(|b| r.numerics.dt < b), "{bound:?}");
        assert_eq!(r.numerics.integrator, IntegratorKind::Paper);
        let implicit = run(&small(r#", "cycles": 2"#)).expect("runs");
        assert_eq!(implicit.numerics.bead_mass, None);
        assert_eq!(implicit.numerics.stability_bound, None);
        for r in [&r, &implicit] {
            assert!(r.numerics.max_link_error < 1e-9, "{:?}", r.numerics);
        }
    }

    #[test]
    fn rotated_start_turns_the_start_about_the_driven_bead() {
        let scene = small(r#", "start": "linear""#);
        let r0 = rotated_start(&scene, 0.0).expect("start");
        let angle = 0.7;
        let r = rotated_start(&scene, angle).expect("start");
        assert_eq!((r[0], r[1]), (r0[0], r0[1]));
        let dl = scene.link_length();
        assert!(max_link_error(&r, dl) < 1e-12);
        for l in 0..scene.beads() - 1 {
            let turned = link_angle(&r, l) - link_angle(&r0, l);
            assert!((turned - angle).abs() < 1e-12, "link {l}: {turned}");
        }
        // The run goes on from that start.
        let cycles = Mutex::new(0);
        let run = run_from(&scene, r, &|p| {
            *cycles.lock().expect("lock") = p.cycles_done;
            p.cycles_done < 1
        });
        assert_eq!(
            run.expect_err("cancelled"),
            SimError::Cancelled { cycles: 1 }
        );
        assert_eq!(*cycles.lock().expect("lock"), 1);
    }

    #[test]
    fn run_many_returns_each_scenes_result_in_order() {
        let scenes: Vec<Scene> = [3.0, 5.0]
            .iter()
            .map(|sp| {
                Scene::from_json(&format!(
                    r#"{{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": {sp},
                         "beads": 10, "steps_per_cycle": 40, "cycles": 3}}"#
                ))
                .expect("valid")
            })
            .collect();
        let many = run_many(&scenes);
        assert_eq!(many.len(), 2);
        for (scene, r) in scenes.iter().zip(many) {
            let r = r.expect("runs");
            let alone = run(scene).expect("runs");
            assert_eq!(r.spec, scene.to_input());
            assert_eq!(r.cycle_averages, alone.cycle_averages);
        }
    }
}
