//! Forces on the beads: bending and the torque couple (the drag law is in
//! `crate::sim::drag`).
//!
//! Bending (docs/model.md, "The discrete model"). The paper's energy is
//! U = A sum_i (1 - cos theta_i) over the interior beads, A = (n - 1/2) k / L.
//! With unit link vectors, 1 - cos theta_i = |t_i - t_{i-1}|^2 / 2, so on the
//! constraint manifold (every link of length dl) it equals the quadratic form
//! E_q = (A / 2 dl^2) sum_i |r_{i+1} - 2 r_i + r_{i-1}|^2. Energies that agree
//! on the manifold have gradients differing only along the constraint
//! normals, which the link tensions absorb: the constrained dynamics are the
//! same. The implicit integrator uses E_q (a constant pentadiagonal
//! stiffness, K = (A / dl^2) D^T D with D the second difference); the
//! paper's integrator uses the exact cosine form.

use crate::sim::filament::{bead_count, link};

/// Calls `f(i, j, value)` for every nonzero entry of the bead-level
/// stiffness K = scale * D^T D (the same value applies to x and to y).
/// D has rows [1, -2, 1] at beads (j - 1, j, j + 1), j = 1..n-2.
pub fn for_each_bending_entry(n: usize, scale: f64, mut f: impl FnMut(usize, usize, f64)) {
    const STENCIL: [f64; 3] = [1.0, -2.0, 1.0];
    for j in 1..n - 1 {
        for (a, ca) in STENCIL.iter().enumerate() {
            for (b, cb) in STENCIL.iter().enumerate() {
                f(j - 1 + a, j - 1 + b, scale * ca * cb);
            }
        }
    }
}

/// Adds the quadratic-form bending force -K r (K = scale D^T D) to `out`,
/// which has the length of `r` (panics otherwise).
pub fn add_quadratic_bending_force(r: &[f64], scale: f64, out: &mut [f64]) {
    let n = bead_count(r);
    assert!(out.len() == r.len());
    for j in 1..n - 1 {
        // Beads j - 1, j, j + 1: one window, one bounds check.
        let (rj, oj) = (
            &r[2 * (j - 1)..2 * (j + 2)],
            &mut out[2 * (j - 1)..2 * (j + 2)],
        );
        for c in 0..2 {
            // Second difference at interior bead j, pushed back through D^T.
            let d2 = rj[c] - 2.0 * rj[2 + c] + rj[4 + c];
            oj[c] -= scale * d2;
            oj[2 + c] += 2.0 * scale * d2;
            oj[4 + c] -= scale * d2;
        }
    }
}

/// Adds the exact bending force -grad A sum (1 - cos theta_i) to `out`
/// (the paper's form, used by the paper's integrator).
pub fn add_cosine_bending_force(r: &[f64], a: f64, out: &mut [f64]) {
    let n = bead_count(r);
    for j in 1..n - 1 {
        let u = link(r, j - 1);
        let w = link(r, j);
        let (lu, lw) = (u[0].hypot(u[1]), w[0].hypot(w[1]));
        let cos = (u[0] * w[0] + u[1] * w[1]) / (lu * lw);
        // d cos / d u = (w / |w| - cos u / |u|) / |u|, likewise for w.
        let gu = [
            (w[0] / lw - cos * u[0] / lu) / lu,
            (w[1] / lw - cos * u[1] / lu) / lu,
        ];
        let gw = [
            (u[0] / lu - cos * w[0] / lw) / lw,
            (u[1] / lu - cos * w[1] / lw) / lw,
        ];
        // u = r_j - r_{j-1}, w = r_{j+1} - r_j; the force is +A grad cos.
        for c in 0..2 {
            out[2 * (j - 1) + c] -= a * gu[c];
            out[2 * j + c] += a * (gu[c] - gw[c]);
            out[2 * (j + 1) + c] += a * gw[c];
        }
    }
}

/// Adds the torque couple: a force of magnitude T / dl on each of the first
/// two beads, normal to the first link, opposite, zero net force, torque T
/// (counterclockwise positive). Written as (T / dl^2) J d with J the +90
/// degree rotation and d the first link, which equals (T / dl) n on the
/// constraint manifold and is linear in the positions.
pub fn add_torque_couple(r: &[f64], torque: f64, dl: f64, out: &mut [f64]) {
    let d = link(r, 0);
    let c = torque / (dl * dl);
    let f = [-c * d[1], c * d[0]];
    out[0] -= f[0];
    out[1] -= f[1];
    out[2] += f[0];
    out[3] += f[1];
}

