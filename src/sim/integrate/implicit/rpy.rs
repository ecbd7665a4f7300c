//! The implicit step under RPY hydrodynamics: a dense system in the
//! mobility form.
//!
//! The bead velocities are v = M* F, with M* the RPY mobility at the
//! predictor and F the total force on every bead: bending -K r, the couple
//! F_T(t) r, the tensions G(r)^T lambda and, for a heave, the drive force
//! mu on bead 0 in y. Since M* couples every bead to every other, mu is an
//! unknown of the system (the last) beside the positions and the tensions,
//! with the drive's y_0 as its equation:
//!
//!   v - M* F(r, lambda, mu) = 0,   g(r) = 0,   y_0 = h0 sin(omega t).
//!
//! The mobility form needs no inverse of M* (a resistance form would
//! factorise M* every step). The Jacobian, [[c I - M* dF/dr, -M* G^T,
//! -M* e], [G, 0, 0], [e^T, 0, 0]] with c = a0 / dt, is dense; dF/dr is
//! banded, so M* dF/dr costs O(n^2). It is factorised by LU with partial
//! pivoting (faer), and its factors are kept from step to step: the shape
//! dependence of M* is not stiff, and an old Jacobian only slows Newton's
//! contraction, which [`Refactor`] watches. Unknowns are kept in blocks,
//! positions (2n), tensions (n - 1), then mu, and mapped from the
//! integrator's interleaved order.

use super::{Refactor, Step, StepLaw};
use crate::sim::drag::Rpy;
use crate::sim::error::SimError;
use crate::sim::filament::link;
use crate::sim::forces::{add_quadratic_bending_force, add_torque_couple, for_each_bending_entry};
use crate::sim::integrate::{Forcing, Params};
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::Mat;

/// The RPY law's step system: the frozen mobility, the Jacobian's factors.
pub struct RpyStep {
    law: Rpy,
    n: usize,
    /// Whether the heave's drive force is the system's last unknown.
    heave: bool,
    /// The mobility at the predictor, 2n x 2n, column-major.
    mobility: Vec<f64>,
    /// The total force on the beads and the residual, both in blocks.
    force: Vec<f64>,
    resid: Vec<f64>,
    lu: Option<PartialPivLu<f64>>,
}

impl RpyStep {
    pub fn new(law: Rpy, p: &Params, forcing: &Forcing) -> RpyStep {
        let n = p.beads;
        let heave = forcing.is_heave();
        RpyStep {
            law,
            n,
            heave,
            mobility: vec![0.0; 4 * n * n],
            force: vec![0.0; 2 * n],
            resid: vec![0.0; 3 * n - 1 + usize::from(heave)],
            lu: None,
        }
    }

    /// The system's order: positions, tensions, and mu for a heave.
    fn size(&self) -> usize {
        3 * self.n - 1 + usize::from(self.heave)
    }

    /// Index of an interleaved unknown (`z`) in the block order.
    fn block_index(&self, k: usize) -> usize {
        let n = self.n;
        match (k / 3, k % 3) {
            (bead, c) if bead < n && c < 2 => 2 * bead + c,
            (link, _) if link < n - 1 => 2 * n + link,
            _ => 3 * n - 1,
        }
    }

    /// The total force on the beads at positions `r` and unknowns `z`.
    fn total_force(&mut self, s: &Step, z: &[f64], r: &[f64]) {
        let (n, dl) = (self.n, s.p.dl);
        let f = &mut self.force;
        f.iter_mut().for_each(|v| *v = 0.0);
        add_quadratic_bending_force(r, s.p.bending / (dl * dl), f);
        if let Forcing::Torque { .. } = s.forcing {
            add_torque_couple(r, s.forcing.torque(s.t), dl, f);
        }
        for l in 0..n - 1 {
            // The tension's pair of forces along the link, the local law's
            // sign: -(lambda / dl) d on bead l, +(lambda / dl) d on l + 1.
            let (d, lam) = (link(r, l), z[3 * l + 2] / dl);
            for a in 0..2 {
                f[2 * l + a] -= lam * d[a];
                f[2 * l + 2 + a] += lam * d[a];
            }
        }
        if self.heave {
            f[1] += z[3 * n - 1];
        }
    }

    /// Residual in block order: v - M F, the link constraints, the drive.
    fn residual(&mut self, s: &Step, z: &[f64], r: &[f64]) {
        self.total_force(s, z, r);
        let (n, dl, size) = (self.n, s.p.dl, 2 * self.n);
        let (a0, inv_dt) = (s.coef.0, 1.0 / s.h);
        let res = &mut self.resid;
        for (q, out) in res[..size].iter_mut().enumerate() {
            *out = (a0 * r[q] + s.history[q]) * inv_dt;
        }
        for (j, fj) in self.force.iter().enumerate() {
            let column = &self.mobility[j * size..(j + 1) * size];
            for (out, m) in res[..size].iter_mut().zip(column) {
                *out -= m * fj;
            }
        }
        for l in 0..n - 1 {
            let d = link(r, l);
            res[size + l] = (d[0] * d[0] + d[1] * d[1] - dl * dl) / (2.0 * dl);
        }
        if self.heave {
            res[3 * n - 1] = r[1] - s.forcing.heave_y(s.t);
        }
    }

