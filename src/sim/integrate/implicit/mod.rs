//! The default integrator: linearly implicit BDF2 with exact link
//! constraints, under either drag law.
//!
//! Each step solves, for the new positions r and link tensions lambda,
//!
//!   D*[v] = -K r + F_T(t) r + G(r)^T lambda + e_y0 mu,   v = (a0 r + a1 r^n + a2 r^{n-1}) / dt
//!   g_l(r) = (|r_{l+1} - r_l|^2 - dl^2) / (2 dl) = 0      for every link l
//!   y_0 = h0 sin(omega t)                                  (heave only)
//!
//! with BDF2 coefficients (a0, a1, a2) = (3/2, -2, 1/2) (BDF1 on the first
//! step; variable-step coefficients after a split). K is the constant
//! bending stiffness of the quadratic form that equals the paper's energy
//! on the constraint manifold (docs/model.md, "The discrete model"), F_T
//! the torque couple, which is linear in r on the manifold
//! (`forces::add_torque_couple`). D* is the drag law frozen at the state
//! extrapolated linearly from the last two, 2 r^n - r^{n-1}: the local
//! law's per-bead tensors Z* (D*[v] = Z* v), or the RPY mobility M* (v =
//! M* F). That is the only frozen nonlinearity: a second-order IMEX split,
//! so the scheme is second order in dt, and it is A-stable with stiff decay
//! for the bending modes, so the step is set by accuracy alone.
//!
//! This file is the scheme: the history of states, the predictor, the
//! Newton iteration and its start, the splitting of a step that fails, the
//! drive's work. The step's equations in a law's own linear algebra are a
//! [`StepLaw`]: [`local::LocalStep`] (banded, O(n) a step) and
//! [`rpy::RpyStep`] (dense). Newton starts from the positions extrapolated
//! by the cubic through the last four states (tensions, and a dense law's
//! drive force, linearly through the last two); the law's [`Refactor`] says
//! when its Jacobian is factorised again. Newton stops when the remaining
//! error is below 1e-11 dl, so every link length holds to ~1e-11 relative.
//! The start only sets where Newton begins: the frozen drag stays at the
//! linear predictor, so the scheme is unchanged.

pub mod local;
pub mod rpy;

use crate::sim::error::SimError;
use crate::sim::filament::wrap_angle;
use crate::sim::filament::{bead_count, link};
use crate::sim::integrate::{check_state, Forcing, Integrator, Params};

/// Half-bandwidth of the interleaved saddle-point Jacobian of the local law.
const BAND: usize = 6;
/// Newton stops when the remaining position error is below this fraction
/// of dl, so link lengths hold to ~1e-11 relative.
const NEWTON_TOL: f64 = 1e-11;
const MAX_NEWTON: usize = 16;
/// A step whose Newton iteration fails is halved at most this many times.
const MAX_SPLITS: usize = 8;

/// The step being solved, as a law sees it.
pub struct Step<'a> {
    pub p: &'a Params,
    pub forcing: Forcing,
    /// BDF coefficients (a0, a1, a2) and the step's length.
    pub coef: (f64, f64, f64),
    pub h: f64,
    /// End time of the step.
    pub t: f64,
    /// a1 r^n + a2 r^{n-1}, so that v = (a0 r + history) / h.
    pub history: &'a [f64],
}

/// When a law's Jacobian is factorised again: at every step's start, or
/// only once the Newton iteration contracts by less than `theta` per
/// correction or has made `most_since` corrections with the same factors.
#[derive(Debug, Clone, Copy)]
pub struct Refactor {
    pub each_step: bool,
    pub theta: f64,
    pub most_since: usize,
}

/// The implicit step's equations under one drag law, in its own linear
/// algebra. The unknowns `z` are the positions and tensions interleaved
/// bead by bead, `x_0, y_0, lambda_0, x_1, ..., x_{n-1}, y_{n-1}`, then the
/// heave's drive force when the law solves for it.
pub trait StepLaw {
    fn refactor(&self) -> Refactor;
    /// Whether the drive force of a heave is an unknown of the system (the
    /// last), rather than read off bead 0's force balance afterwards.
    fn solves_drive_force(&self) -> bool;
    /// Freezes the law at the predicted positions.
    fn freeze(&mut self, predicted: &[f64]);
    /// Factorises the Jacobian at the unknowns `z` (positions `r`).
    fn factor(&mut self, s: &Step, z: &[f64], r: &[f64]) -> Result<(), SimError>;
    /// One Newton correction of `z` with the current factors; returns the
    /// largest position correction.
    fn correct(&mut self, s: &Step, z: &mut [f64], r: &[f64]) -> f64;
    /// The heave's drive force at the solved unknowns.
    fn drive_force(&self, s: &Step, z: &[f64], r: &[f64]) -> f64;
}

