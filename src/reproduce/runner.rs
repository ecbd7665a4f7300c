//! Runs the experiments' scenes in parallel and keeps what the reports need.
//!
//! Every scene is a typed job spec ([`SpecInput`], as a user would write
//! it), asked for through a [`Plan`], which answers with a [`RunId`];
//! identical specs from different experiments are one run with one id.
//! [`run_all`] runs the plan and [`Results::get`] gives a run's outcome by
//! its id. The independent runs go to
//! rayon one task each (`par_iter`), and each runs with its error estimate
//! through `estimate::solve(.., Parallel::No)`, so its companion runs stay on
//! the task's own thread instead of nesting more parallelism.
//!
//! What is reported for a run (`Measured`) is what the result reports:
//! the Richardson-extrapolated value of the error estimate with the
//! estimated error of that extrapolation, unless the estimate found it
//! untrustworthy; the main run's own (raw) value and its error are kept
//! beside it for the CSVs.

use crate::sim::estimate::{solve, Estimated, Parallel};
use crate::sim::observe::Waveform;
use crate::sim::{Scene, SpecInput};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// One scene to run: a label for the progress lines, its spec and the
/// spec's identity ([`key`]).
#[derive(Debug, Clone)]
struct Job {
    label: String,
    spec: SpecInput,
    key: String,
}

/// A run of a [`Plan`]: what a report reads its outcome by
/// ([`Results::get`]). Only a plan makes one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunId(usize);

/// The distinct runs asked for, in the order first asked.
#[derive(Debug, Default)]
pub struct Plan {
    jobs: Vec<Job>,
    by_key: BTreeMap<String, RunId>,
}

impl Plan {
    /// Asks for a run of `spec`, labelled `label` in the progress lines;
    /// an equal spec asked for before (by any experiment) is the same
    /// run, with the same id and its first label.
    pub fn add(&mut self, label: impl Into<String>, spec: SpecInput) -> RunId {
        let key = key(&spec);
        if let Some(&id) = self.by_key.get(&key) {
            return id;
        }
        let id = RunId(self.jobs.len());
        self.by_key.insert(key.clone(), id);
        self.jobs.push(Job {
            label: label.into(),
            spec,
            key,
        });
        id
    }

    /// How many distinct runs.
    pub fn len(&self) -> usize {
        self.jobs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.jobs.is_empty()
    }
}

/// The numbers the reports use from one run.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Extrapolated velocity, lengths per cycle, and its estimated error.
    pub velocity: f64,
    pub velocity_err: f64,
    /// The main run's own velocity and its estimated error.
    pub raw_velocity: f64,
    pub raw_velocity_err: f64,
    pub power: f64,
    pub power_err: f64,
    pub efficiency: f64,
    pub efficiency_err: f64,
    /// Measured amplitude of the tangent angle at the driven end, degrees.
    pub end_angle_deg: f64,
    /// The drive amplitude used (h0 / L, or the torque B L / k found).
    pub drive_amplitude: f64,
    pub beads: usize,
    pub steps_per_cycle: usize,
    pub cycles_run: usize,
    /// The main run settled (and a torque's angle matched) and every
    /// companion settled before running out of cycles.
    pub converged: bool,
    /// Wall time of the run and its companions, seconds (one thread).
    pub wall_s: f64,
    pub waveform: Option<Waveform>,
}

/// A run that produced no answer: the error's code and message.
#[derive(Debug, Clone)]
pub struct Failure {
    pub code: String,
    pub message: String,
}

pub type Outcome = Result<Measured, Failure>;

/// Every run's outcome, by [`RunId`], beside its spec's identity.
#[derive(Debug, Default)]
pub struct Results {
    runs: Vec<(String, Outcome)>,
}

/// A spec's identity: its JSON with the keys sorted (through a JSON value,
/// whose map is ordered), the form the index lists unstable runs by.
fn key(spec: &SpecInput) -> String {
    serde_json::to_value(spec).map_or_else(|e| format!("unencodable spec: {e}"), |v| v.to_string())
}

impl Results {
    /// The outcome of a run of the plan these results ran. (An id of
    /// another plan, the one thing a caller could get wrong, names no run
    /// or another one.)
    pub fn get(&self, id: RunId) -> &Outcome {
        static MISSING: std::sync::OnceLock<Outcome> = std::sync::OnceLock::new();
        self.runs.get(id.0).map_or_else(
            || {
                MISSING.get_or_init(|| {
                    Err(Failure {
                        code: "not_run".into(),
                        message: "the run was not among the planned runs".into(),
                    })
                })
            },
            |(_, o)| o,
        )
    }

    /// Outcomes that failed or did not converge, with their specs, in the
    /// order of the specs' identities.
    pub fn unstable(&self) -> Vec<(&str, String)> {
        let mut out: Vec<(&str, String)> = self
            .runs
            .iter()
            .filter_map(|(k, o)| match o {
                Ok(m) if m.converged => None,
                Ok(m) => Some((
                    k.as_str(),
                    format!("did not converge ({} cycles)", m.cycles_run),
                )),
                Err(f) => Some((k.as_str(), format!("{}: {}", f.code, f.message))),
            })
            .collect();
        out.sort_unstable_by(|a, b| a.0.cmp(b.0));
        out
    }

