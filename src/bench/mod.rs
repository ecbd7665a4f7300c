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

pub mod precision;
pub mod targets;

use crate::provenance::provenance;
use crate::sim::integrate::implicit::Implicit;
use crate::sim::integrate::paper::Paper;
use crate::sim::integrate::{Forcing, Integrator};
use crate::sim::model::{Discretisation, DriveInput, IntegratorKind};
use crate::sim::{run, Scene, SpecInput};
use std::fmt::Write;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn heave_scene(
    beads: usize,
    integrator: IntegratorKind,
    steps: Option<usize>,
    tol: f64,
) -> Result<Scene, String> {
    let spec = SpecInput {
        beads: Some(beads),
        integrator: Some(integrator),
        discretisation: Some(Discretisation::Paper),
        tolerance: Some(tol),
        cycles: Some(200),
        steps_per_cycle: steps,
        ..SpecInput::new(DriveInput::Heave { amplitude: 0.1 }, 4.0)
    };
    Scene::from_input(&spec).map_err(|e| e.to_string())
}

/// Median seconds per step of `steps` steps, over `repeats` fresh starts.
fn per_step(beads: usize, paper: bool, steps: usize, repeats: usize) -> Result<f64, String> {
    let kind = if paper {
        IntegratorKind::Paper
    } else {
        IntegratorKind::Implicit
    };
    let s = heave_scene(beads, kind, None, 1e-4)?;
    let p = crate::sim::run::params_for(&s);
    let forcing = Forcing::Heave {
        h0: 0.1,
        omega: s.omega(),
    };
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let r0 = crate::sim::filament::straight(beads);
        let mut integ: Box<dyn Integrator> = if paper {
            Box::new(Paper::new(p, forcing, r0, None, s.period()).map_err(|e| e.to_string())?)
        } else {
            Box::new(Implicit::new(p, forcing, r0))
        };
        let t0 = Instant::now();
        for _ in 0..steps {
            integ.step().map_err(|e| e.to_string())?;
        }
        times.push(t0.elapsed().as_secs_f64() / steps as f64);
    }
    Ok(median(times))
}

fn cost_table(out: &mut String, quick: bool) -> Result<(), String> {
    let ns: &[usize] = if quick {
        &[20, 40, 80]
    } else {
        &[20, 40, 80, 160, 320, 640]
    };
    writeln!(out, "## Cost per step (median of 5 runs)\n").ok();
    writeln!(
        out,
        "| beads | implicit (us/step) | paper (us/step) | ratio |"
    )
    .ok();
    writeln!(out, "|---:|---:|---:|---:|").ok();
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

fn timed_run(s: &Scene, repeats: usize) -> Result<Timed, String> {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let r = run(s).map_err(|e| e.to_string())?;
        times.push(t0.elapsed().as_secs_f64());
        last = Some(r);
    }
    let r = last.ok_or("no run")?;
    Ok(Timed {
        seconds: median(times),
        velocity: r.cycle_averages.velocity,
        power: r.cycle_averages.power,
        cycles: r.cycle_averages.cycles_run,
        steps_per_cycle: r.numerics.steps_per_cycle,
    })
}

fn converged_table(out: &mut String, beads: usize, paper_repeats: usize) -> Result<(), String> {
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
    writeln!(
        out,
        "| integrator | steps/cycle | cycles | wall time (s, median) | error |"
    )
    .ok();
    writeln!(out, "|---|---:|---:|---:|---:|").ok();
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

/// The whole table, as Markdown.
pub fn table(quick: bool) -> Result<String, String> {
    let mut out = String::new();
    writeln!(
        out,
        "# filament bench{}\n",
        if quick { " --quick" } else { "" }
    )
    .ok();
    writeln!(out, "{}\n", provenance()).ok();
    cost_table(&mut out, quick)?;
    converged_table(&mut out, 40, if quick { 1 } else { 3 })?;
    if !quick {
        converged_table(&mut out, 100, 1)?;
    }
    targets::table(&mut out, quick)?;
    Ok(out)
}
