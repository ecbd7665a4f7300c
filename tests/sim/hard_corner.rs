//! The hard corner of the paper's experiments, heave h0 0.5 L at Sp 30:
//! the tolerance-driven solver's answer is within its tolerance of a far
//! finer run, and within its own error estimate plus the finer run's.
//! Its coarse iterations are erratic (a step too long for the stroke:
//! `observe::erratic`), which the solver must leave for a finer step
//! rather than trust or run to the cycle limit.

use crate::common::scene;
use filament::sim::estimate::{solve, Parallel};
use serde_json::json;

#[test]
fn the_hard_corner_agrees_with_a_far_finer_run() {
    let tol = 1e-2;
    let drive = json!({"kind": "heave", "amplitude": 0.5});
    let spec = json!({"drive": drive, "sp": 30.0, "tolerance": tol});
    let e = solve(&scene(spec), &|_| true, Parallel::Yes).expect("the solver's run");
    let res = e
        .resolution
        .clone()
        .expect("resolution chosen by the solver");
    assert!(res.met, "{res:?}");
    // Twice the links and twice the steps of the chosen resolution, with
    // its own companions (up to four times each) for its error.
    let fine = json!({"drive": drive, "sp": 30.0, "beads": 2 * (res.beads - 1) + 1,
        "steps_per_cycle": 2 * res.steps_per_cycle, "tolerance": 1e-4});
    let f = solve(&scene(fine), &|_| true, Parallel::Yes).expect("the finer run");
    let (v, v_fine) = (e.run.cycle_averages.velocity, f.run.cycle_averages.velocity);
    let est = |e: &filament::sim::Estimated| {
        e.error_estimate
            .as_ref()
            .expect("an error estimate")
            .velocity
    };
    let diff = (v - v_fine).abs();
    eprintln!(
        "hard corner: {v:.6e} at {} beads, {} steps ({} iterations) ± {:.1e}; finer {v_fine:.6e} ± {:.1e}; relative difference {:.1e}",
        res.beads,
        res.steps_per_cycle,
        res.iterations,
        est(&e),
        est(&f),
        diff / v_fine.abs()
    );
    assert!(diff <= tol * v_fine.abs(), "within the tolerance");
    assert!(diff <= est(&e) + est(&f), "within the two estimates");
    assert!(
        res.steps_per_cycle >= 400,
        "past the erratic steps (settles at 400): {res:?}"
    );
}

/// A step that suits the main run can leave the half-steps companion too
/// long for the stroke: at 400 steps per cycle the main run settles in 8
/// cycles, while 200 are erratic. That companion is stopped and left out
/// (the estimate is then the more cautious one of two step counts), not run
/// to the cycle limit (it ran 400 cycles, 14 s, before).
#[test]
fn an_erratic_half_steps_companion_is_left_out() {
    let spec = json!({"drive": {"kind": "heave", "amplitude": 0.5}, "sp": 30.0,
        "beads": 91, "steps_per_cycle": 400, "tolerance": 1e-3});
    let e = solve(&scene(spec), &|_| true, Parallel::Yes).expect("the run");
    let roles: Vec<_> = e
        .run
        .numerics
        .companion_runs
        .iter()
        .map(|c| (c.role.name(), c.cycles_run))
        .collect();
    assert!(
        roles.iter().all(|(role, _)| *role != "time_coarse"),
        "{roles:?}"
    );
    assert!(roles.iter().all(|(_, cycles)| *cycles < 40), "{roles:?}");
    let est = e.error_estimate.expect("an error estimate");
    let v = e.run.cycle_averages.velocity;
    assert!(est.velocity < 0.05 * v.abs(), "{v} ± {}", est.velocity);
}