/// Weights of the last states (newest first) in the polynomial through
/// them, evaluated a step `h` after the newest: Lagrange's basis
/// polynomials. `back` holds the lengths of the steps between the states
/// (newest first), so there are `back.len() + 1 <= 4` of them; the weights of
/// absent states are zero.
fn extrapolation_weights(h: f64, back: &[f64]) -> [f64; 4] {
    // Times of the states, relative to the newest.
    let mut at = [0.0; 4];
    for (k, hk) in back.iter().enumerate() {
        at[k + 1] = at[k] - hk;
    }
    let m = back.len() + 1;
    let mut w = [0.0; 4];
    for (k, wk) in w.iter_mut().enumerate().take(m) {
        *wk = (0..m)
            .filter(|&q| q != k)
            .map(|q| (h - at[q]) / (at[k] - at[q]))
            .product();
    }
    w
}

pub struct Implicit<L: StepLaw> {
    p: Params,
    forcing: Forcing,
    law: L,
    /// Positions of the last four accepted states, newest first (the older
    /// ones equal to r0 until there are as many steps).
    r: Vec<f64>,
    r_prev: Vec<f64>,
    r_prev2: Vec<f64>,
    r_prev3: Vec<f64>,
    /// Lengths of the last three accepted steps, newest first (None before
    /// there are).
    h_prev: Option<f64>,
    h_prev2: Option<f64>,
    h_prev3: Option<f64>,
    /// Length of the step being attempted and its BDF coefficients.
    h: f64,
    coef: (f64, f64, f64),
    /// Tensions of the last two accepted states.
    lambda: Vec<f64>,
    lambda_prev: Vec<f64>,
    /// The heave's drive force at the current state and the one before.
    mu: f64,
    mu_prev: f64,
    step_index: u64,
    /// Time of the current state (between steps while a step is split).
    t_now: f64,
    /// a1 r^n + a2 r^{n-1}.
    history: Vec<f64>,
    z: Vec<f64>,
    r_new: Vec<f64>,
    /// Whether the law holds factors it may use for the next step.
    factored: bool,
    newton_iterations: u64,
    factorizations: u64,
    /// End time of the step being solved.
    t_target: f64,
}

impl<L: StepLaw> Implicit<L> {
    pub fn new(p: Params, law: L, forcing: Forcing, r0: Vec<f64>) -> Self {
        let n = p.beads;
        let extra = usize::from(law.solves_drive_force() && forcing.is_heave());
        Implicit {
            p,
            forcing,
            law,
            r_prev: r0.clone(),
            r_prev2: r0.clone(),
            r_prev3: r0.clone(),
            r: r0,
            h_prev: None,
            h_prev2: None,
            h_prev3: None,
            h: p.dt,
            coef: (1.0, -1.0, 0.0),
            lambda: vec![0.0; n - 1],
            lambda_prev: vec![0.0; n - 1],
            mu: 0.0,
            mu_prev: 0.0,
            step_index: 0,
            t_now: 0.0,
            history: vec![0.0; 2 * n],
            z: vec![0.0; 3 * n - 1 + extra],
            r_new: vec![0.0; 2 * n],
            factored: false,
            newton_iterations: 0,
            factorizations: 0,
            t_target: 0.0,
        }
    }

    /// Total Newton iterations so far (a cost diagnostic).
    pub fn newton_iterations(&self) -> u64 {
        self.newton_iterations
    }

    /// Total Jacobian factorisations so far (a cost diagnostic).
    pub fn factorizations(&self) -> u64 {
        self.factorizations
    }

