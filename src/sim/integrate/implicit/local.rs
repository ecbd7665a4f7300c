//! The implicit step under local drag: a banded saddle point.
//!
//! In the resistance form the step's force balance is
//! Z* v = -K r + F_T(t) r + G(r)^T lambda (+ e_y0 mu for a heave), with Z*
//! the per-bead drag tensors at the predictor. The heave's drive force mu
//! enters bead 0's y equation alone, so that equation only gives mu: the
//! system solved takes the drive's y_0 in its place, and mu follows from
//! bead 0's y force balance once the positions and tensions are found
//! (`drive_force`).
//!
//! Unknowns are interleaved bead by bead, `x_0, y_0, lambda_0, x_1, ...`,
//! so the Jacobian is banded with kl = ku = 6 and one factorisation costs
//! O(n). The constraint rows and tension columns are scaled by the
//! positions' diagonal scale (`tension_scale`), which balances the saddle
//! point so that its diagonal pivots pass the band LU's threshold and it
//! is factorised without row swaps (`banded`, "Pivoting strategy"). A
//! fresh Jacobian at each step's start contracts by 1e-5 to 1e-3 per
//! iteration, so Newton mostly stops after the second correction; kept
//! from the step before it contracts by only 5e-3 to 3e-2, and the extra
//! corrections cost more than the factorisation they save: this law
//! refactorises every step ([`Refactor`]).

use super::{Refactor, Step, StepLaw, BAND};
use crate::sim::banded::{BandLu, BandMatrix};
use crate::sim::drag::local::{apply_drag, Drag};
use crate::sim::drag::LocalDrag;
use crate::sim::error::SimError;
use crate::sim::filament::link;
use crate::sim::forces::{add_quadratic_bending_force, add_torque_couple, for_each_bending_entry};
use crate::sim::integrate::{Forcing, Params};

/// Adds c Z_i, bead i's drag over the step, to the top-left 2 x 2 of a
/// Jacobian block that starts at bead i's x.
fn add_drag_block<const M: usize>(b: &mut [[f64; M]; M], c: f64, zi: &Drag) {
    b[0][0] += c * zi[0];
    b[0][1] += c * zi[1];
    b[1][0] += c * zi[1];
    b[1][1] += c * zi[2];
}

/// The local law's step system: the frozen drag tensors and the band LU.
pub struct LocalStep {
    law: LocalDrag,
    /// Constant part of the Jacobian: the bending stiffness (a heave's
    /// bead-0 y row is replaced by the drive's in `factor`).
    base: BandMatrix,
    lu: BandLu,
    drag: Vec<Drag>,
    resid: Vec<f64>,
    /// Bending and couple forces at the current positions.
    force: Vec<f64>,
}

impl LocalStep {
    pub fn new(law: LocalDrag, p: &Params) -> LocalStep {
        let n = p.beads;
        let size = 3 * n - 1;
        let mut base = BandMatrix::zeros(size, BAND, BAND);
        let scale = p.bending / (p.dl * p.dl);
        for_each_bending_entry(n, scale, |i, j, v| {
            base.add(3 * i, 3 * j, v);
            base.add(3 * i + 1, 3 * j + 1, v);
        });
        LocalStep {
            law,
            base,
            lu: BandLu::new(size, BAND, BAND),
            drag: vec![[0.0; 3]; n],
            resid: vec![0.0; size],
            force: vec![0.0; 2 * n],
        }
    }

    #[cfg(test)]
    pub fn is_compiled(&self) -> bool {
        self.lu.is_compiled()
    }

    /// Scale of the constraint rows and tension columns: the positions'
    /// diagonal, drag over the step plus bending. A tension pivot is then
    /// about `sigma^2 / diagonal` against `sigma` below it, so the diagonal
    /// passes the factorisation's threshold without row swaps. It depends
    /// on the step only, so the Jacobian and the corrections agree on it.
    fn tension_scale(&self, s: &Step) -> f64 {
        let p = s.p;
        s.coef.0 / s.h * self.law.zeta_perp + 6.0 * p.bending / (p.dl * p.dl)
    }

