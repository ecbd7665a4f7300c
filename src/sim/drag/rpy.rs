//! Hydrodynamic interactions: the Rotne-Prager-Yamakawa (RPY) mobility of
//! the beads as spheres of radius a in an unbounded fluid of viscosity mu
//! (docs/model.md, "Hydrodynamics"). The bead velocities are V = M(X) F,
//! F the total force on every bead, with 2 x 2 blocks (the plane of the
//! motion; r the in-plane separation, rr = r r^T / r^2):
//!
//!   r >= 2a:  M_ij = 1 / (8 pi mu r) [(1 + 2a^2 / (3 r^2)) I + (1 - 2a^2 / r^2) rr]
//!   r <  2a:  M_ij = 1 / (6 pi mu a) [(1 - 9r / (32a)) I + (3r / (32a)) rr]
//!   M_ii = I / (6 pi mu a).
//!
//! The overlap form makes M symmetric positive definite for every
//! configuration, so the dissipation F . M F is never negative; it is
//! continuous, with a continuous first derivative, at r = 2a.
//!
//! Units: L = k = 1 and xi_perp = 1, with xi_perp the slender-body value
//! 4 pi mu / (ln(L / a) + 1/2) for a cylinder of radius a, so
//! mu = (ln(L / a) + 1/2) / (4 pi): Sp means the same on the same filament
//! under either law. The local law of the same filament has the drag ratio
//! gamma(a) = 2 (ln(L / a) - 1/2) / (ln(L / a) + 1/2) (`local_drag_ratio`).

use std::f64::consts::PI;

/// The RPY mobility of spheres of radius `radius` (in filament lengths) in
/// a fluid of viscosity `viscosity` (in the units above).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rpy {
    pub radius: f64,
    pub viscosity: f64,
}

/// A symmetric 2 x 2 block [xx, xy, yy].
pub type Block = [f64; 3];

impl Rpy {
    /// The mobility of beads of radius `a` in the viscosity that makes
    /// the slender-body xi_perp of the filament 1.
    pub fn of_radius(a: f64) -> Rpy {
        Rpy {
            radius: a,
            viscosity: viscosity_for(a),
        }
    }

    /// 1 / (6 pi mu a): a lone sphere's mobility.
    pub fn self_mobility(&self) -> f64 {
        1.0 / (6.0 * PI * self.viscosity * self.radius)
    }

    /// The block M_ij of two beads whose separation is `d` (either sign).
    pub fn pair(&self, d: [f64; 2]) -> Block {
        let a = self.radius;
        let r2 = d[0] * d[0] + d[1] * d[1];
        let r = r2.sqrt();
        let (iso, along) = if r >= 2.0 * a {
            let c = 1.0 / (8.0 * PI * self.viscosity * r);
            let s = a * a / r2;
            (c * (1.0 + 2.0 * s / 3.0), c * (1.0 - 2.0 * s))
        } else {
            let c = self.self_mobility();
            let x = r / (32.0 * a);
            (c * (1.0 - 9.0 * x), c * 3.0 * x)
        };
        if r2 == 0.0 {
            return [iso, 0.0, iso];
        }
        let k = along / r2;
        [
            iso + k * d[0] * d[0],
            k * d[0] * d[1],
            iso + k * d[1] * d[1],
        ]
    }

    /// The 2n x 2n mobility of the beads at `r` (flat x, y pairs) into `m`,
    /// column-major with leading dimension 2n, coordinates in bead order.
    pub fn fill(&self, r: &[f64], m: &mut [f64]) {
        let size = r.len();
        debug_assert_eq!(m.len(), size * size);
        let n = size / 2;
        let s = self.self_mobility();
        let mut put = |i: usize, j: usize, b: Block| {
            let (ri, rj) = (2 * i, 2 * j);
            m[rj * size + ri] = b[0];
            m[rj * size + ri + 1] = b[1];
            m[(rj + 1) * size + ri] = b[1];
            m[(rj + 1) * size + ri + 1] = b[2];
        };
        for i in 0..n {
            put(i, i, [s, 0.0, s]);
            for j in i + 1..n {
                let d = [r[2 * j] - r[2 * i], r[2 * j + 1] - r[2 * i + 1]];
                let b = self.pair(d);
                put(i, j, b);
                put(j, i, b);
            }
        }
    }
}