    /// The entries (row, column, value) of dF/dr, the total force's
    /// derivative in the positions: -K, the couple's, the tensions'.
    fn force_jacobian(&self, s: &Step, z: &[f64], mut add: impl FnMut(usize, usize, f64)) {
        let (n, dl) = (self.n, s.p.dl);
        for_each_bending_entry(n, s.p.bending / (dl * dl), |i, j, v| {
            add(2 * i, 2 * j, -v);
            add(2 * i + 1, 2 * j + 1, -v);
        });
        if let Forcing::Torque { .. } = s.forcing {
            // The couple is (T / dl^2) J d on bead 1 and minus it on bead
            // 0, d = r_1 - r_0, J the +90 degree rotation.
            let c = s.forcing.torque(s.t) / (dl * dl);
            for (bead, sign) in [(0, -1.0), (1, 1.0)] {
                for (at, ds) in [(0, -1.0), (1, 1.0)] {
                    let k = sign * ds * c;
                    add(2 * bead, 2 * at + 1, -k);
                    add(2 * bead + 1, 2 * at, k);
                }
            }
        }
        for l in 0..n - 1 {
            let lam = z[3 * l + 2] / dl;
            for a in 0..2 {
                let (i, j) = (2 * l + a, 2 * l + 2 + a);
                add(i, i, lam);
                add(i, j, -lam);
                add(j, i, -lam);
                add(j, j, lam);
            }
        }
    }

    /// Scale of the constraint rows and of the tension and drive-force
    /// columns: the positions' diagonal, c + M_ii 6 A / dl^2. A tension's
    /// pivot is about the Schur complement G (M dF/dr)^-1 M G^T ~ dl^3
    /// unscaled, against the positions' ~ M A / dl^2; scaled on both sides
    /// it is about the positions' pivot, and the factorisation loses no
    /// digits to the disparity (a plain check of the pivots' spread would
    /// find the system singular from 321 beads on).
    fn scale(&self, s: &Step) -> f64 {
        let p = s.p;
        s.coef.0 / s.h + self.law.self_mobility() * 6.0 * p.bending / (p.dl * p.dl)
    }

    /// The Jacobian in block order, the constraint rows and the tension and
    /// drive-force columns scaled by [`RpyStep::scale`].
    fn jacobian(&self, s: &Step, z: &[f64], r: &[f64]) -> Mat<f64> {
        let (n, dl, size) = (self.n, s.p.dl, 2 * self.n);
        let sigma = self.scale(s);
        let m = &self.mobility;
        let mut jac = Mat::<f64>::zeros(self.size(), self.size());
        let c = s.coef.0 / s.h;
        for q in 0..size {
            jac[(q, q)] = c;
        }
        // c I - M dF/dr: each entry (i, j, v) of dF/dr takes v M[:, i] off
        // column j.
        self.force_jacobian(s, z, |i, j, v| {
            let column = &m[i * size..(i + 1) * size];
            for (q, mq) in column.iter().enumerate() {
                jac[(q, j)] -= v * mq;
            }
        });
        for l in 0..n - 1 {
            let d = link(r, l);
            // dF/d lambda_l: -d / dl on bead l, +d / dl on bead l + 1; the
            // constraint's gradient has the same entries.
            for a in 0..2 {
                let g = sigma * d[a] / dl;
                for (bead, sign) in [(l, -1.0), (l + 1, 1.0)] {
                    let col = &m[(2 * bead + a) * size..(2 * bead + a + 1) * size];
                    for (q, mq) in col.iter().enumerate() {
                        jac[(q, size + l)] -= sign * g * mq;
                    }
                    jac[(size + l, 2 * bead + a)] = sign * g;
                }
            }
        }
        if self.heave {
            let mu = 3 * n - 1;
            for (q, mq) in m[size..2 * size].iter().enumerate() {
                jac[(q, mu)] = -sigma * mq;
            }
            jac[(mu, 1)] = sigma;
        }
        jac
    }
}

impl StepLaw for RpyStep {
    fn refactor(&self) -> Refactor {
        Refactor {
            each_step: false,
            theta: 0.3,
            most_since: 8,
        }
    }

    fn solves_drive_force(&self) -> bool {
        true
    }

    fn freeze(&mut self, predicted: &[f64]) {
        self.law.fill(predicted, &mut self.mobility);
    }

    fn factor(&mut self, s: &Step, z: &[f64], r: &[f64]) -> Result<(), SimError> {
        let lu = PartialPivLu::new(self.jacobian(s, z, r).as_ref());
        let u = lu.U();
        let pivots = (0..u.nrows()).map(|k| u[(k, k)].abs());
        let largest = pivots.clone().fold(0.0, f64::max);
        let smallest = pivots.fold(f64::INFINITY, f64::min);
        if !largest.is_finite() || smallest <= 1e-14 * largest {
            self.lu = None;
            return Err(SimError::Singular { t: s.t });
        }
        self.lu = Some(lu);
        Ok(())
    }

    fn correct(&mut self, s: &Step, z: &mut [f64], r: &[f64]) -> f64 {
        self.residual(s, z, r);
        let Some(lu) = self.lu.as_ref() else {
            return f64::NAN;
        };
        // Rows and columns past the positions are scaled (`jacobian`).
        let (size, sigma) = (2 * self.n, self.scale(s));
        let scaled = |i: usize| if i < size { 1.0 } else { sigma };
        let mut delta = Mat::<f64>::from_fn(self.size(), 1, |i, _| -scaled(i) * self.resid[i]);
        lu.solve_in_place(delta.as_mut());
        let mut step = 0.0f64;
        for (k, zk) in z.iter_mut().enumerate() {
            let i = self.block_index(k);
            let d = scaled(i) * delta[(i, 0)];
            *zk += d;
            if i < size {
                step = step.max(d.abs());
            }
        }
        step
    }

    fn drive_force(&self, _s: &Step, z: &[f64], _r: &[f64]) -> f64 {
        z[3 * self.n - 1]
    }
}
