//! The paper's integrator: damped Newton dynamics with a small mass.
//!
//! Kept to reproduce the paper ("Model and Simulation") and as the baseline
//! the implicit integrator is measured against. Each bead of mass m obeys
//! m dv/dt = F_bend + F_drive - Z v + (constraint forces), integrated by
//! leapfrog (Verlet) with the velocity-dependent drag taken at the
//! half-step average (v^{n+1/2} + v^{n-1/2}) / 2, which needs only a 2x2
//! solve per bead (the paper's "Verlet modified for the velocity dependent
//! anisotropic viscous force"). Link lengths (and the heave drive's y_0)
//! are then imposed exactly on the new positions by SHAKE: tensions along
//! the old links, found by Newton's method on a tridiagonal system.
//!
//! Mass. The overdamped limit needs the bead inertia time tau = m / zeta
//! to be small against the drive's, 1 / omega: the cycle averages then
//! differ from the massless ones by about 0.7 omega tau (measured: 0.07 %
//! at omega tau = 1e-3, 0.7 % at 1e-2, Sp 4, 20 beads). The default mass
//! sets omega tau = 1e-3 along the softer drag direction, or critically
//! damps the stiffest bending mode, m = zeta_min^2 / (4 kappa_max), if that
//! is heavier.
//!
//! Stability. For a mode of stiffness kappa this scheme is stable iff
//! dt < 2 sqrt(m / kappa), whatever the drag. The stiffest bending mode has
//! kappa_max <= 16 A / dl^2, so the step is bounded by 2 sqrt(m / kappa_max)
//! (at the critical mass, zeta_min / kappa_max ~ xi dl^4 / (16 k), the
//! explicit bound on the bending time scale): steps per cycle grow like n^2 Sp^2 at least. A step above
//! the bound is refused with an error that names it.

use crate::sim::constraint::{link_gradient, link_residual, solve_tridiagonal};
use crate::sim::drag::LocalDrag;
use crate::sim::error::SimError;
use crate::sim::forces::{add_cosine_bending_force, add_torque_couple};
use crate::sim::integrate::{check_state, Forcing, Integrator, Params};
use std::f64::consts::PI;

/// SHAKE stops when every link's relative length error is below this, or
/// below the round-off floor of coordinates of order L (16 eps / dl).
const SHAKE_TOL: f64 = 1e-13;
const MAX_SHAKE: usize = 50;
/// The default step is this fraction of the stability bound.
const DEFAULT_STEP_FRACTION: f64 = 0.5;

/// Largest stiffness of the discrete bending operator, 16 A / dl^2.
fn kappa_max(bending: f64, dl: f64) -> f64 {
    16.0 * bending / (dl * dl)
}

/// Inertia time of the default mass, in units of 1 / omega.
const INERTIA_TIME: f64 = 1e-3;

/// Bead mass: the given total mass split evenly, or the default (module docs).
pub fn bead_mass(p: &Params, drag: &LocalDrag, total_mass: Option<f64>, omega: f64) -> f64 {
    match total_mass {
        Some(m) => m / p.beads as f64,
        None => {
            let z = drag.zeta_par.min(drag.zeta_perp);
            let critical = z * z / (4.0 * kappa_max(p.bending, p.dl));
            critical.max(z * INERTIA_TIME / omega)
        }
    }
}

/// Stability bound on dt for a bead mass m.
pub fn stability_bound(p: &Params, m: f64) -> f64 {
    2.0 * (m / kappa_max(p.bending, p.dl)).sqrt()
}

/// The stability bound on dt for the beads of `p` and a total mass (the
/// default when none), and the fewest steps per cycle of `period` below it.
pub fn step_bound(
    p: &Params,
    drag: &LocalDrag,
    total_mass: Option<f64>,
    period: f64,
) -> (f64, usize) {
    let bound = stability_bound(p, bead_mass(p, drag, total_mass, 2.0 * PI / period));
    (bound, (period / bound).ceil() as usize + 1)
}

/// Steps per cycle of the default step (a fraction of the bound).
pub fn default_steps_per_cycle(sp: f64, drag_ratio: f64, beads: usize, mass: Option<f64>) -> usize {
    let p = Params {
        beads,
        dl: 1.0 / (beads - 1) as f64,
        bending: beads as f64 - 0.5,
        dt: 0.0,
    };
    let drag = LocalDrag {
        zeta_par: 1.0 / drag_ratio / beads as f64,
        zeta_perp: 1.0 / beads as f64,
        end_drag: 1.0,
    };
    let omega = sp.powi(4);
    let dt = DEFAULT_STEP_FRACTION * stability_bound(&p, bead_mass(&p, &drag, mass, omega));
    let period = 2.0 * PI / omega;
    (period / dt).ceil().min(1e12) as usize
}