/// mu = (ln(L / a) + 1/2) / (4 pi): the viscosity in which a filament of
/// radius a has the slender-body xi_perp 1.
pub fn viscosity_for(a: f64) -> f64 {
    ((1.0 / a).ln() + 0.5) / (4.0 * PI)
}

/// gamma(a) = 2 (ln(L / a) - 1/2) / (ln(L / a) + 1/2): the drag ratio of
/// the local law of the same filament (slender-body theory).
pub fn local_drag_ratio(a: f64) -> f64 {
    let l = (1.0 / a).ln();
    2.0 * (l - 0.5) / (l + 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The formulas written out again with 3x3 tensors in space, then
    /// restricted to the plane: an independent evaluation of each block.
    fn reference(a: f64, mu: f64, d: [f64; 2]) -> Block {
        let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let u = [d[0] / r, d[1] / r, 0.0];
        let mut t = [[0.0; 3]; 3];
        for (p, row) in t.iter_mut().enumerate() {
            for (q, v) in row.iter_mut().enumerate() {
                let id = if p == q { 1.0 } else { 0.0 };
                *v = if r >= 2.0 * a {
                    (1.0 / (8.0 * PI * mu * r))
                        * ((1.0 + 2.0 * a * a / (3.0 * r * r)) * id
                            + (1.0 - 2.0 * a * a / (r * r)) * u[p] * u[q])
                } else {
                    (1.0 / (6.0 * PI * mu * a))
                        * ((1.0 - 9.0 * r / (32.0 * a)) * id + (3.0 * r / (32.0 * a)) * u[p] * u[q])
                };
            }
        }
        [t[0][0], t[0][1], t[1][1]]
    }

    #[test]
    fn each_block_matches_the_formulas() {
        let m = Rpy::of_radius(0.03);
        for d in [
            [0.2, 0.1],
            [-0.05, 0.03],
            [0.01, -0.02],
            [0.0, 0.059],
            [0.061, 0.0],
        ] {
            let (got, want) = (m.pair(d), reference(0.03, m.viscosity, d));
            for k in 0..3 {
                assert!(
                    (got[k] - want[k]).abs() <= 1e-12 * want[0].abs(),
                    "d {d:?}: {got:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn the_blocks_are_continuous_with_a_continuous_slope_at_two_radii() {
        let m = Rpy::of_radius(0.02);
        let at = |r: f64| m.pair([r * 0.6, r * 0.8]);
        let (r0, e) = (0.04, 1e-7);
        let (lo, hi) = (at(r0 - e), at(r0 + e));
        let slope = |x: Block, y: Block, k: usize| (y[k] - x[k]) / e;
        for k in 0..3 {
            assert!(
                (hi[k] - lo[k]).abs() < 1e-5 * lo[0],
                "value {k}: {lo:?} vs {hi:?}"
            );
            let (s_in, s_out) = (
                slope(at(r0 - 2.0 * e), lo, k),
                slope(hi, at(r0 + 2.0 * e), k),
            );
            assert!(
                (s_in - s_out).abs() < 1e-3 * s_in.abs().max(1.0),
                "slope {k}: {s_in} vs {s_out}"
            );
        }
    }

    #[test]
    fn the_viscosity_makes_the_slender_body_drag_one() {
        for a in [0.03, 0.01] {
            let mu = viscosity_for(a);
            assert!((4.0 * PI * mu / ((1.0 / a).ln() + 0.5) - 1.0).abs() < 1e-15);
        }
        assert!(
            (local_drag_ratio(0.03) - 1.50).abs() < 5e-3,
            "{}",
            local_drag_ratio(0.03)
        );
        assert!(
            (local_drag_ratio(0.01) - 1.61).abs() < 5e-3,
            "{}",
            local_drag_ratio(0.01)
        );
    }
}
