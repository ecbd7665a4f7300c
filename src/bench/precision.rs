//! `filament bench precision`: error against run time for both integrators
//! and both discretisations.
//!
//! For each scene (Sp 4 heave h0 = 0.1 and 0.01, Sp 16 heave h0 = 0.1) and
//! each method (the implicit integrator on the trapezoid model and on the
//! paper's, the paper's integrator on the paper's), a ladder of resolutions
//! is run with its error estimate; the true error of the velocity is taken
//! against a reference: the extrapolated velocity of an implicit trapezoid
//! run far finer than the ladder. Each
//! run is timed on one thread (companions after the main run), so times
//! compare like with like. Output: a Markdown table, a CSV and one SVG per
//! scene (log error against log run time, a line per integrator, and a line
//! for the implicit integrator's extrapolated values against the time of
//! the main run plus its companions).

use super::BenchError;
use crate::plot::{loglog, Series};
use crate::sim::estimate::{estimate_at, ErrorEstimate, Estimated, Parallel};
use crate::sim::model::{
    Discretisation, DriveInput, HydrodynamicsInput, HydrodynamicsModel, IntegratorKind, Start,
};
use crate::sim::{Scene, SpecInput};
use serde::Serialize;
use std::fmt::Write;
use std::path::Path;

struct Scenario {
    name: &'static str,
    file: &'static str,
    sp: f64,
    h0: f64,
}

const SCENARIOS: [Scenario; 3] = [
    Scenario {
        name: "Sp 4, heave h0 = 0.1",
        file: "precision_sp4_h0.1",
        sp: 4.0,
        h0: 0.1,
    },
    Scenario {
        name: "Sp 4, heave h0 = 0.01",
        file: "precision_sp4_h0.01",
        sp: 4.0,
        h0: 0.01,
    },
    Scenario {
        name: "Sp 16, heave h0 = 0.1",
        file: "precision_sp16_h0.1",
        sp: 16.0,
        h0: 0.1,
    },
];

/// An integrator on a discretisation and a drag law (local, or RPY of
/// `radius`), as the study names it.
#[derive(Clone, Copy, PartialEq)]
struct Method {
    label: &'static str,
    integrator: IntegratorKind,
    discretisation: Discretisation,
    radius: Option<f64>,
}

const TRAPEZOID: Method = Method {
    label: "implicit, trapezoid",
    integrator: IntegratorKind::Implicit,
    discretisation: Discretisation::Trapezoid,
    radius: None,
};
const IMPLICIT_PAPER: Method = Method {
    label: "implicit, paper's model",
    integrator: IntegratorKind::Implicit,
    discretisation: Discretisation::Paper,
    radius: None,
};
const PAPER: Method = Method {
    label: "paper's integrator",
    integrator: IntegratorKind::Paper,
    discretisation: Discretisation::Paper,
    radius: None,
};
/// Hydrodynamic interactions (RPY, radius 0.03) with the implicit
/// integrator, against its own converged value: the first scene only.
const RPY: Method = Method {
    label: "implicit, RPY a = 0.03",
    integrator: IntegratorKind::Implicit,
    discretisation: Discretisation::Trapezoid,
    radius: Some(0.03),
};

/// One measured point of the study.
struct Row {
    method: Method,
    beads: usize,
    steps: usize,
    run_time: f64,
    total_time: f64,
    velocity: f64,
    true_error: f64,
    estimated: f64,
    extrapolated: f64,
    extrapolated_true: f64,
    extrapolated_estimated: f64,
}

/// One line of precision.csv; the columns are the fields, in order. The
/// csv writer quotes the scenario's name, which has a comma.
#[derive(Serialize)]
struct CsvRow {
    scenario: &'static str,
    integrator: &'static str,
    discretisation: &'static str,
    /// The drag law: `local` or `rpy` (radius 0.03).
    model: &'static str,
    beads: usize,
    steps_per_cycle: usize,
    run_time_s: f64,
    total_time_s: f64,
    velocity: f64,
    reference_velocity: f64,
    true_error: f64,
    estimated_error: f64,
    extrapolated_velocity: f64,
    extrapolated_true_error: f64,
    extrapolated_estimated_error: f64,
    /// Estimated over true error (1 or more: the estimate bounds the error).
    estimated_over_true: f64,
    extrapolated_estimated_over_true: f64,
}

