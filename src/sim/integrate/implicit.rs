//! The default integrator: linearly implicit BDF2 with exact link constraints.
//!
//! Each step solves, for the new positions r and link tensions lambda,
//!
//!   Z* (a0 r + a1 r^n + a2 r^{n-1}) / dt = -K r + F_T(t) r + G(r)^T lambda + e_y0 mu
//!   g_l(r) = (|r_{l+1} - r_l|^2 - dl^2) / (2 dl) = 0      for every link l
//!   y_0 = h0 sin(omega t)                                  (heave only)
//!
//! with BDF2 coefficients (a0, a1, a2) = (3/2, -2, 1/2) (BDF1 on the first
//! step). K is the constant bending stiffness of the quadratic form that
//! equals the paper's energy on the constraint manifold (docs/model.md,
//! "The discrete model"), F_T the torque couple, which is linear in r on the manifold
//! (`forces::add_torque_couple`). The only frozen nonlinearity is the drag
//! tensor Z*, taken at the extrapolated state 2 r^n - r^{n-1}: a second-order
//! IMEX split, so the scheme is second order in dt, and it is A-stable with
//! stiff decay for the bending modes, so the step is set by accuracy alone.
//!
//! The heave's drive force mu enters bead 0's y equation alone, so that
//! equation only gives mu: the system solved takes the drive's y_0 in its
//! place, and mu follows from bead 0's y force balance once the positions
//! and tensions are found (`heave_force`).
//!
//! The nonlinear system is solved by simplified Newton from the positions
//! extrapolated by the cubic through the last four states (tensions
//! linearly through the last two), with the Jacobian factorised
//! once per step at that start (see `solve`); a step whose iteration fails is
//! split in two. Unknowns are interleaved bead by bead,
//! `x_0, y_0, lambda_0, x_1, y_1, lambda_1, ..., x_{n-1}, y_{n-1}`, so
//! the saddle-point Jacobian is banded with kl = ku = 6 and one step costs
//! O(n). The constraint rows and tension columns are scaled by the
//! positions' diagonal scale (`tension_scale`), which balances the saddle
//! point so that its diagonal pivots pass the band LU's threshold and it
//! is factorised without row swaps (`banded`, "Pivoting strategy").
//! Newton stops when the remaining error is below 1e-11 dl, so every link
//! length holds to ~1e-11 relative. The start only sets where Newton begins:
//! the frozen drag stays at the linear predictor, so the scheme is unchanged.

use crate::sim::banded::{BandLu, BandMatrix};
use crate::sim::error::SimError;
use crate::sim::filament::wrap_angle;
use crate::sim::filament::{bead_count, link};
use crate::sim::forces::{
    add_quadratic_bending_force, add_torque_couple, apply_drag, drag_tensor,
    for_each_bending_entry, Drag,
};
use crate::sim::integrate::{check_state, Forcing, Integrator, Params};

/// Half-bandwidth of the interleaved saddle-point Jacobian.
const BAND: usize = 6;
/// Newton stops when the remaining position error is below this fraction
/// of dl, so link lengths hold to ~1e-11 relative. 1e-10 would save a
/// correction on some coarse steps only (5 % of a run with its error
/// estimate), and moves the estimate's small differences (its space part)
/// by 3e-6 relative.
const NEWTON_TOL: f64 = 1e-11;
const MAX_NEWTON: usize = 16;
/// A step whose Newton iteration fails is halved at most this many times.
const MAX_SPLITS: usize = 8;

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

/// Adds c Z_i, bead i's drag over the step, to the top-left 2 x 2 of a
/// Jacobian block that starts at bead i's x.
fn add_drag_block<const M: usize>(b: &mut [[f64; M]; M], c: f64, zi: &Drag) {
    b[0][0] += c * zi[0];
    b[0][1] += c * zi[1];
    b[1][0] += c * zi[1];
    b[1][1] += c * zi[2];
}

pub struct Implicit {
    p: Params,
    forcing: Forcing,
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
    /// The heave's drive force at the current state.
    mu: f64,
    step_index: u64,
    /// Time of the current state (between steps while a step is split).
    t_now: f64,
    /// Constant part of the Jacobian: the bending stiffness (a heave's
    /// bead-0 y row is replaced by the drive's in `factor_jacobian`).
    base: BandMatrix,
    lu: BandLu,
    drag: Vec<Drag>,
    /// a1 r^n + a2 r^{n-1}.
    history: Vec<f64>,
    z: Vec<f64>,
    resid: Vec<f64>,
    r_new: Vec<f64>,
    /// Bending and couple forces at `r_new`.
    force: Vec<f64>,
    newton_iterations: u64,
    factorizations: u64,
    /// End time of the step being solved.
    t_target: f64,
}

