//! The tolerance-driven solver starts each refinement from the previous
//! iteration's final shape instead of the spec's `start` (docs/numerics.md):
//! a shortcut through the transient, not a different answer. At the
//! resolution it chose, the same scene run from a straight start, to the
//! same settling tolerance, gives the same velocity and power within two
//! settling budgets (a tenth of the tolerance each), after as many cycles
//! or more.

use crate::common::scene;
use filament::sim::estimate::{solve, Parallel};
use filament::sim::Estimated;
use serde_json::{json, Value};

fn solved(spec: Value) -> Estimated {
    solve(&scene(spec.clone()), &|_| true, Parallel::Yes).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

#[test]
fn refinements_from_the_last_shape_agree_with_a_straight_start() {
    let tol = 1e-4;
    for drive in [
        json!({"kind": "heave", "amplitude": 0.1}),
        json!({"kind": "torque", "max_angle_deg": 60.0}),
    ] {
        for sp in [3.0, 8.0] {
            let warm = solved(json!({"drive": drive, "sp": sp, "tolerance": tol}));
            let res = warm.resolution.clone().expect("a solver's resolution");
            assert!(res.met && res.iterations >= 2, "{drive} Sp {sp}: {res:?}");
            // The solver settles its runs to a tenth of the tolerance.
            let cold = solved(json!({"drive": drive, "sp": sp, "tolerance": tol / 10.0,
                "beads": res.beads, "steps_per_cycle": res.steps_per_cycle}));
            // The main runs' own values: the extrapolation may be trusted in
            // one and not the other (an observed order at its range's edge).
            let raw = |e: &Estimated| e.error_estimate.as_ref().expect("an estimate").raw;
            let (w, c) = (raw(&warm), raw(&cold));
            let cycles = |e: &Estimated| e.run.cycle_averages.cycles_run;
            let label = format!(
                "{drive} Sp {sp} at {} beads, {} steps: velocity {:.7e} vs {:.7e}, power {:.7e} vs {:.7e}, cycles {} vs {}",
                res.beads, res.steps_per_cycle, w.velocity, c.velocity, w.power, c.power,
                cycles(&warm), cycles(&cold)
            );
            eprintln!("{label}");
            assert!(
                (w.velocity / c.velocity - 1.0).abs() <= 0.2 * tol,
                "{label}"
            );
            assert!((w.power / c.power - 1.0).abs() <= 0.2 * tol, "{label}");
            assert!(cycles(&warm) <= cycles(&cold), "{label}");
        }
    }
}