/// The bytes of precision.csv: a header, then the rows.
fn csv_file(rows: &[CsvRow]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// One rung of the study, run with its error estimate on one thread: the
/// run, and its estimate taken out of it (the study compares the
/// estimate, so a run without one is an error).
fn measure(
    sc: &Scenario,
    m: Method,
    beads: usize,
    steps: Option<usize>,
) -> Result<(Estimated, ErrorEstimate), BenchError> {
    let name = format!(
        "{}, {}, {beads} beads, {} steps/cycle",
        sc.name,
        m.label,
        steps.map_or("default".to_string(), |s| s.to_string())
    );
    let spec = SpecInput {
        beads: Some(beads),
        integrator: Some(m.integrator),
        discretisation: Some(m.discretisation),
        tolerance: Some(1e-6),
        cycles: Some(3000),
        start: Some(Start::Linear),
        steps_per_cycle: steps,
        hydrodynamics: m.radius.map(|a| HydrodynamicsInput {
            model: HydrodynamicsModel::Rpy,
            radius: Some(a),
        }),
        ..SpecInput::new(DriveInput::Heave { amplitude: sc.h0 }, sc.sp)
    };
    let scene = Scene::from_input(&spec).map_err(|source| BenchError::Spec {
        scene: name.clone(),
        source,
    })?;
    let mut e = estimate_at(&scene, &|_| true, Parallel::No).map_err(|source| BenchError::Run {
        scene: name.clone(),
        source,
    })?;
    match e.error_estimate.take() {
        Some(est) => Ok((e, est)),
        None => Err(BenchError::NoEstimate { scene: name }),
    }
}

fn row(method: Method, (e, est): &(Estimated, ErrorEstimate), reference: f64) -> Row {
    let v = est.raw.velocity;
    let companions: f64 = e
        .run
        .numerics
        .companion_runs
        .iter()
        .map(|c| c.run_time_s)
        .sum();
    let rel = |a: f64| (a / reference - 1.0).abs();
    Row {
        method,
        beads: e.run.numerics.beads,
        steps: e.run.numerics.steps_per_cycle,
        run_time: e.run.numerics.run_time_s,
        total_time: e.run.numerics.run_time_s + companions,
        velocity: v,
        true_error: rel(v),
        estimated: est.raw_error.velocity / v.abs(),
        extrapolated: est.extrapolated.velocity,
        extrapolated_true: rel(est.extrapolated.velocity),
        extrapolated_estimated: est.extrapolated_error.velocity / est.extrapolated.velocity.abs(),
    }
}

/// The resolutions of one scene's study.
struct Ladders {
    /// (beads, steps per cycle) of the implicit runs.
    implicit: Vec<(usize, usize)>,
    /// Beads of the paper's runs (at its default step).
    paper: Vec<usize>,
    /// (beads, steps per cycle) of the reference.
    reference: (usize, usize),
}

fn ladders(sc: &Scenario, quick: bool) -> Ladders {
    let scale = if sc.sp > 8.0 { 2 } else { 1 };
    let implicit: Vec<(usize, usize)> = [(20, 50), (40, 100), (80, 200), (160, 400), (320, 800)]
        .iter()
        .take(if quick { 3 } else { 5 })
        .map(|&(b, s)| ((b - 1) * scale + 1, s))
        .collect();
    let paper = if quick {
        vec![10, 20]
    } else {
        vec![10, 20, 40]
    };
    let reference = if quick {
        (321 * scale, 800)
    } else {
        (641 * scale, 1600)
    };
    Ladders {
        implicit,
        paper,
        reference,
    }
}

/// The RPY rows of the first scene, each against the RPY model's own
/// reference (a finer RPY run's extrapolated velocity), and that
/// reference. Its ladder starts where the beads are a radius apart.
fn rpy_study(
    sc: &Scenario,
    quick: bool,
    progress: &dyn Fn(&str),
) -> Result<(f64, Vec<Row>), BenchError> {
    let (ladder, (rb, rs)): (&[(usize, usize)], _) = if quick {
        (&[(21, 50), (41, 100)], (81, 400))
    } else {
        (&[(21, 50), (41, 100), (81, 200), (161, 400)], (161, 800))
    };
    progress(&format!(
        "{}: RPY reference, {rb} beads, {rs} steps/cycle",
        sc.name
    ));
    let (_, r) = measure(sc, RPY, rb, Some(rs))?;
    let reference = r.extrapolated.velocity;
    let mut rows = Vec::new();
    for &(b, s) in ladder {
        progress(&format!(
            "{}: {} {b} beads, {s} steps/cycle",
            sc.name, RPY.label
        ));
        rows.push(row(RPY, &measure(sc, RPY, b, Some(s))?, reference));
    }
    Ok((reference, rows))
}

fn study(
    sc: &Scenario,
    quick: bool,
    progress: &dyn Fn(&str),
) -> Result<(f64, Vec<Row>), BenchError> {
    let Ladders {
        implicit,
        paper,
        reference: (rb, rs),
    } = ladders(sc, quick);
    progress(&format!(
        "{}: reference, implicit {rb} beads, {rs} steps/cycle",
        sc.name
    ));
    let beads = rb.min(crate::sim::estimate::MAX_ESTIMATED_BEADS);
    let (_, r) = measure(sc, TRAPEZOID, beads, Some(rs))?;
    let reference = r.extrapolated.velocity;
    let mut rows = Vec::new();
    for m in [TRAPEZOID, IMPLICIT_PAPER] {
        for &(b, s) in &implicit {
            progress(&format!(
                "{}: {} {b} beads, {s} steps/cycle",
                sc.name, m.label
            ));
            rows.push(row(m, &measure(sc, m, b, Some(s))?, reference));
        }
    }
    for b in paper {
        progress(&format!("{}: {} {b} beads", sc.name, PAPER.label));
        rows.push(row(PAPER, &measure(sc, PAPER, b, None)?, reference));
    }
    Ok((reference, rows))
}

fn plot(sc: &Scenario, rows: &[Row]) -> String {
    let pick = |m: Method, f: fn(&Row) -> (f64, f64)| -> Vec<(f64, f64)> {
        rows.iter().filter(|r| r.method == m).map(f).collect()
    };
    // A method's raw values against its main run's time, and its
    // extrapolated ones against the time with its companions.
    let raw = |m: Method, color| Series {
        name: m.label.into(),
        color,
        points: pick(m, |r| (r.run_time, r.true_error)),
    };
    let extrapolated = |m: Method, color| Series {
        name: format!("{}, extrapolated", m.label),
        color,
        points: pick(m, |r| (r.total_time, r.extrapolated_true)),
    };
    loglog(
        &format!("Error against run time: {}", sc.name),
        "run time (s, one thread)",
        "relative error of the velocity",
        &[
            raw(TRAPEZOID, "#1f77b4"),
            extrapolated(TRAPEZOID, "#2ca02c"),
            raw(IMPLICIT_PAPER, "#9467bd"),
            extrapolated(IMPLICIT_PAPER, "#8c564b"),
            raw(PAPER, "#d62728"),
            raw(RPY, "#ff7f0e"),
            extrapolated(RPY, "#e377c2"),
        ],
    )
}

/// Runs the study, writes CSV and SVGs into `out`, returns the Markdown table.
pub fn run(out: &Path, quick: bool, progress: &dyn Fn(&str)) -> Result<String, BenchError> {
    std::fs::create_dir_all(out).map_err(|source| BenchError::Out {
        path: out.to_path_buf(),
        source,
    })?;
    let mut csv = Vec::new();
    let mut md = String::new();
    for (k, sc) in SCENARIOS.iter().enumerate() {
        let (reference, mut rows) = study(sc, quick, progress)?;
        let rpy_reference = if k == 0 {
            let (r, more) = rpy_study(sc, quick, progress)?;
            rows.extend(more);
            Some(r)
        } else {
            None
        };
        let rpy_note = rpy_reference.map_or(String::new(), |r| {
            format!("; RPY a = 0.03, its own reference {r:.7e}")
        });
        let _ = writeln!(
            md,
            "\n### {} (reference velocity {reference:.7e} lengths/cycle{rpy_note})\n",
            sc.name
        );
        let _ = writeln!(md, "| method | beads | steps/cycle | run time (s) | true error | estimated | estimated / true | with companions (s) | extrapolated: true error | estimated | estimated / true |");
        let _ = writeln!(
            md,
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        for r in &rows {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.4} | {:.2e} | {:.2e} | {:.2} | {:.4} | {:.2e} | {:.2e} | {:.2} |",
                r.method.label,
                r.beads,
                r.steps,
                r.run_time,
                r.true_error,
                r.estimated,
                r.estimated / r.true_error,
                r.total_time,
                r.extrapolated_true,
                r.extrapolated_estimated,
                r.extrapolated_estimated / r.extrapolated_true
            );
            csv.push(CsvRow {
                scenario: sc.name,
                integrator: r.method.integrator.name(),
                discretisation: r.method.discretisation.name(),
                model: if r.method.radius.is_some() {
                    "rpy"
                } else {
                    "local"
                },
                beads: r.beads,
                steps_per_cycle: r.steps,
                run_time_s: r.run_time,
                total_time_s: r.total_time,
                velocity: r.velocity,
                reference_velocity: match (r.method.radius, rpy_reference) {
                    (Some(_), Some(own)) => own,
                    _ => reference,
                },
                true_error: r.true_error,
                estimated_error: r.estimated,
                extrapolated_velocity: r.extrapolated,
                extrapolated_true_error: r.extrapolated_true,
                extrapolated_estimated_error: r.extrapolated_estimated,
                estimated_over_true: r.estimated / r.true_error,
                extrapolated_estimated_over_true: r.extrapolated_estimated / r.extrapolated_true,
            });
        }
        let svg = out.join(format!("{}.svg", sc.file));
        write(&svg, plot(sc, &rows))?;
        let _ = writeln!(md, "\n![{}]({})", sc.name, svg.display());
    }
    let path = out.join("precision.csv");
    let bytes = csv_file(&csv).map_err(|source| BenchError::Csv {
        path: path.clone(),
        source,
    })?;
    write(&path, bytes)?;
    Ok(md)
}