pub struct Paper {
    p: Params,
    /// The paper's local drag: equal on every bead.
    drag: LocalDrag,
    forcing: Forcing,
    mass: f64,
    r: Vec<f64>,
    /// Velocity at the last half step.
    v: Vec<f64>,
    step_index: u64,
    lambda: Vec<f64>,
    mu: f64,
    /// Per-bead inverse of (m/dt + Z/2), symmetric [a, b, c].
    inv: Vec<[f64; 3]>,
    r_free: Vec<f64>,
    r_new: Vec<f64>,
    force: Vec<f64>,
    grad_old: Vec<[f64; 2]>,
    tri: [Vec<f64>; 4],
}

impl Paper {
    /// A paper integrator, or the error naming the stability bound.
    pub fn new(
        p: Params,
        drag: LocalDrag,
        forcing: Forcing,
        r0: Vec<f64>,
        total_mass: Option<f64>,
        period: f64,
    ) -> Result<Self, SimError> {
        let mass = bead_mass(&p, &drag, total_mass, 2.0 * PI / period);
        let (bound, min_steps_per_cycle) = step_bound(&p, &drag, total_mass, period);
        if p.dt >= bound {
            return Err(SimError::StepAboveBound {
                dt: p.dt,
                bound,
                min_steps_per_cycle,
            });
        }
        let n = p.beads;
        let m = n - 1 + usize::from(forcing.is_heave());
        Ok(Paper {
            p,
            drag,
            forcing,
            mass,
            v: vec![0.0; 2 * n],
            r_free: r0.clone(),
            r_new: r0.clone(),
            r: r0,
            step_index: 0,
            lambda: vec![0.0; n - 1],
            mu: 0.0,
            inv: vec![[0.0; 3]; n],
            force: vec![0.0; 2 * n],
            grad_old: vec![[0.0; 2]; n - 1],
            tri: [vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]],
        })
    }

    /// Unconstrained leapfrog update into `r_free`; fills `inv` and `grad_old`.
    fn free_step(&mut self) {
        let (n, dt) = (self.p.beads, self.p.dt);
        let t = self.step_index as f64 * dt;
        self.force.iter_mut().for_each(|f| *f = 0.0);
        add_cosine_bending_force(&self.r, self.p.bending, &mut self.force);
        if let Forcing::Torque { .. } = self.forcing {
            add_torque_couple(&self.r, self.forcing.torque(t), self.p.dl, &mut self.force);
        }
        let md = self.mass / dt;
        for i in 0..n {
            let z = self.drag.tensor(&self.r, i);
            let (vx, vy) = (self.v[2 * i], self.v[2 * i + 1]);
            let bx = md * vx - 0.5 * (z[0] * vx + z[1] * vy) + self.force[2 * i];
            let by = md * vy - 0.5 * (z[1] * vx + z[2] * vy) + self.force[2 * i + 1];
            let (a, b, c) = (md + 0.5 * z[0], 0.5 * z[1], md + 0.5 * z[2]);
            let det = a * c - b * b;
            let inv = [c / det, -b / det, a / det];
            self.inv[i] = inv;
            self.r_free[2 * i] = self.r[2 * i] + dt * (inv[0] * bx + inv[1] * by);
            self.r_free[2 * i + 1] = self.r[2 * i + 1] + dt * (inv[1] * bx + inv[2] * by);
        }
        for l in 0..n - 1 {
            self.grad_old[l] = link_gradient(&self.r, l, self.p.dl);
        }
    }

    /// Displacement dt A_i^-1 c of bead i under a constraint force c.
    #[inline]
    fn response(&self, i: usize, c: [f64; 2]) -> [f64; 2] {
        let a = self.inv[i];
        let dt = self.p.dt;
        [
            dt * (a[0] * c[0] + a[1] * c[1]),
            dt * (a[1] * c[0] + a[2] * c[1]),
        ]
    }

    /// New positions for the current tensions and drive force.
    fn apply_constraint_forces(&mut self) {
        let n = self.p.beads;
        self.r_new.copy_from_slice(&self.r_free);
        for i in 0..n {
            let mut c = [0.0, 0.0];
            if i > 0 {
                let g = self.grad_old[i - 1];
                c[0] += self.lambda[i - 1] * g[0];
                c[1] += self.lambda[i - 1] * g[1];
            }
            if i + 1 < n {
                let g = self.grad_old[i];
                c[0] -= self.lambda[i] * g[0];
                c[1] -= self.lambda[i] * g[1];
            }
            if i == 0 && self.forcing.is_heave() {
                c[1] += self.mu;
            }
            let d = self.response(i, c);
            self.r_new[2 * i] += d[0];
            self.r_new[2 * i + 1] += d[1];
        }
    }

    /// SHAKE: Newton on the tridiagonal system for (mu, lambda).
    fn shake(&mut self, t_new: f64) -> Result<(), SimError> {
        let n = self.p.beads;
        let h = usize::from(self.forcing.is_heave());
        let dl = self.p.dl;
        let tol = SHAKE_TOL.max(16.0 * f64::EPSILON / dl);
        for iter in 1..=MAX_SHAKE {
            self.apply_constraint_forces();
            let mut worst: f64 = 0.0;
            let rhs = &mut self.tri[3];
            if h == 1 {
                rhs[0] = -(self.r_new[1] - self.forcing.heave_y(t_new));
                worst = worst.max(rhs[0].abs());
            }
            for l in 0..n - 1 {
                rhs[h + l] = -link_residual(&self.r_new, l, dl);
                worst = worst.max(rhs[h + l].abs() / dl);
            }
            if worst < tol {
                return Ok(());
            }
            if iter == MAX_SHAKE {
                return Err(SimError::NoConvergence {
                    t: t_new,
                    iterations: iter,
                    residual: worst,
                });
            }
            self.fill_jacobian();
            let [sub, diag, sup, rhs] = &mut self.tri;
            if !solve_tridiagonal(sub, diag, sup, rhs) {
                return Err(SimError::Singular { t: t_new });
            }
            if h == 1 {
                self.mu += rhs[0];
            }
            for l in 0..n - 1 {
                self.lambda[l] += rhs[h + l];
            }
        }
        Ok(())
    }

    /// Tridiagonal Jacobian of the constraints in (mu, lambda).
    fn fill_jacobian(&mut self) {
        let n = self.p.beads;
        let h = usize::from(self.forcing.is_heave());
        let dl = self.p.dl;
        // Tension lambda_m moves bead m by -resp(m, g_m) and bead m+1 by +resp(m+1, g_m).
        for l in 0..n - 1 {
            let g = link_gradient(&self.r_new, l, dl);
            let dot = |a: [f64; 2]| g[0] * a[0] + g[1] * a[1];
            let go = self.grad_old[l];
            let a = self.response(l + 1, go);
            let b = self.response(l, go);
            let diag = dot([a[0] + b[0], a[1] + b[1]]);
            let lower = if l > 0 {
                -dot(self.response(l, self.grad_old[l - 1]))
            } else {
                0.0
            };
            let upper = if l + 2 < n {
                -dot(self.response(l + 1, self.grad_old[l + 1]))
            } else {
                0.0
            };
            self.tri[0][h + l] = lower;
            self.tri[1][h + l] = diag;
            self.tri[2][h + l] = upper;
        }
        if h == 1 {
            // Heave row: y_0 responds to mu and to lambda_0 (force -lambda_0 g_0
            // on bead 0); link 0 responds to mu through bead 0 (d g_0 / d r_0 = -g_0).
            let ey = self.response(0, [0.0, 1.0]);
            let g0o = self.grad_old[0];
            let l0 = self.response(0, [-g0o[0], -g0o[1]]);
            let g0 = link_gradient(&self.r_new, 0, dl);
            self.tri[1][0] = ey[1];
            self.tri[2][0] = l0[1];
            self.tri[0][1] = -(g0[0] * ey[0] + g0[1] * ey[1]);
        }
    }
}