    pub fn len(&self) -> usize {
        self.runs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }

    /// Sum of the runs' wall times (each on one thread, companions
    /// included), seconds.
    pub fn summed_run_seconds(&self) -> f64 {
        self.runs
            .iter()
            .filter_map(|(_, o)| o.as_ref().ok())
            .map(|m| m.wall_s)
            .sum()
    }
}

fn measured(e: &Estimated, wall_s: f64, max_cycles: usize) -> Measured {
    let c = &e.run.cycle_averages;
    let companions_settled = e
        .run
        .numerics
        .companion_runs
        .iter()
        .all(|r| r.cycles_run < max_cycles);
    let unknown = crate::sim::estimate::Observables {
        velocity: f64::INFINITY,
        power: f64::INFINITY,
        efficiency: f64::INFINITY,
    };
    let (err, raw_velocity, raw_err) = match &e.error_estimate {
        Some(est) => (est.total(), est.raw.velocity, est.raw_error.velocity),
        None => (unknown, c.velocity, f64::INFINITY),
    };
    Measured {
        velocity: c.velocity,
        velocity_err: err.velocity,
        raw_velocity,
        raw_velocity_err: raw_err,
        power: c.power,
        power_err: err.power,
        efficiency: c.efficiency,
        efficiency_err: err.efficiency,
        end_angle_deg: e.run.drive.max_angle_deg,
        drive_amplitude: e.run.drive.amplitude,
        beads: e.run.numerics.beads,
        steps_per_cycle: e.run.numerics.steps_per_cycle,
        cycles_run: c.cycles_run,
        converged: c.converged && companions_settled,
        wall_s,
        waveform: e.run.waveform.clone(),
    }
}

/// Runs one spec with its error estimate.
fn execute(spec: &SpecInput) -> Outcome {
    let scene = Scene::from_input(spec).map_err(|e| Failure {
        code: "invalid_field".into(),
        message: e.to_string(),
    })?;
    let started = Instant::now();
    let e = solve(&scene, &|_| true, Parallel::No).map_err(|e| Failure {
        code: e.code().into(),
        message: e.to_string(),
    })?;
    Ok(measured(
        &e,
        started.elapsed().as_secs_f64(),
        scene.cycles(),
    ))
}

/// A rough cost of a spec (beads x steps per cycle), to start the dearest first.
fn cost(spec: &SpecInput) -> f64 {
    let n = |v: Option<usize>| v.map_or(100.0, |n| n as f64);
    n(spec.beads) * n(spec.steps_per_cycle)
}

/// Runs every run of `plan` on the rayon pool, dearest first; `progress`
/// gets a line as each run ends.
pub fn run_all(plan: &Plan, progress: &(dyn Fn(&str) + Sync)) -> Results {
    let mut todo: Vec<(usize, &Job)> = plan.jobs.iter().enumerate().collect();
    todo.sort_by(|a, b| cost(&b.1.spec).total_cmp(&cost(&a.1.spec)));
    let total = todo.len();
    let done = AtomicUsize::new(0);
    let mut outcomes: Vec<(usize, Outcome)> = todo
        .par_iter()
        .with_max_len(1)
        .map(|&(i, j)| {
            let o = execute(&j.spec);
            let k = done.fetch_add(1, Ordering::SeqCst) + 1;
            let what = match &o {
                Ok(m) => format!(
                    "v = {:.4e} +- {:.1e}, eta = {:.3e}{} ({:.1} s)",
                    m.velocity,
                    m.velocity_err,
                    m.efficiency,
                    if m.converged { "" } else { ", NOT CONVERGED" },
                    m.wall_s
                ),
                Err(f) => format!("FAILED {}: {}", f.code, f.message),
            };
            progress(&format!("[{k}/{total}] {}: {what}", j.label));
            (i, o)
        })
        .collect();
    outcomes.sort_unstable_by_key(|&(i, _)| i);
    Results {
        runs: outcomes
            .into_iter()
            .map(|(i, o)| (plan.jobs[i].key.clone(), o))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::model::DriveInput;

    #[test]
    fn an_equal_spec_planned_twice_is_one_run_with_its_first_label() {
        let heave = |h0| SpecInput::new(DriveInput::Heave { amplitude: h0 }, 4.0);
        let mut plan = Plan::default();
        let a = plan.add("a", heave(0.01));
        let b = plan.add("b", heave(0.02));
        let again = plan.add("again", heave(0.01));
        assert_eq!(a, again);
        assert_ne!(a, b);
        assert_eq!(plan.len(), 2);
        assert_eq!(plan.jobs[a.0].label, "a");
    }

    #[test]
    fn an_id_the_results_do_not_hold_reads_as_not_run() {
        let results = Results::default();
        match results.get(RunId(3)) {
            Err(f) => assert_eq!(f.code, "not_run"),
            Ok(_) => panic!("an outcome for a run never made"),
        }
    }
}
