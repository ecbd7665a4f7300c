//! Local drag (resistive force theory, the paper's "Model and
//! Simulation"): bead i feels -(xi_par,i t t + xi_perp,i n n) v_i, with
//! xi_x,i = xi_x L / n in the paper's model and xi_x dl in the trapezoid
//! one (half of it at the two end beads). The tangent at an interior bead
//! is the chord direction (r_{i+1} - r_{i-1}) / |...|, the symmetric
//! second-order estimate of the curve's tangent at the bead; at an end
//! bead it is the direction of the one adjacent link.

use crate::sim::filament::{bead_count, link};

/// Symmetric 2x2 drag tensor [zxx, zxy, zyy] of one bead.
pub type Drag = [f64; 3];

/// The local drag coefficients of a discrete filament.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalDrag {
    /// Drag coefficients of an interior bead, along and across.
    pub zeta_par: f64,
    pub zeta_perp: f64,
    /// Drag of the two end beads over that of an interior one (1 in the
    /// paper's model, 1/2 in the trapezoid rule).
    pub end_drag: f64,
}

impl LocalDrag {
    /// The drag tensor of bead `i` of the filament at `r`.
    pub fn tensor(&self, r: &[f64], i: usize) -> Drag {
        let n = bead_count(r);
        let w = if i == 0 || i == n - 1 {
            self.end_drag
        } else {
            1.0
        };
        drag_tensor(r, i, w * self.zeta_par, w * self.zeta_perp)
    }
}

/// The chord that gives bead i its tangent (see the module docs for the
/// choice): r_{i+1} - r_{i-1}, the adjacent link at the ends.
fn chord(r: &[f64], i: usize) -> [f64; 2] {
    let n = bead_count(r);
    if i == 0 {
        link(r, 0)
    } else if i == n - 1 {
        link(r, n - 2)
    } else {
        let c = [r[2 * i + 2] - r[2 * i - 2], r[2 * i + 3] - r[2 * i - 1]];
        // A filament folded back on itself at bead i has no chord: fall
        // back to the link ahead, which always has length dl.
        if c[0] * c[0] + c[1] * c[1] > 1e-18 {
            c
        } else {
            link(r, i)
        }
    }
}

/// Drag tensor xi_perp I + (xi_par - xi_perp) t t of bead i, with t t
/// taken as c c / |c|^2 of its chord c (no square root).
pub fn drag_tensor(r: &[f64], i: usize, zeta_par: f64, zeta_perp: f64) -> Drag {
    let c = chord(r, i);
    let d = (zeta_par - zeta_perp) / (c[0] * c[0] + c[1] * c[1]);
    [
        zeta_perp + d * c[0] * c[0],
        d * c[0] * c[1],
        zeta_perp + d * c[1] * c[1],
    ]
}

/// Applies a drag tensor to a velocity.
#[inline]
pub fn apply_drag(z: &Drag, v: [f64; 2]) -> [f64; 2] {
    [z[0] * v[0] + z[1] * v[1], z[1] * v[0] + z[2] * v[1]]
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

    /// Unit tangent at bead i: its chord, normalised.
    fn tangent(r: &[f64], i: usize) -> [f64; 2] {
        let c = chord(r, i);
        let len = c[0].hypot(c[1]);
        [c[0] / len, c[1] / len]
    }

    #[test]
    fn drag_tensor_separates_tangent_and_normal() {
        let r = wiggly(6);
        let (zp, zn) = (0.2, 0.3);
        for i in 0..6 {
            let z = drag_tensor(&r, i, zp, zn);
            let t = tangent(&r, i);
            let ft = apply_drag(&z, t);
            let fnn = apply_drag(&z, [-t[1], t[0]]);
            assert!((ft[0] - zp * t[0]).abs() < 1e-14 && (ft[1] - zp * t[1]).abs() < 1e-14);
            assert!((fnn[0] + zn * t[1]).abs() < 1e-14 && (fnn[1] - zn * t[0]).abs() < 1e-14);
        }
    }

    #[test]
    fn end_beads_carry_their_share() {
        let r = wiggly(5);
        let d = LocalDrag {
            zeta_par: 0.2,
            zeta_perp: 0.3,
            end_drag: 0.5,
        };
        assert_eq!(d.tensor(&r, 0), drag_tensor(&r, 0, 0.1, 0.15));
        assert_eq!(d.tensor(&r, 2), drag_tensor(&r, 2, 0.2, 0.3));
        assert_eq!(d.tensor(&r, 4), drag_tensor(&r, 4, 0.1, 0.15));
    }
}