    /// Variable-step BDF2 coefficients for a step h after a step h_prev
    /// (ratio w = h / h_prev): ((1 + 2w) / (1 + w), -(1 + w), w^2 / (1 + w)),
    /// which are (3/2, -2, 1/2) at w = 1; BDF1 on the first step.
    fn set_step(&mut self, h: f64) {
        self.h = h;
        self.coef = match self.h_prev {
            Some(hp) => {
                let w = h / hp;
                ((1.0 + 2.0 * w) / (1.0 + w), -(1.0 + w), w * w / (1.0 + w))
            }
            None => (1.0, -1.0, 0.0),
        };
    }

    /// Positions of the unknown vector into `r_new`.
    fn gather_positions(&mut self) {
        let beads = self.z.chunks(3);
        for (r, zk) in self.r_new.chunks_exact_mut(2).zip(beads) {
            r[0] = zk[0];
            r[1] = zk[1];
        }
    }

    /// Sets up the step: predictor, frozen drag, history, Newton start.
    fn prepare(&mut self) {
        let (_, a1, a2) = self.coef;
        let w = self.h_prev.map_or(0.0, |hp| self.h / hp);
        let states = self.r.iter().zip(&self.r_prev);
        let out = self.r_new.iter_mut().zip(self.history.iter_mut());
        for ((r, r1), (pred, hist)) in states.zip(out) {
            // Linear extrapolation: second-order predictor for the frozen drag.
            *pred = r + w * (r - r1);
            *hist = a1 * r + a2 * r1;
        }
        self.law.freeze(&self.r_new);
        self.newton_start();
    }

    /// The unknowns Newton starts from. Positions: the cubic through the
    /// last four states (through as many as there are, r0 included, until
    /// then); its error is O(h^4), two orders below the predictor's, so
    /// Newton needs one or two corrections fewer. Tensions and a solved
    /// drive force: linear through the last two solved values (the last
    /// one until there are two; zero on the first step).
    fn newton_start(&mut self) {
        let back = [self.h_prev, self.h_prev2, self.h_prev3];
        let states = back.iter().take_while(|h| h.is_some()).count();
        let back = back.map(|h| h.unwrap_or(0.0));
        let c = extrapolation_weights(self.h, &back[..states]);
        // The tensions of the first state (r0) are not solved for.
        let l = extrapolation_weights(self.h, &back[..states.saturating_sub(1).min(1)]);
        let (r, r1, r2, r3) = (&self.r, &self.r_prev, &self.r_prev2, &self.r_prev3);
        let states = r.chunks_exact(2).zip(r1.chunks_exact(2));
        let older = r2.chunks_exact(2).zip(r3.chunks_exact(2));
        for (zi, ((p0, p1), (p2, p3))) in self.z.chunks_mut(3).zip(states.zip(older)) {
            for a in 0..2 {
                zi[a] = c[0] * p0[a] + c[1] * p1[a] + c[2] * p2[a] + c[3] * p3[a];
            }
        }
        let tensions = self.lambda.iter().zip(&self.lambda_prev);
        for (zi, (t0, t1)) in self.z.chunks_mut(3).zip(tensions) {
            zi[2] = l[0] * t0 + l[1] * t1;
        }
        let n = self.p.beads;
        if let Some(mu) = self.z.get_mut(3 * n - 1) {
            *mu = l[0] * self.mu + l[1] * self.mu_prev;
        }
        self.gather_positions();
    }