impl Implicit {
    pub fn new(p: Params, forcing: Forcing, r0: Vec<f64>) -> Self {
        let n = p.beads;
        let size = 3 * n - 1;
        let mut base = BandMatrix::zeros(size, BAND, BAND);
        let scale = p.bending / (p.dl * p.dl);
        for_each_bending_entry(n, scale, |i, j, v| {
            base.add(3 * i, 3 * j, v);
            base.add(3 * i + 1, 3 * j + 1, v);
        });
        Implicit {
            p,
            forcing,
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
            step_index: 0,
            t_now: 0.0,
            base,
            lu: BandLu::new(size, BAND, BAND),
            drag: vec![[0.0; 3]; n],
            history: vec![0.0; 2 * n],
            z: vec![0.0; size],
            resid: vec![0.0; size],
            r_new: vec![0.0; 2 * n],
            force: vec![0.0; 2 * n],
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
        let n = self.p.beads;
        let (_, a1, a2) = self.coef;
        let w = self.h_prev.map_or(0.0, |hp| self.h / hp);
        let states = self.r.iter().zip(&self.r_prev);
        let out = self.r_new.iter_mut().zip(self.history.iter_mut());
        for ((r, r1), (pred, hist)) in states.zip(out) {
            // Linear extrapolation: second-order predictor for the frozen drag.
            *pred = r + w * (r - r1);
            *hist = a1 * r + a2 * r1;
        }
        for i in 0..n {
            let w = if i == 0 || i == n - 1 {
                self.p.end_drag
            } else {
                1.0
            };
            self.drag[i] = drag_tensor(&self.r_new, i, w * self.p.zeta_par, w * self.p.zeta_perp);
        }
        self.newton_start();
    }

    /// The unknowns Newton starts from. Positions: the cubic through the
    /// last four states (through as many as there are, r0 included, until
    /// then); its error is O(h^4), two orders below the predictor's, so
    /// Newton needs one or two corrections fewer. Tensions:
    /// linear through the last two solved values (the last one until there
    /// are two; zero on the first step).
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
        self.gather_positions();
    }

    /// Jacobian of the residual at the current unknowns, factorised: the
    /// constant `base` plus what the drag, tensions, link directions and
    /// couple add, added straight into the factorisation's workspace. The
    /// constraint rows and tension columns are scaled by `tension_scale`.
    fn factor_jacobian(&mut self, t: f64) -> Result<(), SimError> {
        let (n, dl) = (self.p.beads, self.p.dl);
        let c = self.coef.0 / self.h;
        let sigma = self.tension_scale();
        let heave = self.forcing.is_heave();
        let ct = match self.forcing {
            Forcing::Torque { .. } => Some(self.forcing.torque(t) / (dl * dl)),
            Forcing::Heave { .. } => None,
        };
        let (drag, r, z) = (&self.drag, &self.r_new, &self.z);
        self.factorizations += 1;
        self.lu
            .factor_with(&self.base, move |jac| {
                // Link l's block: x_l, y_l, lambda_l, x_{l+1}, y_{l+1}, with
                // bead l's drag; the last bead's drag on its own.
                for (l, zl) in drag[..n - 1].iter().enumerate() {
                    let k = 3 * l;
                    let mut b = [[0.0; 5]; 5];
                    add_drag_block(&mut b, c, zl);
                    let d = link(r, l);
                    let lam = z[k + 2] / dl;
                    for (a, da) in d.iter().enumerate() {
                        // -lambda_l H_l, H_l = (1/dl) [[I, -I], [-I, I]].
                        b[a][a] -= lam;
                        b[a][3 + a] += lam;
                        b[3 + a][a] += lam;
                        b[3 + a][3 + a] -= lam;
                        let g = sigma * da / dl;
                        // Force rows: -G^T; constraint row: G.
                        b[a][2] += g;
                        b[3 + a][2] -= g;
                        b[2][a] -= g;
                        b[2][3 + a] += g;
                    }
                    jac.add_square(k, &b);
                }
                let mut b = [[0.0; 2]; 2];
                add_drag_block(&mut b, c, &drag[n - 1]);
                jac.add_square(3 * (n - 1), &b);
                if let Some(ct) = ct {
                    let (k0, k1) = (0, 3);
                    // The couple force is F_T r with blocks [[cJ, -cJ], [-cJ, cJ]],
                    // J = [[0, -1], [1, 0]]; the residual carries -F_T r.
                    for (row, col, sign) in
                        [(k0, k0, 1.0), (k0, k1, -1.0), (k1, k0, -1.0), (k1, k1, 1.0)]
                    {
                        jac.add(row, col + 1, sign * ct);
                        jac.add(row + 1, col, -sign * ct);
                    }
                }
                if heave {
                    // Bead 0's y row is the drive, sigma (y_0 - h0 sin(omega t)),
                    // at the scale of the rows around it.
                    jac.set_diagonal_row(1, sigma);
                }
            })
            .map_err(|_| SimError::Singular { t })
    }

