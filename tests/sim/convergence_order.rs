//! Convergence in resolution. In time, the implicit integrator's cycle
//! averages converge at second order (halving dt cuts the error about 4x).
//! In space, the paper's bead model (equal drag xi L / n on every bead)
//! converges at first order in 1/n towards the linear theory's continuum
//! limit, and the trapezoid model (end beads with half the drag, A = k / dl)
//! at second order, to the same limit; Richardson extrapolation from n and
//! 2n removes the leading term of either.

use crate::common::{heave_theory, rel, run_ok};
use filament::sim::run::CycleAverages;
use serde_json::json;

fn averages_of(model: &str, beads: usize, steps: usize) -> CycleAverages {
    run_ok(json!({
        "drive": {"kind": "heave", "amplitude": 0.01}, "sp": 4.0, "beads": beads,
        "discretisation": model, "error_estimate": false,
        "steps_per_cycle": steps, "tolerance": 1e-9, "start": "linear", "cycles": 60
    }))
    .cycle_averages
}

fn averages(beads: usize, steps: usize) -> CycleAverages {
    averages_of("paper", beads, steps)
}

/// Observed order from three resolutions refined by 2.
fn order(a: f64, b: f64, c: f64) -> f64 {
    ((a - b) / (b - c)).log2()
}

#[test]
fn cycle_averages_converge_at_second_order_in_dt() {
    let runs: Vec<_> = [100, 200, 400, 800]
        .iter()
        .map(|&s| averages(40, s))
        .collect();
    for (name, q) in [
        (
            "velocity",
            runs.iter().map(|c| c.velocity).collect::<Vec<_>>(),
        ),
        ("power", runs.iter().map(|c| c.power).collect()),
        ("efficiency", runs.iter().map(|c| c.efficiency).collect()),
    ] {
        let p = order(q[1], q[2], q[3]);
        eprintln!(
            "{name}: steps 200/400/800 -> order {p:.3} (100/200/400: {:.3})",
            order(q[0], q[1], q[2])
        );
        assert!(
            (1.7..2.3).contains(&p),
            "{name}: order in dt {p:.3}, expected about 2"
        );
    }
}

#[test]
fn cycle_averages_converge_at_first_order_in_beads() {
    let runs: Vec<_> = [80, 160, 320].iter().map(|&n| averages(n, 200)).collect();
    for (name, q) in [
        (
            "velocity",
            runs.iter().map(|c| c.velocity).collect::<Vec<_>>(),
        ),
        ("power", runs.iter().map(|c| c.power).collect()),
        ("efficiency", runs.iter().map(|c| c.efficiency).collect()),
    ] {
        let p = order(q[0], q[1], q[2]);
        eprintln!("{name}: beads 80/160/320 -> order {p:.3}");
        assert!(
            (0.8..1.3).contains(&p),
            "{name}: order in n {p:.3}, expected about 1"
        );
    }
    let th = heave_theory(4.0, 0.01, 1.5).velocity;
    let (v160, v320) = (runs[1].velocity, runs[2].velocity);
    let extrapolated = 2.0 * v320 - v160;
    let (e_raw, e_ext) = ((v320 / th - 1.0).abs(), (extrapolated / th - 1.0).abs());
    eprintln!("velocity error: n = 320 {e_raw:.2e}, Richardson (160, 320) {e_ext:.2e}");
    assert!(
        e_ext < 0.5 * e_raw && e_ext < 2e-3,
        "extrapolation error {e_ext:.2e} vs raw {e_raw:.2e}"
    );
}

#[test]
fn trapezoid_model_converges_at_second_order_in_beads_to_the_same_continuum() {
    let runs: Vec<_> = [20, 40, 80]
        .iter()
        .map(|&n| averages_of("trapezoid", n, 400))
        .collect();
    for (name, q) in [
        (
            "velocity",
            runs.iter().map(|c| c.velocity).collect::<Vec<_>>(),
        ),
        ("power", runs.iter().map(|c| c.power).collect()),
    ] {
        let p = order(q[0], q[1], q[2]);
        eprintln!("trapezoid {name}: beads 20/40/80 -> order {p:.3}");
        assert!(
            (1.7..2.6).contains(&p),
            "{name}: order in n {p:.3}, expected about 2"
        );
    }
    let th = heave_theory(4.0, 0.01, 1.5).velocity;
    let (v40, v80) = (runs[1].velocity, runs[2].velocity);
    let trapezoid = v80 + (v80 - v40) / 3.0;
    let paper: Vec<_> = [160, 320]
        .iter()
        .map(|&n| averages(n, 400).velocity)
        .collect();
    let paper = 2.0 * paper[1] - paper[0];
    let (e80, e_t, e_p) = (rel(v80, th), rel(trapezoid, th), rel(paper, th));
    eprintln!(
        "velocity vs theory: trapezoid n = 80 {e80:.2e}, Richardson (40, 80) {e_t:.2e}; paper Richardson (160, 320) {e_p:.2e}"
    );
    assert!(
        e80.abs() < 2e-3 && e_t.abs() < 1e-3 && e_p.abs() < 2e-3,
        "continuum limits differ: trapezoid {e_t:.2e}, paper {e_p:.2e}"
    );
    assert!(
        rel(trapezoid, paper).abs() < 2e-3,
        "the two models extrapolate to different limits: {trapezoid} vs {paper}"
    );
}