    /// The step as the law sees it.
    fn step_view(&self) -> Step<'_> {
        Step {
            p: &self.p,
            forcing: self.forcing,
            coef: self.coef,
            h: self.h,
            t: self.t_target,
            history: &self.history,
        }
    }

    fn factor(&mut self) -> Result<(), SimError> {
        self.factorizations += 1;
        self.factored = false;
        let s = Step {
            p: &self.p,
            forcing: self.forcing,
            coef: self.coef,
            h: self.h,
            t: self.t_target,
            history: &self.history,
        };
        self.law.factor(&s, &self.z, &self.r_new)?;
        self.factored = true;
        Ok(())
    }

    /// One Newton correction with the current factors; returns the largest
    /// position correction.
    fn newton_update(&mut self) -> f64 {
        self.gather_positions();
        let s = Step {
            p: &self.p,
            forcing: self.forcing,
            coef: self.coef,
            h: self.h,
            t: self.t_target,
            history: &self.history,
        };
        self.law.correct(&s, &mut self.z, &self.r_new)
    }

    /// Simplified Newton for the step's unknowns. The Jacobian is factorised
    /// at the start of a step (at the extrapolated start, see
    /// `newton_start`) when the law asks for it or holds no factors, and
    /// again within the step when the contraction factor
    /// theta = |d_k| / |d_{k-1}| exceeds the law's, or after its most
    /// corrections with one factorisation. The iteration stops when the
    /// estimated remaining error theta / (1 - theta) |d_k| (Hairer and
    /// Wanner's criterion) or the correction itself is below tolerance.
    fn solve(&mut self, t: f64) -> Result<(), SimError> {
        let policy = self.law.refactor();
        let mut fresh = policy.each_step || !self.factored;
        if fresh {
            self.factor()?;
        }
        let tol = NEWTON_TOL * self.p.dl;
        let mut last = f64::INFINITY;
        let mut since_factor = 0;
        for _ in 1..=MAX_NEWTON {
            let step = self.newton_update();
            self.newton_iterations += 1;
            since_factor += 1;
            if !step.is_finite() {
                self.factored = false;
                return Err(SimError::NonFinite { t, bead: 0 });
            }
            // theta is unknown after the first correction: assume 1 (keep going).
            let theta = if last.is_finite() { step / last } else { 1.0 };
            if step < tol || (theta < 1.0 && theta / (1.0 - theta) * step < tol) {
                self.gather_positions();
                return Ok(());
            }
            if (last.is_finite() && theta > policy.theta) || since_factor >= policy.most_since {
                if fresh && since_factor == 1 && theta > 1.0 {
                    // A fresh Jacobian that diverges at once: give up on this step.
                    break;
                }
                self.gather_positions();
                self.factor()?;
                fresh = true;
                since_factor = 0;
            }
            last = step;
        }
        self.factored = false;
        Err(SimError::NoConvergence {
            t,
            iterations: MAX_NEWTON,
            residual: last,
        })
    }

    /// The drive's generalised coordinate: y_0 (heave) or the first link's angle.
    fn drive_coordinate(&self, r: &[f64]) -> f64 {
        match self.forcing {
            Forcing::Heave { .. } => r[1],
            Forcing::Torque { .. } => {
                let d = link(r, 0);
                d[1].atan2(d[0])
            }
        }
    }

    /// One attempt at a step of length h ending at t; on success the state
    /// moves on and the drive's work over the step is returned.
    fn attempt(&mut self, t: f64, h: f64) -> Result<f64, SimError> {
        let force_before = self.drive_force_now();
        let q_before = self.drive_coordinate(&self.r);
        self.set_step(h);
        self.t_target = t;
        self.prepare();
        self.solve(t)?;
        check_state(&self.r_new, self.p.dl, t)?;
        if self.forcing.is_heave() {
            self.mu_prev = self.mu;
            self.mu = self
                .law
                .drive_force(&self.step_view(), &self.z, &self.r_new);
        }
        // r_prev3 <- r_prev2 <- r_prev <- r <- r_new, without copies.
        std::mem::swap(&mut self.r_prev3, &mut self.r_prev2);
        std::mem::swap(&mut self.r_prev2, &mut self.r_prev);
        std::mem::swap(&mut self.r_prev, &mut self.r);
        std::mem::swap(&mut self.r, &mut self.r_new);
        (self.h_prev3, self.h_prev2, self.h_prev) = (self.h_prev2, self.h_prev, Some(h));
        std::mem::swap(&mut self.lambda_prev, &mut self.lambda);
        for l in 0..bead_count(&self.r) - 1 {
            self.lambda[l] = self.z[3 * l + 2];
        }
        self.t_now = t;
        let mut dq = self.drive_coordinate(&self.r) - q_before;
        if !self.forcing.is_heave() {
            dq = wrap_angle(dq);
        }
        // Trapezoidal work, second order like the step itself.
        Ok(0.5 * (force_before + self.drive_force_now()) * dq)
    }

    /// Advances from the current time to t1; a step whose Newton iteration
    /// fails is split in two (variable-step BDF2 keeps second order).
    fn advance(&mut self, t1: f64, depth: usize) -> Result<f64, SimError> {
        let t0 = self.t_now;
        match self.attempt(t1, t1 - t0) {
            Err(SimError::NoConvergence { .. } | SimError::Singular { .. })
                if depth < MAX_SPLITS =>
            {
                let mid = 0.5 * (t0 + t1);
                let w = self.advance(mid, depth + 1)?;
                Ok(w + self.advance(t1, depth + 1)?)
            }
            other => other,
        }
    }

    fn drive_force_now(&self) -> f64 {
        self.forcing.generalised_force(self.mu, self.t_now)
    }
}