    /// Scale of the constraint rows and tension columns: the positions'
    /// diagonal, drag over the step plus bending. A tension pivot is then
    /// about `sigma^2 / diagonal` against `sigma` below it, so the diagonal
    /// passes the factorisation's threshold without row swaps. It depends
    /// on the step only, so the Jacobian and the corrections agree on it.
    fn tension_scale(&self) -> f64 {
        let p = &self.p;
        self.coef.0 / self.h * p.zeta_perp + 6.0 * p.bending / (p.dl * p.dl)
    }

    /// Residual of the step equations at the current unknowns.
    fn residual(&mut self, t: f64) {
        self.gather_positions();
        let (n, dl) = (self.p.beads, self.p.dl);
        let a0 = self.coef.0;
        let inv_dt = 1.0 / self.h;
        let f = &mut self.force;
        f.iter_mut().for_each(|v| *v = 0.0);
        add_quadratic_bending_force(&self.r_new, self.p.bending / (dl * dl), f);
        if let Forcing::Torque { .. } = self.forcing {
            add_torque_couple(&self.r_new, self.forcing.torque(t), dl, f);
        }
        let (r, z, res) = (&self.r_new, &self.z, &mut self.resid);
        let beads = r.chunks_exact(2).zip(self.history.chunks_exact(2));
        let forces = self.drag.iter().zip(f.chunks_exact(2));
        for (((ri, hi), (zi, fi)), out) in beads.zip(forces).zip(res.chunks_mut(3)) {
            let v = [(a0 * ri[0] + hi[0]) * inv_dt, (a0 * ri[1] + hi[1]) * inv_dt];
            let zv = apply_drag(zi, v);
            out[0] = zv[0] - fi[0];
            out[1] = zv[1] - fi[1];
        }
        for l in 0..n - 1 {
            // Bead l's and bead l + 1's entries: x, y, lambda_l, x, y.
            let (rl, out) = (&r[2 * l..2 * l + 4], &mut res[3 * l..3 * l + 5]);
            let d = link(rl, 0);
            let lam = z[3 * l + 2] / dl;
            // -(G^T lambda): grad_{r_l} g_l = -d / dl, grad_{r_{l+1}} g_l = d / dl.
            out[0] += lam * d[0];
            out[1] += lam * d[1];
            out[3] -= lam * d[0];
            out[4] -= lam * d[1];
            out[2] = (d[0] * d[0] + d[1] * d[1] - dl * dl) / (2.0 * dl);
        }
        if self.forcing.is_heave() {
            res[1] = z[1] - self.forcing.heave_y(t);
        }
    }

    /// The heave's drive force at the new positions and tensions: what
    /// bead 0's y force balance lacks. That balance is `residual`'s bead-0
    /// y row before the drive replaces it (drag, bending, tension), and the
    /// two must change together.
    fn heave_force(&self) -> f64 {
        let (r, dl) = (&self.r_new, self.p.dl);
        let a0 = self.coef.0;
        let v = [
            (a0 * r[0] + self.history[0]) / self.h,
            (a0 * r[1] + self.history[1]) / self.h,
        ];
        let drag_y = apply_drag(&self.drag[0], v)[1];
        // Bead 0's share of the second difference at bead 1 (docs/model.md).
        let bending_y = if self.p.beads > 2 {
            -self.p.bending / (dl * dl) * (r[1] - 2.0 * r[3] + r[5])
        } else {
            0.0
        };
        let tension_y = self.z[2] / dl * link(r, 0)[1];
        drag_y - bending_y + tension_y
    }

