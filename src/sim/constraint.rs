//! Link-length constraints and the tridiagonal solve the paper uses for them.
//!
//! Link l between beads l and l + 1 is held at length dl by the constraint
//! g_l(r) = (|r_{l+1} - r_l|^2 - dl^2) / (2 dl) = 0, whose gradient is
//! -d_l / dl on bead l and +d_l / dl on bead l + 1 (d_l = r_{l+1} - r_l).
//! A tension lambda_l acts on the beads as lambda_l grad g_l: equal and
//! opposite forces along the link (docs/model.md, "The discrete model").

use crate::sim::filament::link;

/// Constraint value g_l (about the length error of link l, in units of L).
#[inline]
pub fn link_residual(r: &[f64], l: usize, dl: f64) -> f64 {
    let d = link(r, l);
    (d[0] * d[0] + d[1] * d[1] - dl * dl) / (2.0 * dl)
}

/// Gradient of g_l with respect to bead l + 1 (minus it for bead l).
#[inline]
pub fn link_gradient(r: &[f64], l: usize, dl: f64) -> [f64; 2] {
    let d = link(r, l);
    [d[0] / dl, d[1] / dl]
}

/// Solves a tridiagonal system in place by the Thomas algorithm:
/// `sub[i] x[i-1] + diag[i] x[i] + sup[i] x[i+1] = rhs[i]` (sub[0] and
/// sup[n-1] are ignored). The solution overwrites `rhs`; `diag` and `sup`
/// are used as scratch. Returns false on a zero pivot. No pivoting: the
/// constraint matrices it serves are diagonally dominant (G M^-1 G^T).
pub fn solve_tridiagonal(sub: &[f64], diag: &mut [f64], sup: &mut [f64], rhs: &mut [f64]) -> bool {
    let n = rhs.len();
    for i in 1..n {
        if diag[i - 1] == 0.0 || !diag[i - 1].is_finite() {
            return false;
        }
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    if diag[n - 1] == 0.0 || !diag[n - 1].is_finite() {
        return false;
    }
    rhs[n - 1] /= diag[n - 1];
    for i in (0..n - 1).rev() {
        rhs[i] = (rhs[i] - sup[i] * rhs[i + 1]) / diag[i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thomas_matches_direct_solution() {
        let n = 8;
        let sub: Vec<f64> = (0..n).map(|i| -1.0 + 0.1 * i as f64).collect();
        let diag0: Vec<f64> = (0..n).map(|i| 4.0 + 0.2 * i as f64).collect();
        let sup0: Vec<f64> = (0..n).map(|i| -0.5 - 0.05 * i as f64).collect();
        let x: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut rhs: Vec<f64> = (0..n)
            .map(|i| {
                let mut v = diag0[i] * x[i];
                if i > 0 {
                    v += sub[i] * x[i - 1];
                }
                if i + 1 < n {
                    v += sup0[i] * x[i + 1];
                }
                v
            })
            .collect();
        let (mut diag, mut sup) = (diag0.clone(), sup0.clone());
        assert!(solve_tridiagonal(&sub, &mut diag, &mut sup, &mut rhs));
        for i in 0..n {
            assert!(
                (rhs[i] - x[i]).abs() < 1e-13,
                "x[{i}] = {} vs {}",
                rhs[i],
                x[i]
            );
        }
    }

    #[test]
    fn link_residual_vanishes_at_rest_length() {
        let r = [0.0, 0.0, 0.6, 0.8];
        assert!(link_residual(&r, 0, 1.0).abs() < 1e-15);
        assert!((link_residual(&r, 0, 0.5) - 0.75).abs() < 1e-15);
        assert_eq!(link_gradient(&r, 0, 1.0), [0.6, 0.8]);
    }
}