impl<L: StepLaw> Integrator for Implicit<L> {
    fn step(&mut self) -> Result<f64, SimError> {
        let t1 = (self.step_index + 1) as f64 * self.p.dt;
        let work = self.advance(t1, 0)?;
        self.step_index += 1;
        self.t_now = t1;
        Ok(work)
    }

    fn positions(&self) -> &[f64] {
        &self.r
    }

    fn time(&self) -> f64 {
        // The time of the state, set by the last (sub-)step: after a whole
        // step it is step_index * dt exactly.
        self.t_now
    }

    fn drive_force(&self) -> f64 {
        self.drive_force_now()
    }

    fn set_forcing(&mut self, forcing: Forcing) {
        self.forcing = forcing;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::drag::DragLaw;
    use crate::sim::filament::{max_link_error, straight};
    use crate::sim::integrate::implicit::local::LocalStep;
    use crate::sim::integrate::testing::{drift_and_work, drives, excursion};
    use crate::sim::model::Scene;
    use crate::sim::run::params_for;

    /// The integrator of a spec's scene from the straight start, and the
    /// scene's step count per cycle.
    fn implicit(spec: &str, heave: bool) -> (Implicit<LocalStep>, u64) {
        let scene = Scene::from_json(spec).unwrap();
        let omega = scene.omega();
        let forcing = if heave {
            Forcing::Heave { h0: 0.1, omega }
        } else {
            Forcing::Torque { b: 2.0, omega }
        };
        let p = params_for(&scene);
        let steps = (scene.period() / p.dt).round() as u64;
        (
            Implicit::new(p, local(&scene, &p), forcing, straight(p.beads)),
            steps,
        )
    }

    /// The local law's step system of a scene.
    fn local(scene: &Scene, p: &Params) -> LocalStep {
        match scene.drag_law() {
            DragLaw::Local(d) => LocalStep::new(d, p),
            DragLaw::Rpy(_) => panic!("a local scene"),
        }
    }

    #[test]
    fn the_jacobian_band_has_a_compiled_kernel() {
        let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 10}"#;
        assert!(implicit(spec, true).0.law.is_compiled());
    }