fn write(path: &Path, text: impl AsRef<[u8]>) -> Result<(), BenchError> {
    std::fs::write(path, text).map_err(|source| BenchError::Write {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scenario_name_with_a_comma_stays_one_csv_column() {
        let row = CsvRow {
            scenario: "Sp 4, heave h0 = 0.1",
            integrator: "implicit",
            discretisation: "trapezoid",
            model: "local",
            beads: 20,
            steps_per_cycle: 50,
            run_time_s: 1e-3,
            total_time_s: 6e-3,
            velocity: -6.4e-3,
            reference_velocity: -6.39e-3,
            true_error: 8.6e-3,
            estimated_error: 3.2e-2,
            extrapolated_velocity: -6.391e-3,
            extrapolated_true_error: 6.3e-4,
            extrapolated_estimated_error: 4.1e-3,
            estimated_over_true: 3.7,
            extrapolated_estimated_over_true: 6.5,
        };
        let bytes = csv_file(&[row]).unwrap();
        let mut r = csv::Reader::from_reader(bytes.as_slice());
        let header = r.headers().unwrap().clone();
        let records: Vec<_> = r.records().map(|x| x.unwrap()).collect();
        assert_eq!(header.len(), 17);
        assert_eq!(records.len(), 1);
        assert_eq!(records[0].len(), header.len());
        assert_eq!(&records[0][0], "Sp 4, heave h0 = 0.1");
        assert_eq!(&header[14], "extrapolated_estimated_error");
        assert_eq!(&header[16], "extrapolated_estimated_over_true");
    }
}
