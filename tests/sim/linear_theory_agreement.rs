//! Small-amplitude heave (h0 = 0.01 L, drag ratio 1.5): the simulated
//! cycle-averaged velocity and efficiency agree with the exact linear theory
//! (docs/model.md, "The linear theory") within 1 % for the implicit integrator at Sp 1.5 to
//! 16, and within 2 % in velocity for the paper's integrator at Sp 4.
//!
//! Resolution: n = 120 (1 + 0.3 Sp) beads (the paper's model converges at
//! first order in 1/n), 200 steps per cycle (time error ~1e-3), started
//! from the linear periodic shape, tolerance 1e-5.
//!
//! With every default (a spec of drive and Sp only), the reported velocity
//! is the error estimate's extrapolation and is within 0.2 % of the exact
//! theory at Sp 1.5 to 16; the true nonlinear departure at h0 = 0.01 is
//! itself up to 0.08 % (at Sp 16), so this leaves about 0.1 % of
//! numerical error.

use crate::common::{accurate_beads, heave_theory, rel, run_ok, scene};
use filament::sim::estimate::{Parallel, Reported};
use filament::sim::solve;
use serde_json::json;

#[test]
fn defaults_report_the_theory_within_0_2_percent() {
    let mut worst: f64 = 0.0;
    for sp in [1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0] {
        let th = heave_theory(sp, 0.01, 1.5);
        let spec = json!({"drive": {"kind": "heave", "amplitude": 0.01}, "sp": sp});
        let e = solve(&scene(spec), &|_| true, Parallel::Yes).expect("default run");
        let est = e.error_estimate.as_ref().expect("estimate by default");
        let v = e.run.cycle_averages.velocity;
        let ev = rel(v, th.velocity);
        eprintln!(
            "Sp {sp:5}: velocity {v:.6e} vs theory {:.6e} ({ev:+.5}), reported {:?} {}, estimated {:.1e} relative, raw {:+.5}",
            th.velocity,
            est.reported,
            est.reason.as_deref().unwrap_or(""),
            est.velocity / v.abs(),
            rel(est.raw.velocity, th.velocity)
        );
        assert_eq!(est.reported, Reported::Extrapolated, "Sp {sp}: {est:?}");
        assert!(
            ev.abs() < 2e-3,
            "Sp {sp}: velocity {v} vs theory {} (rel {ev:+.5}), expected within 0.2 %",
            th.velocity
        );
        worst = worst.max(ev.abs());
    }
    eprintln!("worst relative deviation {worst:.5}");
}

#[test]
fn implicit_matches_linear_theory_within_one_percent() {
    let mut worst: f64 = 0.0;
    for sp in [1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0] {
        let th = heave_theory(sp, 0.01, 1.5);
        let r = run_ok(json!({
            "drive": {"kind": "heave", "amplitude": 0.01}, "sp": sp,
            "beads": accurate_beads(sp), "steps_per_cycle": 200,
            "tolerance": 1e-5, "start": "linear"
        }));
        let c = &r.cycle_averages;
        assert!(
            c.converged,
            "Sp {sp}: did not converge in {} cycles",
            c.cycles_run
        );
        let (ev, ee) = (
            rel(c.velocity, th.velocity),
            rel(c.efficiency, th.efficiency),
        );
        eprintln!("Sp {sp:5}: velocity {:.6e} vs theory {:.6e} ({ev:+.4}), efficiency {:.6e} vs {:.6e} ({ee:+.4})",
            c.velocity, th.velocity, c.efficiency, th.efficiency);
        assert!(
            ev.abs() < 0.01,
            "Sp {sp}: velocity {} vs theory {} (rel {ev:+.4})",
            c.velocity,
            th.velocity
        );
        assert!(
            ee.abs() < 0.01,
            "Sp {sp}: efficiency {} vs theory {} (rel {ee:+.4})",
            c.efficiency,
            th.efficiency
        );
        worst = worst.max(ev.abs()).max(ee.abs());
    }
    eprintln!("worst relative deviation {worst:.4}");
}

#[test]
fn paper_integrator_matches_linear_theory_at_sp4() {
    let th = heave_theory(4.0, 0.01, 1.5);
    let r = run_ok(json!({
        "drive": {"kind": "heave", "amplitude": 0.01}, "sp": 4.0,
        "beads": 40, "integrator": "paper", "tolerance": 1e-5, "start": "linear"
    }));
    let c = &r.cycle_averages;
    let ev = rel(c.velocity, th.velocity);
    eprintln!(
        "paper, 40 beads, {} steps/cycle: velocity {:.6e} vs theory {:.6e} ({ev:+.4})",
        r.numerics.steps_per_cycle, c.velocity, th.velocity
    );
    assert!(c.converged);
    assert!(
        ev.abs() < 0.02,
        "velocity {} vs theory {} (rel {ev:+.4})",
        c.velocity,
        th.velocity
    );
    // Same model, same beads: the two integrators agree far better than
    // either agrees with the continuum.
    let imp = run_ok(json!({
        "drive": {"kind": "heave", "amplitude": 0.01}, "sp": 4.0,
        "beads": 40, "discretisation": "paper", "steps_per_cycle": 400,
        "tolerance": 1e-5, "start": "linear"
    }));
    let d = rel(c.velocity, imp.cycle_averages.velocity);
    let dp = rel(c.power, imp.cycle_averages.power);
    assert!(
        d.abs() < 2e-3 && dp.abs() < 2e-3,
        "paper vs implicit: velocity {d:+.2e}, power {dp:+.2e}"
    );
}
