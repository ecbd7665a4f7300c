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

mod companions;
mod richardson;
mod solve;
mod watchdog;

pub use solve::{solve, ADAPTIVE_TIME_BUDGET_S, MAX_ADAPTIVE_STEPS};

use crate::sim::error::SimError;
#[cfg(doc)]
use crate::sim::model::Discretisation;
use crate::sim::model::{Scene, MAX_BEADS};
pub use crate::sim::observe::Observables;
#[cfg(doc)]
use crate::sim::observe::{erratic, STILL_VELOCITY};
use crate::sim::physical::PhysicalReport;
use crate::sim::run::{run_with, Monitor, RunResult};
use companions::{companion_info, run_all, Runs};
use richardson::assess;
use serde::Serialize;

/// Whether companion runs may run in parallel with the main run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parallel {
    /// rayon::join: for a lone job on an idle machine (the CLI).
    Yes,
    /// One after another: inside a pool whose threads are job workers.
    No,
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

/// The error estimate reported beside the cycle averages: the estimated
/// absolute error of each reported value, the parts it is the sum of, and
/// both candidate values (extrapolated and raw) with their own estimates.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ErrorEstimate {
    /// Which values `cycle_averages` reports.
    pub reported: Reported,
    /// Why the raw values are reported although companions ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Total estimated absolute error of the reported values (the sum of
    /// the parts' magnitudes).
    pub velocity: f64,
    pub power: f64,
    pub efficiency: f64,
    /// From the step size: for the extrapolated values what is left after
    /// the correction in dt, for the raw ones the main run's error in dt.
    pub time: Observables,
    /// From the number of beads, likewise; absent when no companion could
    /// be run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub space: Option<Observables>,
    /// The term in both the step and the link length that the two
    /// corrections leave between them; absent without the companion at
    /// half the links and half the steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cross: Option<Observables>,
    /// Change of the cycle averages still to come.
    pub transient: Observables,
    /// A torque given by angle: what is left of the mismatch of the end
    /// angle, through the velocity and power's dependence on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive: Option<Observables>,
    /// A torque given by angle: the estimated error of the end angle the
    /// reported values belong to, against the angle asked for, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angle_deg: Option<f64>,
    /// Main run plus the Richardson corrections in dt and n.
    pub extrapolated: Observables,
    /// Estimated absolute error of the extrapolated values.
    pub extrapolated_error: Observables,
    /// The main run's own values and their estimated error.
    pub raw: Observables,
    pub raw_error: Observables,
    /// Observed orders of convergence of the velocity in n (expected: the
    /// discretisation's order) and in dt (expected 2), when the
    /// differences are above the runs' settling noise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order_beads: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order_steps: Option<f64>,
}

impl ErrorEstimate {
    /// The estimated errors of the reported velocity, power and efficiency.
    pub fn total(&self) -> Observables {
        Observables {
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
    pub physical: Option<PhysicalReport>,
}

impl Estimated {
    /// Adds the dimensional values of the reported cycle averages.
    fn with_physical(mut self, scene: &Scene) -> Self {
        let c = &self.run.cycle_averages;
        let errors = self.error_estimate.as_ref().map(|e| e.total());
        self.physical = scene.physical().map(|p| PhysicalReport {
            velocity_error_um_s: errors.map(|e| p.um_per_s(e.velocity)),
            power_error_pw: errors.map(|e| p.pw(e.power)),
            ..p.report(c.velocity, [c.velocity_x, c.velocity_y], c.power)
        });
        self
    }
}

/// Largest bead count whose space companion (twice the links) fits.
pub const MAX_ESTIMATED_BEADS: usize = (MAX_BEADS - 1) / 2 + 1;

fn package(runs: Runs, estimate: ErrorEstimate) -> Estimated {
    let infos = runs
        .companions()
        .map(|(role, r)| companion_info(role, r))
        .collect();
    let mut main = runs.main.report;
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
    monitor: &Monitor,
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
