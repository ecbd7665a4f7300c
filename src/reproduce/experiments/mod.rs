//! The ten experiments of the paper and one past it (hydrodynamic
//! interactions), one file each, in the order of the index: what each runs ([`Experiment::plan`]) and what it reports
//! ([`Report::report`]: CSV, SVG, table rows). Numbers follow the
//! paper's sections "Results for small deviations" and "Large Angular
//! Deviations".
//!
//! A plan asks the shared [`Plan`] for its runs and gets a [`RunId`] for
//! each (an equal spec asked for by two experiments is one run, one id);
//! it keeps the ids in a struct of its own (its "runs"), which is its
//! report: the report reads outcomes by those ids, so it reads exactly
//! what its plan asked for.
//!
//! Shared by all of them: `scenes` (the paper's constants, the typed spec
//! builders and [`Series`], runs along one axis), `analysis` (peaks,
//! slopes, the first harmonic, run status), which has its own unit tests,
//! and `plots` (the linear theory on a dense grid, drawn under the runs).
//!
//! To add an experiment: a file here (and its `mod` line) with a runs
//! struct, a plan function that fills it, a report function that reads
//! it, `experiment!` to tie them to a unit struct, and its place in
//! [`all`]; CONTRIBUTING.md lists the docs and tests that name it.

/// The unit struct of one experiment, its [`Experiment`] impl and its
/// runs struct's [`Report`] impl, from the file's plan and report
/// functions: `experiment!(Name, plan, Runs, report)`, where
/// `plan(mode, &mut Plan) -> Runs` and `report(&Runs, &Ctx)`.
macro_rules! experiment {
    ($name:ident, $plan:expr, $runs:ty, $report:path) => {
        /// The experiment of this file (see the module docs).
        pub(super) struct $name;

        impl Experiment for $name {
            fn plan(&self, mode: Mode, runs: &mut Plan) -> Box<dyn Report> {
                Box::new(($plan)(mode, runs))
            }
        }

        impl Report for $runs {
            fn report(&self, ctx: &Ctx) -> Result<Section, ReproduceError> {
                $report(self, ctx)
            }
        }
    };
}

mod actin;
mod amplitude;
mod analysis;
mod beyond;
mod drag;
mod hydro;
mod large;
mod largewave;
mod plots;
mod scenes;
mod torque;
mod velocity;
mod waveforms;
mod y;

use super::runner::{Measured, Outcome, Plan, Results, RunId};
use super::{g, g2, pct, pm, Ctx, Mode, ReproduceError, Row, Section, Verdict};
use crate::plot::{Axis, Curve, Figure, Style};
use crate::sim::estimate::MAX_ESTIMATED_BEADS;
use crate::sim::model::{default_beads, default_steps_per_cycle};
use crate::sim::model::{Discretisation, DriveInput, OutputsRequest, Start, WaveformRequest};
use crate::sim::observe::Waveform;
use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind, LinearShape};
use crate::sim::theory::{TheoryError, TheoryResult};
use crate::sim::SpecInput;
use nalgebra::Complex;
use serde::Serialize;
use std::f64::consts::{PI, SQRT_2};
// What the files share, seen by each through `use super::*`: the scenes,
// the analysis, the plots, and what some plans and reports take from others
// (experiment 3 plans experiment 2's Sp grid again, 7 draws its snapshots
// as 1 does, 10 plans experiment 5's h0 = 0.25 series again).
use analysis::*;
use large::*;
use plots::*;
use scenes::*;
use velocity::*;
use waveforms::*;

/// One experiment of the paper: the scenes it needs, and its report.
pub trait Experiment: Sync {
    /// Adds its scenes to `runs` (a spec planned by several experiments
    /// runs once) and returns its report, holding their [`RunId`]s.
    fn plan(&self, mode: Mode, runs: &mut Plan) -> Box<dyn Report>;
}

/// What an experiment's plan returns: the ids of its runs, and how to
/// report them.
pub trait Report {
    /// Its section of `index.md` from its runs' outcomes
    /// (`ctx.results.get(id)`), writing its CSV and SVG files into `ctx.out`.
    fn report(&self, ctx: &Ctx) -> Result<Section, ReproduceError>;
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
        Box::new(hydro::Hydro),
    ]
}
