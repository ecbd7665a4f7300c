//! The ten experiments of the paper, one file each, in the order of the
//! index: what each runs ([`Experiment::plan`]) and what it reports
//! ([`Experiment::report`]: CSV, SVG, table rows). Numbers follow the
//! paper's sections "Results for small deviations" and "Large Angular
//! Deviations".
//!
//! Shared by all of them: `scenes` (the paper's constants and the typed
//! spec builders that plans and reports both call, so that a report finds
//! its runs by rebuilding the same `SpecInput`) and `analysis` (peaks,
//! slopes, the first harmonic, run status), which has its own unit tests.
//!
//! To add an experiment: a file here with a unit struct implementing
//! [`Experiment`], and its place in [`all`].

/// The unit struct of one experiment and its [`Experiment`] impl, from
/// the file's plan and report functions: `experiment!(Name, plan, report)`.
macro_rules! experiment {
    ($name:ident, $plan:expr, $report:path) => {
        /// The experiment of this file (see the module docs).
        pub(super) struct $name;

        impl Experiment for $name {
            fn plan(&self, mode: Mode) -> Vec<Job> {
                ($plan)(mode)
            }

            fn report(&self, ctx: &Ctx) -> Result<Section, String> {
                $report(ctx)
            }
        }
    };
}

mod actin;
mod amplitude;
mod analysis;
mod beyond;
mod drag;
mod large;
mod largewave;
mod scenes;
mod torque;
mod velocity;
mod waveforms;
mod y;

use super::runner::{Job, Measured, Outcome};
use super::{g, g2, pct, pm, Ctx, Mode, Row, Section, Verdict};
use crate::plot::{Axis, Curve, Figure, Style};
use crate::sim::estimate::MAX_ESTIMATED_BEADS;
use crate::sim::model::{default_beads, default_steps_per_cycle};
use crate::sim::model::{Discretisation, DriveInput, OutputsRequest, Start, WaveformRequest};
use crate::sim::observe::Waveform;
use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind, LinearShape};
use crate::sim::SpecInput;
use nalgebra::Complex;
use serde::Serialize;
use std::f64::consts::{PI, SQRT_2};
// What the files share, seen by each through `use super::*`: the scenes,
// the analysis, and what some reports take from others (experiment 3
// reads the runs on experiment 2's Sp grid, 7 draws its snapshots as 1
// does, 10 reuses the Sp grid of 5).
use analysis::*;
use large::*;
use scenes::*;
use velocity::*;
use waveforms::*;

/// One experiment of the paper: the scenes it needs and how it reports them.
pub trait Experiment: Sync {
    /// The scenes to run; a spec planned by several experiments runs once.
    fn plan(&self, mode: Mode) -> Vec<Job>;
    /// Its section of `index.md` from the runs' outcomes (`ctx.results`),
    /// writing its CSV and SVG files into `ctx.out`.
    fn report(&self, ctx: &Ctx) -> Result<Section, String>;
}

/// The experiments in the order of the index.
pub fn all() -> Vec<Box<dyn Experiment>> {
    vec![
        Box::new(waveforms::Waveforms),
        Box::new(velocity::Velocity),
        Box::new(y::YOfSp),
        Box::new(drag::Drag),
        Box::new(large::Large),
        Box::new(amplitude::Amplitude),
        Box::new(largewave::LargeWave),
        Box::new(torque::Torque),
        Box::new(beyond::Beyond),
        Box::new(actin::ActinExample),
    ]
}