impl Integrator for Paper {
    fn step(&mut self) -> Result<f64, SimError> {
        let t = self.step_index as f64 * self.p.dt;
        let t_new = t + self.p.dt;
        let torque = self.forcing.torque(t);
        self.free_step();
        self.shake(t_new)?;
        check_state(&self.r_new, self.p.dl, t_new)?;
        let work = match self.forcing {
            Forcing::Heave { .. } => self.mu * (self.r_new[1] - self.r[1]),
            Forcing::Torque { .. } => {
                let mut f = [0.0; 4];
                add_torque_couple(&self.r, torque, self.p.dl, &mut f);
                (0..4).map(|k| f[k] * (self.r_new[k] - self.r[k])).sum()
            }
        };
        for k in 0..self.r.len() {
            self.v[k] = (self.r_new[k] - self.r[k]) / self.p.dt;
        }
        std::mem::swap(&mut self.r, &mut self.r_new);
        self.step_index += 1;
        Ok(work)
    }

    fn positions(&self) -> &[f64] {
        &self.r
    }

    fn time(&self) -> f64 {
        self.step_index as f64 * self.p.dt
    }

    fn drive_force(&self) -> f64 {
        self.forcing.generalised_force(self.mu, self.time())
    }

    fn set_forcing(&mut self, forcing: Forcing) {
        self.forcing = forcing;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::filament::straight;
    use crate::sim::integrate::testing::{drift_and_work, drives, excursion};
    use crate::sim::model::Scene;
    use crate::sim::run::{params_for, run};

    /// The paper's scene at Sp 8 with 12 beads: its default step count
    /// (about 1200 a cycle) keeps a run of a few cycles quick.
    fn scene(extra: &str) -> Scene {
        Scene::from_json(&format!(
            r#"{{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": 8, "beads": 12,
                 "integrator": "paper"{extra}}}"#
        ))
        .expect("valid")
    }

    fn local(scene: &Scene) -> LocalDrag {
        match scene.drag_law() {
            crate::sim::drag::DragLaw::Local(d) => d,
            crate::sim::drag::DragLaw::Rpy(_) => panic!("the paper's integrator is local"),
        }
    }

    fn paper(scene: &Scene, forcing: Forcing) -> Result<Paper, SimError> {
        let p = params_for(scene);
        Paper::new(
            p,
            local(scene),
            forcing,
            straight(p.beads),
            scene.mass(),
            scene.period(),
        )
    }

    #[test]
    fn bead_mass_splits_the_total_or_takes_the_heavier_default() {
        let params = |sp: f64, beads: usize| {
            let s = Scene::from_json(&format!(
                r#"{{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": {sp}, "beads": {beads},
                     "integrator": "paper"}}"#
            ))
            .expect("valid");
            (params_for(&s), local(&s))
        };
        let (given, drag) = params(4.0, 20);
        assert!((bead_mass(&given, &drag, Some(0.5), 256.0) - 0.5 / 20.0).abs() < 1e-15);
        // The critical mass zeta^2 / (4 kappa_max) against the inertia time
        // 1e-3 / omega: n < 2 Sp or so, the first is heavier.
        for (sp, beads, critical_wins) in [(4.0, 20, false), (20.0, 20, true)] {
            let (p, drag) = params(sp, beads);
            let omega = f64::powi(sp, 4);
            let z = drag.zeta_par.min(drag.zeta_perp);
            let critical = z * z / (4.0 * kappa_max(p.bending, p.dl));
            let inertia = z * INERTIA_TIME / omega;
            let m = bead_mass(&p, &drag, None, omega);
            assert_eq!(m, critical.max(inertia), "Sp {sp}, {beads} beads");
            assert_eq!(critical > inertia, critical_wins, "Sp {sp}, {beads} beads");
        }
    }

    #[test]
    fn the_default_step_is_half_the_stability_bound() {
        for (sp, ratio, beads) in [(8.0, 1.5, 12), (4.0, 1.5, 30), (2.0, 3.0, 10)] {
            let n = default_steps_per_cycle(sp, ratio, beads, None);
            let s = Scene::from_json(&format!(
                r#"{{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": {sp}, "beads": {beads},
                     "drag_ratio": {ratio}, "integrator": "paper"}}"#
            ))
            .expect("valid");
            assert_eq!(s.steps_per_cycle(), n);
            let p = params_for(&s);
            let bound = stability_bound(&p, bead_mass(&p, &local(&s), None, s.omega()));
            let dt = |steps: usize| s.period() / steps as f64;
            assert!(
                dt(n) <= 0.5 * bound,
                "{n} steps: dt {} vs bound {bound}",
                dt(n)
            );
            assert!(dt(n - 1) > 0.5 * bound, "{n} steps is more than needed");
        }
    }

    /// The integrator's own check, behind the spec's (`Scene::from_input`
    /// refuses such a step): a step above the bound never runs.
    #[test]
    fn a_step_above_the_bound_is_refused_naming_the_steps_needed() {
        let s = scene("");
        let heave = Forcing::Heave {
            h0: 0.1,
            omega: s.omega(),
        };
        let at = |steps: usize| {
            let p = Params {
                dt: s.period() / steps as f64,
                ..params_for(&s)
            };
            Paper::new(p, local(&s), heave, straight(p.beads), s.mass(), s.period())
        };
        let min = match at(10) {
            Err(SimError::StepAboveBound {
                dt,
                bound,
                min_steps_per_cycle,
            }) => {
                assert!(dt >= bound, "{dt} < {bound}");
                min_steps_per_cycle
            }
            other => panic!("expected step_above_bound, got {:?}", other.err()),
        };
        assert!(at(min).is_ok());
        assert!(matches!(
            at(min - 2).err(),
            Some(SimError::StepAboveBound { .. })
        ));
    }

    #[test]
    fn a_straight_filament_with_zero_drive_stays_still() {
        let s = scene("");
        for forcing in drives(0.0, 0.0, s.omega()) {
            let mut sim = paper(&s, forcing).expect("within the bound");
            let (moved, work) = drift_and_work(&mut sim, s.steps_per_cycle());
            assert!(moved < 1e-12, "{forcing:?}: moved {moved:e}");
            assert!(work < 1e-12, "{forcing:?}: work {work:e}");
        }
    }

    /// SHAKE imposes every link (relative error below 1e-13) and the
    /// heave's y_0 on the new positions, at every step.
    #[test]
    fn shake_holds_the_links_and_the_heave_at_every_step() {
        let s = scene("");
        for forcing in drives(0.3, 20.0, s.omega()) {
            let mut sim = paper(&s, forcing).expect("within the bound");
            let e = excursion(&mut sim, forcing, s.link_length(), s.steps_per_cycle());
            let label = format!(
                "{forcing:?}: link error {:e}, y_0 off by {:e}, beads up to {}",
                e.link_error, e.heave_error, e.max_y
            );
            assert!(e.link_error < 2.0 * SHAKE_TOL, "{label}");
            assert!(e.heave_error < 1e-13, "{label}");
            assert!(e.max_y > 0.01, "{label}");
        }
    }

    /// The same discrete model (the paper's) run by both integrators: the
    /// cycle averages agree to the small mass's effect (about 0.7 omega
    /// tau, module docs) and the implicit step's error.
    #[test]
    fn the_paper_and_implicit_integrators_agree_at_a_small_scene() {
        let settle = r#", "tolerance": 1e-6, "cycles": 60"#;
        let explicit = run(&scene(settle)).expect("runs").cycle_averages;
        let implicit = run(&Scene::from_json(&format!(
            r#"{{"drive": {{"kind": "heave", "amplitude": 0.1}}, "sp": 8, "beads": 12,
                 "discretisation": "paper", "steps_per_cycle": 400{settle}}}"#
        ))
        .expect("valid"))
        .expect("runs")
        .cycle_averages;
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        let (dv, dp) = (
            rel(explicit.velocity, implicit.velocity),
            rel(explicit.power, implicit.power),
        );
        eprintln!("paper vs implicit: velocity {dv:.2e}, power {dp:.2e}");
        assert!(explicit.converged && implicit.converged);
        assert!(dv < 5e-3 && dp < 5e-3, "velocity {dv:e}, power {dp:e}");
    }

    /// Equal drags cannot swim (tests/sim/no_numerical_swimming.rs checks
    /// the implicit integrator): with its bead mass, the paper's neither.
    #[test]
    fn equal_drags_give_no_swimming_with_the_paper_integrator() {
        let settle = r#", "tolerance": 1e-6, "cycles": 60"#;
        let base = run(&scene(settle)).expect("runs").cycle_averages;
        let equal = run(&scene(&format!(r#", "drag_ratio": 1.0{settle}"#)))
            .expect("runs")
            .cycle_averages;
        let ratio = equal.velocity.abs() / base.velocity.abs();
        eprintln!("paper, drag ratio 1: velocity x {ratio:.2e} of the 1.5 one");
        assert!(base.velocity.abs() > 1e-4, "{base:?}");
        assert!(ratio < 1e-4, "{equal:?} against {base:?}");
        assert!(equal.power > 0.0);
    }
}
