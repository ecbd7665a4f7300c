//! `filament bench`: the speed table, measured side by side in one run.
//!
//! 1. Cost per step against n for both integrators (median of repeats).
//! 2. Wall time to a converged cycle average (tolerance 1e-4) at Sp 4,
//!    heave h0 = 0.1, for both integrators on the same 40-bead model (and,
//!    in the full run, 100 beads), each with its error against a fine
//!    reference of that model, so the ratio is quoted at equal accuracy.
//! 3. The speed targets (`targets`): whole `filament run` processes on the
//!    scenes they name, and sweeps through a real `filament serve`.
//!
//! Speed is never asserted in tests (machines here are noisy); this table
//! is where it is measured.

pub mod error;
pub mod precision;
pub mod targets;

pub use error::BenchError;

use crate::provenance::provenance;
use crate::sim::integrate::Forcing;
use crate::sim::model::{
    Discretisation, DriveInput, HydrodynamicsInput, HydrodynamicsModel, IntegratorKind,
};
use crate::sim::{run, Scene, SimError, SpecInput};
use std::fmt::Write;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// How a column of a Markdown table is aligned: text left, numbers right.
#[derive(Clone, Copy)]
enum Align {
    Left,
    Right,
}

/// The header row of a Markdown table and its alignment row, from one
/// list of columns (so the two cannot disagree in number).
fn table_head(out: &mut String, columns: &[(&str, Align)]) {
    let names: Vec<&str> = columns.iter().map(|c| c.0).collect();
    let rule: Vec<&str> = columns
        .iter()
        .map(|c| match c.1 {
            Align::Left => "---",
            Align::Right => "---:",
        })
        .collect();
    writeln!(out, "| {} |\n|{}|", names.join(" | "), rule.join("|")).ok();
}

/// A scene of the speed table, with the name its errors carry.
struct Named {
    name: String,
    scene: Scene,
}

impl Named {
    /// The failure of a run of this scene.
    fn failed(&self, source: SimError) -> BenchError {
        BenchError::Run {
            scene: self.name.clone(),
            source,
        }
    }
}

fn heave_scene(
    beads: usize,
    integrator: IntegratorKind,
    steps: Option<usize>,
    tol: f64,
) -> Result<Named, BenchError> {
    let name = format!(
        "heave h0 0.1 at Sp 4, {beads} beads, {} integrator, {} steps/cycle, tolerance {tol:e}",
        integrator.name(),
        steps.map_or("default".to_string(), |s| s.to_string())
    );
    let spec = SpecInput {
        beads: Some(beads),
        integrator: Some(integrator),
        discretisation: Some(Discretisation::Paper),
        tolerance: Some(tol),
        cycles: Some(200),
        steps_per_cycle: steps,
        ..SpecInput::new(DriveInput::Heave { amplitude: 0.1 }, 4.0)
    };
    match Scene::from_input(&spec) {
        Ok(scene) => Ok(Named { name, scene }),
        Err(source) => Err(BenchError::Spec {
            scene: name,
            source,
        }),
    }
}

/// Median seconds per step of `steps` steps, over `repeats` fresh starts.
fn per_step(beads: usize, paper: bool, steps: usize, repeats: usize) -> Result<f64, BenchError> {
    let kind = if paper {
        IntegratorKind::Paper
    } else {
        IntegratorKind::Implicit
    };
    time_steps(&heave_scene(beads, kind, None, 1e-4)?, steps, repeats)
}

/// Median seconds per step of `steps` steps of `named`'s integrator from
/// the straight start, over `repeats` runs.
fn time_steps(named: &Named, steps: usize, repeats: usize) -> Result<f64, BenchError> {
    let s = &named.scene;
    let beads = s.beads();
    let forcing = Forcing::Heave {
        h0: 0.1,
        omega: s.omega(),
    };
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let r0 = crate::sim::filament::straight(beads);
        let mut integ = crate::sim::run::integrator(s, forcing, r0).map_err(|e| named.failed(e))?;
        let t0 = Instant::now();
        for _ in 0..steps {
            integ.step().map_err(|e| named.failed(e))?;
        }
        times.push(t0.elapsed().as_secs_f64() / steps as f64);
    }
    Ok(median(times))
}

fn cost_table(out: &mut String, quick: bool) -> Result<(), BenchError> {
    use Align::Right;
    let ns: &[usize] = if quick {
        &[20, 40, 80]
    } else {
        &[20, 40, 80, 160, 320, 640]
    };
    writeln!(out, "## Cost per step (median of 5 runs)\n").ok();
    table_head(
        out,
        &[
            ("beads", Right),
            ("implicit (us/step)", Right),
            ("paper (us/step)", Right),
            ("ratio", Right),
        ],
    );
    for &n in ns {
        let imp = per_step(n, false, 400, 5)?;
        let pap = per_step(n, true, 4000, 5)?;
        writeln!(
            out,
            "| {n} | {:.2} | {:.2} | {:.1} |",
            imp * 1e6,
            pap * 1e6,
            imp / pap
        )
        .ok();
    }
    Ok(())
}

struct Timed {
    seconds: f64,
    velocity: f64,
    power: f64,
    cycles: usize,
    steps_per_cycle: usize,
}