    /// Simplified Newton for the step's unknowns. The Jacobian is factorised
    /// at the start of every step (at the extrapolated start, see
    /// `newton_start`), and again within the step when the contraction factor
    /// theta = |d_k| / |d_{k-1}| exceeds 0.2 or after four iterations. Fresh
    /// at that start, it contracts by 1e-5 to 1e-3 per iteration, so Newton
    /// mostly stops after the second correction; kept from the step before,
    /// it contracts by only 5e-3 to 3e-2, and the extra corrections cost more
    /// than the factorisation they save. The iteration stops when the
    /// estimated remaining error theta / (1 - theta) |d_k| (Hairer and
    /// Wanner's criterion) or the correction itself is below tolerance.
    fn solve(&mut self, t: f64) -> Result<(), SimError> {
        self.factor_jacobian(t)?;
        let mut fresh = true;
        let tol = NEWTON_TOL * self.p.dl;
        let mut last = f64::INFINITY;
        let mut since_factor = 0;
        for _ in 1..=MAX_NEWTON {
            let step = self.newton_update();
            self.newton_iterations += 1;
            since_factor += 1;
            if !step.is_finite() {
                return Err(SimError::NonFinite { t, bead: 0 });
            }
            // theta is unknown after the first correction: assume 1 (keep going).
            let theta = if last.is_finite() { step / last } else { 1.0 };
            if step < tol || (theta < 1.0 && theta / (1.0 - theta) * step < tol) {
                self.gather_positions();
                return Ok(());
            }
            if (last.is_finite() && theta > 0.2) || since_factor >= 4 {
                if fresh && since_factor == 1 && theta > 1.0 {
                    // A fresh Jacobian that diverges at once: give up on this step.
                    break;
                }
                self.gather_positions();
                self.factor_jacobian(t)?;
                fresh = true;
                since_factor = 0;
            }
            last = step;
        }
        Err(SimError::NoConvergence {
            t,
            iterations: MAX_NEWTON,
            residual: last,
        })
    }

    /// One Newton correction with the current factors; returns the largest
    /// position correction.
    fn newton_update(&mut self) -> f64 {
        let t = self.t_target;
        self.residual(t);
        let mut delta = std::mem::take(&mut self.resid);
        let sigma = self.tension_scale();
        for bead in delta.chunks_mut(3) {
            bead[0] = -bead[0];
            bead[1] = -bead[1];
            if let Some(tension) = bead.get_mut(2) {
                *tension *= -sigma;
            }
        }
        if self.forcing.is_heave() {
            delta[1] *= sigma;
        }
        self.lu.solve_in_place(&mut delta);
        // Apply the correction and find its largest position component
        // (x and y of each bead).
        let mut step = 0.0f64;
        for (zk, dk) in self.z.chunks_mut(3).zip(delta.chunks_mut(3)) {
            zk[0] += dk[0];
            zk[1] += dk[1];
            step = step.max(dk[0].abs()).max(dk[1].abs());
            if let (Some(z), Some(tension)) = (zk.get_mut(2), dk.get_mut(2)) {
                *tension *= sigma;
                *z += *tension;
            }
        }
        self.resid = delta;
        step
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
}

impl Implicit {
    /// One attempt at a step of length h ending at t; on success the state
    /// moves on and the drive's work over the step is returned.
    fn attempt(&mut self, t: f64, h: f64) -> Result<f64, SimError> {
        let force_before = self.drive_force_now();
        let q_before = self.drive_coordinate(&self.r);
        self.set_step(h);
        self.prepare();
        self.t_target = t;
        self.solve(t)?;
        check_state(&self.r_new, self.p.dl, t)?;
        if self.forcing.is_heave() {
            self.mu = self.heave_force();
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

impl Integrator for Implicit {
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
    use crate::sim::filament::{max_link_error, straight};
    use crate::sim::integrate::testing::{drift_and_work, drives, excursion};
    use crate::sim::model::Scene;
    use crate::sim::run::params_for;

    /// The integrator of a spec's scene from the straight start, and the
    /// scene's step count per cycle.
    fn implicit(spec: &str, heave: bool) -> (Implicit, u64) {
        let scene = Scene::from_json(spec).unwrap();
        let omega = scene.omega();
        let forcing = if heave {
            Forcing::Heave { h0: 0.1, omega }
        } else {
            Forcing::Torque { b: 2.0, omega }
        };
        let p = params_for(&scene);
        let steps = (scene.period() / p.dt).round() as u64;
        (Implicit::new(p, forcing, straight(p.beads)), steps)
    }

    #[test]
    fn the_jacobian_band_has_a_compiled_kernel() {
        let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 10}"#;
        assert!(implicit(spec, true).0.lu.is_compiled());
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
    fn implicit_at(scene: &Scene, forcing: Forcing) -> Implicit {
        let p = params_for(scene);
        Implicit::new(p, forcing, straight(p.beads))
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