    /// Residual of the step equations at the unknowns `z` (positions `r`).
    fn residual(&mut self, s: &Step, z: &[f64], r: &[f64]) {
        let (n, dl) = (s.p.beads, s.p.dl);
        let a0 = s.coef.0;
        let inv_dt = 1.0 / s.h;
        let f = &mut self.force;
        f.iter_mut().for_each(|v| *v = 0.0);
        add_quadratic_bending_force(r, s.p.bending / (dl * dl), f);
        if let Forcing::Torque { .. } = s.forcing {
            add_torque_couple(r, s.forcing.torque(s.t), dl, f);
        }
        let res = &mut self.resid;
        let beads = r.chunks_exact(2).zip(s.history.chunks_exact(2));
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
        if s.forcing.is_heave() {
            res[1] = z[1] - s.forcing.heave_y(s.t);
        }
    }
}

impl StepLaw for LocalStep {
    fn refactor(&self) -> Refactor {
        Refactor {
            each_step: true,
            theta: 0.2,
            most_since: 4,
        }
    }

    fn solves_drive_force(&self) -> bool {
        false
    }

    fn freeze(&mut self, predicted: &[f64]) {
        for (i, d) in self.drag.iter_mut().enumerate() {
            *d = self.law.tensor(predicted, i);
        }
    }

    /// The constant `base` plus what the drag, tensions, link directions
    /// and couple add, added straight into the factorisation's workspace.
    fn factor(&mut self, s: &Step, z: &[f64], r: &[f64]) -> Result<(), SimError> {
        let (n, dl) = (s.p.beads, s.p.dl);
        let c = s.coef.0 / s.h;
        let sigma = self.tension_scale(s);
        let heave = s.forcing.is_heave();
        let ct = match s.forcing {
            Forcing::Torque { .. } => Some(s.forcing.torque(s.t) / (dl * dl)),
            Forcing::Heave { .. } => None,
        };
        let drag = &self.drag;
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
            .map_err(|_| SimError::Singular { t: s.t })
    }

    fn correct(&mut self, s: &Step, z: &mut [f64], r: &[f64]) -> f64 {
        self.residual(s, z, r);
        let mut delta = std::mem::take(&mut self.resid);
        let sigma = self.tension_scale(s);
        for bead in delta.chunks_mut(3) {
            bead[0] = -bead[0];
            bead[1] = -bead[1];
            if let Some(tension) = bead.get_mut(2) {
                *tension *= -sigma;
            }
        }
        if s.forcing.is_heave() {
            delta[1] *= sigma;
        }
        self.lu.solve_in_place(&mut delta);
        // Apply the correction and find its largest position component
        // (x and y of each bead).
        let mut step = 0.0f64;
        for (zk, dk) in z.chunks_mut(3).zip(delta.chunks_mut(3)) {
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

    /// What bead 0's y force balance lacks at the new positions and
    /// tensions. That balance is `residual`'s bead-0 y row before the drive
    /// replaces it (drag, bending, tension), and the two must change
    /// together.
    fn drive_force(&self, s: &Step, z: &[f64], r: &[f64]) -> f64 {
        let dl = s.p.dl;
        let a0 = s.coef.0;
        let v = [
            (a0 * r[0] + s.history[0]) / s.h,
            (a0 * r[1] + s.history[1]) / s.h,
        ];
        let drag_y = apply_drag(&self.drag[0], v)[1];
        // Bead 0's share of the second difference at bead 1 (docs/model.md).
        let bending_y = if s.p.beads > 2 {
            -s.p.bending / (dl * dl) * (r[1] - 2.0 * r[3] + r[5])
        } else {
            0.0
        };
        let tension_y = z[2] / dl * link(r, 0)[1];
        drag_y - bending_y + tension_y
    }
}