/// Median wall time of `repeats` runs of `s` (at least one), with the
/// last run's answer.
fn timed_run(s: &Named, repeats: usize) -> Result<Timed, BenchError> {
    let once = || {
        let t0 = Instant::now();
        let r = run(&s.scene).map_err(|e| s.failed(e))?;
        Ok::<_, BenchError>((t0.elapsed().as_secs_f64(), r))
    };
    let (t, mut r) = once()?;
    let mut times = vec![t];
    for _ in 1..repeats {
        let (t, again) = once()?;
        times.push(t);
        r = again;
    }
    Ok(Timed {
        seconds: median(times),
        velocity: r.cycle_averages.velocity,
        power: r.cycle_averages.power,
        cycles: r.cycle_averages.cycles_run,
        steps_per_cycle: r.numerics.steps_per_cycle,
    })
}

fn converged_table(out: &mut String, beads: usize, paper_repeats: usize) -> Result<(), BenchError> {
    use Align::{Left, Right};
    let reference = timed_run(
        &heave_scene(beads, IntegratorKind::Implicit, Some(6400), 1e-9)?,
        1,
    )?;
    let err = |t: &Timed| {
        (t.velocity / reference.velocity - 1.0)
            .abs()
            .max((t.power / reference.power - 1.0).abs())
    };
    writeln!(
        out,
        "\n## Time to a converged cycle average: Sp 4, heave h0 = 0.1, {beads} beads, tolerance 1e-4\n"
    )
    .ok();
    writeln!(out, "Error: largest relative error of velocity and power against the same {beads}-bead model at 6400 steps/cycle, tolerance 1e-9.\n").ok();
    table_head(
        out,
        &[
            ("integrator", Left),
            ("steps/cycle", Right),
            ("cycles", Right),
            ("wall time (s, median)", Right),
            ("error", Right),
        ],
    );
    let mut implicit_at = Vec::new();
    for steps in [200, 300, 400, 800, 1600] {
        let t = timed_run(
            &heave_scene(beads, IntegratorKind::Implicit, Some(steps), 1e-4)?,
            7,
        )?;
        writeln!(
            out,
            "| implicit | {} | {} | {:.4} | {:.1e} |",
            t.steps_per_cycle,
            t.cycles,
            t.seconds,
            err(&t)
        )
        .ok();
        implicit_at.push(t);
    }
    let paper = timed_run(
        &heave_scene(beads, IntegratorKind::Paper, None, 1e-4)?,
        paper_repeats,
    )?;
    writeln!(
        out,
        "| paper | {} | {} | {:.3} | {:.1e} |",
        paper.steps_per_cycle,
        paper.cycles,
        paper.seconds,
        err(&paper)
    )
    .ok();
    // Equal accuracy: the cheapest implicit run at least as accurate as the paper's.
    let matched = implicit_at
        .iter()
        .find(|t| err(t) <= err(&paper))
        .unwrap_or(&implicit_at[implicit_at.len() - 1]);
    writeln!(
        out,
        "\nPaper / implicit wall time at equal or better accuracy (implicit at {} steps/cycle): {:.0}x",
        matched.steps_per_cycle,
        paper.seconds / matched.seconds
    )
    .ok();
    Ok(())
}

/// The RPY scene of the cost table: heave h0 0.1 at Sp 4, radius 0.03,
/// `beads` beads.
fn rpy_scene(beads: usize) -> Result<Named, BenchError> {
    let name = format!("RPY heave h0 0.1 at Sp 4, radius 0.03, {beads} beads");
    let spec = SpecInput {
        beads: Some(beads),
        hydrodynamics: Some(HydrodynamicsInput {
            model: HydrodynamicsModel::Rpy,
            radius: Some(0.03),
        }),
        ..SpecInput::new(DriveInput::Heave { amplitude: 0.1 }, 4.0)
    };
    Scene::from_input(&spec)
        .map(|scene| Named {
            name: name.clone(),
            scene,
        })
        .map_err(|source| BenchError::Spec {
            scene: name,
            source,
        })
}

/// What the dense RPY step costs beside the banded local one, at the
/// same beads and default steps (docs/numerics.md, "Hydrodynamics").
fn rpy_cost_table(out: &mut String, quick: bool) -> Result<(), BenchError> {
    use Align::Right;
    let ns: &[usize] = if quick {
        &[20, 40, 80]
    } else {
        &[20, 40, 80, 160]
    };
    writeln!(
        out,
        "\n## Cost per step with hydrodynamic interactions (RPY, radius 0.03; median of 5 runs of 400 steps)\n"
    )
    .ok();
    table_head(
        out,
        &[
            ("beads", Right),
            ("RPY (us/step)", Right),
            ("local implicit (us/step)", Right),
            ("ratio", Right),
        ],
    );
    for &n in ns {
        let rpy = time_steps(&rpy_scene(n)?, 400, 5)?;
        let local = per_step(n, false, 400, 5)?;
        writeln!(
            out,
            "| {n} | {:.1} | {:.2} | {:.0} |",
            rpy * 1e6,
            local * 1e6,
            rpy / local
        )
        .ok();
    }
    Ok(())
}

/// The whole table, as Markdown.
pub fn table(quick: bool) -> Result<String, BenchError> {
    let mut out = String::new();
    writeln!(
        out,
        "# filament bench{}\n",
        if quick { " --quick" } else { "" }
    )
    .ok();
    writeln!(out, "{}\n", provenance()).ok();
    cost_table(&mut out, quick)?;
    rpy_cost_table(&mut out, quick)?;
    converged_table(&mut out, 40, if quick { 1 } else { 3 })?;
    if !quick {
        converged_table(&mut out, 100, 1)?;
    }
    targets::table(&mut out, quick)?;
    Ok(out)
}