    /// The cost per step this integrator is built for (issue #11): one
    /// factorisation and about two Newton corrections, on both drives.
    #[test]
    fn one_factorisation_and_about_two_corrections_per_step() {
        let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 6,
                       "beads": 60, "steps_per_cycle": 200}"#;
        for heave in [true, false] {
            let (mut sim, per_cycle) = implicit(spec, heave);
            let steps = 2 * per_cycle;
            for _ in 0..steps {
                sim.step().unwrap();
            }
            let (f, it) = (sim.factorizations(), sim.newton_iterations());
            let label =
                format!("heave {heave}: {f} factorisations, {it} iterations, {steps} steps");
            assert!(f <= steps + steps / 50, "{label}");
            assert!(it <= steps * 23 / 10, "{label}");
            assert!(max_link_error(sim.positions(), sim.p.dl) < 1e-9, "{label}");
        }
    }

    /// The Newton start reproduces positions cubic in time exactly (or
    /// quadratic, while there are only three states), and tensions
    /// linear in time, after unequal steps too.
    #[test]
    fn newton_start_is_exact_for_polynomial_motion() {
        let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 5}"#;
        let (mut sim, _) = implicit(spec, true);
        let n = sim.p.beads;
        let position = |cubic: f64| {
            move |t: f64| -> Vec<f64> {
                (0..2 * n)
                    .map(|q| {
                        0.3 + 0.1 * q as f64 - (0.7 + q as f64) * t
                            + 2.5 * t * t
                            + cubic * t * t * t
                    })
                    .collect()
            }
        };
        let tension = |t: f64| -> Vec<f64> { (0..n - 1).map(|l| 1.5 - l as f64 * t).collect() };
        let times = [0.0, 0.2, 0.3, 0.4, 0.55];
        for (cubic, states) in [(-1.25, 4), (0.0, 3)] {
            let at = position(cubic);
            let [t3, t2, t1, t0, t] = times;
            (sim.r_prev3, sim.r_prev2, sim.r_prev, sim.r) = (at(t3), at(t2), at(t1), at(t0));
            let h3 = (states == 4).then_some(t2 - t3);
            (sim.h_prev3, sim.h_prev2, sim.h_prev) = (h3, Some(t1 - t2), Some(t0 - t1));
            sim.h = t - t0;
            (sim.lambda_prev, sim.lambda) = (tension(t1), tension(t0));
            sim.newton_start();
            for (q, want) in at(t).iter().enumerate() {
                let got = sim.r_new[q];
                assert!(
                    (got - want).abs() < 1e-13,
                    "{states} states, x {q}: {got} vs {want}"
                );
            }
            for (l, want) in tension(t).iter().enumerate() {
                let got = sim.z[3 * l + 2];
                assert!(
                    (got - want).abs() < 1e-13,
                    "{states} states, lambda {l}: {got} vs {want}"
                );
            }
        }
    }

    /// An implicit integrator of a scene with the given drive, from the
    /// straight start.
    fn implicit_at(scene: &Scene, forcing: Forcing) -> Implicit<LocalStep> {
        let p = params_for(scene);
        Implicit::new(p, local(scene, &p), forcing, straight(p.beads))
    }

    fn small() -> Scene {
        Scene::from_json(
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4,
                "beads": 15, "steps_per_cycle": 50}"#,
        )
        .unwrap()
    }

    #[test]
    fn a_straight_filament_with_zero_drive_stays_still() {
        let scene = small();
        for forcing in drives(0.0, 0.0, scene.omega()) {
            let mut sim = implicit_at(&scene, forcing);
            let (moved, work) = drift_and_work(&mut sim, scene.steps_per_cycle());
            assert!(moved < 1e-12, "{forcing:?}: moved {moved:e}");
            assert!(work < 1e-12, "{forcing:?}: work {work:e}");
            assert!(sim.drive_force().abs() < 1e-12, "{forcing:?}");
        }
    }

    /// Module docs: every link length holds to ~1e-11 relative, and the
    /// heave drive puts bead 0 at y_0 = h0 sin(omega t), at every step.
    #[test]
    fn links_and_the_heave_hold_at_every_step() {
        let scene = Scene::from_json(
            r#"{"drive": {"kind": "heave", "amplitude": 0.3}, "sp": 6,
                "beads": 25, "steps_per_cycle": 60}"#,
        )
        .unwrap();
        for forcing in drives(0.3, 8.0, scene.omega()) {
            let mut sim = implicit_at(&scene, forcing);
            let steps = 2 * scene.steps_per_cycle();
            let e = excursion(&mut sim, forcing, scene.link_length(), steps);
            let label = format!(
                "{forcing:?}: link error {:e}, y_0 off by {:e}, beads up to {}",
                e.link_error, e.heave_error, e.max_y
            );
            assert!(e.link_error < 1e-10, "{label}");
            assert!(e.heave_error < 1e-12, "{label}");
            assert!(e.max_y > 0.01, "{label}");
        }
    }

    /// A larger amplitude from the next step on: the drive force follows.
    #[test]
    fn set_forcing_takes_effect_from_the_next_step() {
        let scene = small();
        let omega = scene.omega();
        let mut a = implicit_at(&scene, Forcing::Torque { b: 1.0, omega });
        let mut b = implicit_at(&scene, Forcing::Torque { b: 1.0, omega });
        for _ in 0..scene.steps_per_cycle() / 4 {
            a.step().unwrap();
            b.step().unwrap();
        }
        assert_eq!(a.positions(), b.positions());
        b.set_forcing(Forcing::Torque { b: 2.0, omega });
        assert_eq!(b.drive_force(), 2.0 * a.drive_force());
        a.step().unwrap();
        b.step().unwrap();
        let differ = a
            .positions()
            .iter()
            .zip(b.positions())
            .any(|(x, y)| (x - y).abs() > 1e-6);
        assert!(differ, "the new torque moved nothing");
    }
}