/// Total bending energy in the paper's cosine form.
pub fn cosine_bending_energy(r: &[f64], a: f64) -> f64 {
    let n = bead_count(r);
    (1..n - 1)
        .map(|j| {
            let u = link(r, j - 1);
            let w = link(r, j);
            let cos = (u[0] * w[0] + u[1] * w[1]) / (u[0].hypot(u[1]) * w[0].hypot(w[1]));
            a * (1.0 - cos)
        })
        .sum()
}

/// Bending energy in the quadratic form (A / 2 dl^2) sum |second difference|^2.
pub fn quadratic_bending_energy(r: &[f64], scale: f64) -> f64 {
    let n = bead_count(r);
    (1..n - 1)
        .map(|j| {
            (0..2)
                .map(|c| {
                    let d2 = r[2 * (j - 1) + c] - 2.0 * r[2 * j + c] + r[2 * (j + 1) + c];
                    0.5 * scale * d2 * d2
                })
                .sum::<f64>()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::filament::from_link_angles;

    fn wiggly(n: usize) -> Vec<f64> {
        let angles: Vec<f64> = (0..n - 1)
            .map(|i| 0.4 * (0.7 * i as f64).sin() + 0.1)
            .collect();
        from_link_angles([0.1, -0.2], &angles)
    }

    fn fd_gradient(r: &[f64], energy: impl Fn(&[f64]) -> f64) -> Vec<f64> {
        let h = 1e-6;
        (0..r.len())
            .map(|k| {
                let mut p = r.to_vec();
                let mut m = r.to_vec();
                p[k] += h;
                m[k] -= h;
                (energy(&p) - energy(&m)) / (2.0 * h)
            })
            .collect()
    }

    /// Asserts that `force` is minus `gradient` (or the product the
    /// name says) within `tol` at every coordinate.
    fn assert_opposite(force: &[f64], gradient: &[f64], tol: f64, name: &str) {
        for (k, (f, g)) in force.iter().zip(gradient).enumerate() {
            assert!((f + g).abs() < tol, "k={k}: force {f} vs -{name} {}", -g);
        }
    }

    /// On the wiggly shape of `n` beads: the positions, the force `add`
    /// gives with constant `a`, and the gradient of `energy` by differences.
    fn force_and_gradient(
        n: usize,
        a: f64,
        add: fn(&[f64], f64, &mut [f64]),
        energy: fn(&[f64], f64) -> f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let r = wiggly(n);
        let mut f = vec![0.0; r.len()];
        add(&r, a, &mut f);
        let g = fd_gradient(&r, |x| energy(x, a));
        (r, f, g)
    }

    #[test]
    fn cosine_bending_force_is_minus_energy_gradient() {
        let (_, f, g) = force_and_gradient(9, 8.5, add_cosine_bending_force, cosine_bending_energy);
        assert_opposite(&f, &g, 1e-5, "grad");
    }

    #[test]
    fn quadratic_bending_force_is_minus_energy_gradient_and_matches_stencil() {
        let (n, scale) = (7, 3.0);
        let (r, f, g) = force_and_gradient(
            n,
            scale,
            add_quadratic_bending_force,
            quadratic_bending_energy,
        );
        let mut kr = vec![0.0; r.len()];
        for_each_bending_entry(n, scale, |i, j, v| {
            kr[2 * i] += v * r[2 * j];
            kr[2 * i + 1] += v * r[2 * j + 1];
        });
        assert_opposite(&f, &g, 1e-6, "grad");
        assert_opposite(&f, &kr, 1e-12, "K r");
    }

    #[test]
    fn energies_agree_on_the_constraint_manifold() {
        // 1 - cos theta = |t_i - t_{i-1}|^2 / 2 for unit links: E_q = E_cos.
        let n = 12;
        let r = wiggly(n);
        let dl = 1.0 / (n - 1) as f64;
        let a = n as f64 - 0.5;
        let eq = quadratic_bending_energy(&r, a / (dl * dl));
        let ec = cosine_bending_energy(&r, a);
        assert!((eq - ec).abs() < 1e-12 * ec.abs().max(1.0), "{eq} vs {ec}");
    }

    #[test]
    fn torque_couple_has_zero_net_force_and_torque_t() {
        let r = wiggly(5);
        let dl = 0.25;
        let mut f = vec![0.0; r.len()];
        add_torque_couple(&r, 0.7, dl, &mut f);
        assert!((f[0] + f[2]).abs() < 1e-15 && (f[1] + f[3]).abs() < 1e-15);
        let (mx, my) = ((r[0] + r[2]) / 2.0, (r[1] + r[3]) / 2.0);
        let torque =
            (r[0] - mx) * f[1] - (r[1] - my) * f[0] + (r[2] - mx) * f[3] - (r[3] - my) * f[2];
        assert!((torque - 0.7).abs() < 1e-12, "torque {torque}");
    }
}
