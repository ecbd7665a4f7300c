//! Bead positions of the discrete filament and the geometry read off them.
//!
//! Positions are stored flat, `[x_0, y_0, x_1, y_1, ...]`, bead 0 being the
//! driven end (s = 0). Link i joins beads i and i + 1 and has rest length
//! dl = L / (n - 1); the integrators keep every link at dl to within
//! round-off (see `constraint`).

/// Position of bead i in a flat coordinate slice.
#[inline]
pub fn bead(r: &[f64], i: usize) -> [f64; 2] {
    [r[2 * i], r[2 * i + 1]]
}

/// Vector of link i, r_{i+1} - r_i.
#[inline]
pub fn link(r: &[f64], i: usize) -> [f64; 2] {
    [r[2 * i + 2] - r[2 * i], r[2 * i + 3] - r[2 * i + 1]]
}

/// Number of beads in a flat coordinate slice.
#[inline]
pub fn bead_count(r: &[f64]) -> usize {
    r.len() / 2
}

/// The straight filament at rest on the x axis, driven end at the origin.
pub fn straight(n: usize) -> Vec<f64> {
    let dl = 1.0 / (n - 1) as f64;
    (0..n).flat_map(|i| [i as f64 * dl, 0.0]).collect()
}

/// A filament with link i at angle `angles[i]` to the x axis, starting at `origin`.
pub fn from_link_angles(origin: [f64; 2], angles: &[f64]) -> Vec<f64> {
    let dl = 1.0 / angles.len() as f64;
    let mut r = Vec::with_capacity(2 * (angles.len() + 1));
    let (mut x, mut y) = (origin[0], origin[1]);
    r.extend([x, y]);
    for a in angles {
        x += dl * a.cos();
        y += dl * a.sin();
        r.extend([x, y]);
    }
    r
}

/// Centroid of the beads (all beads carry equal drag, so this is the
/// centre the paper's appendix follows).
pub fn centroid(r: &[f64]) -> [f64; 2] {
    let n = bead_count(r) as f64;
    let (sx, sy) = r
        .chunks_exact(2)
        .fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    [sx / n, sy / n]
}

/// Largest relative deviation of a link length from dl.
pub fn max_link_error(r: &[f64], dl: f64) -> f64 {
    (0..bead_count(r) - 1)
        .map(|i| {
            let d = link(r, i);
            ((d[0] * d[0] + d[1] * d[1]).sqrt() - dl).abs() / dl
        })
        .fold(0.0, f64::max)
}

/// Angle of link i to the x axis, in (-pi, pi].
#[inline]
pub fn link_angle(r: &[f64], i: usize) -> f64 {
    let d = link(r, i);
    d[1].atan2(d[0])
}

/// Tangent angle at s = 0, extrapolated from the first two links (which sit
/// at s = dl/2 and 3 dl/2): psi(0) = 1.5 theta_1 - 0.5 theta_2 (docs/model.md,
/// "The drives"), so that the torque drive's end angle converges with n.
pub fn end_angle(r: &[f64]) -> f64 {
    let t1 = link_angle(r, 0);
    let t2 = t1 + wrap_angle(link_angle(r, 1) - t1);
    1.5 * t1 - 0.5 * t2
}

/// An angle difference brought into (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let w = a - two_pi * (a / two_pi).round();
    if w <= -std::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

/// Angle of the filament's principal axis (least-squares line through the
/// beads), oriented from the driven end towards the tail, in (-pi, pi].
pub fn axis_angle(r: &[f64]) -> f64 {
    let c = centroid(r);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in r.chunks_exact(2) {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let a = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    // The principal direction is defined up to a sign: point it tailwards.
    let n = bead_count(r);
    let tail = [r[2 * n - 2] - r[0], r[2 * n - 1] - r[1]];
    if tail[0] * a.cos() + tail[1] * a.sin() < 0.0 {
        wrap_angle(a + std::f64::consts::PI)
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_filament_has_exact_links_and_centroid() {
        let r = straight(11);
        assert!(max_link_error(&r, 0.1) < 1e-14);
        let c = centroid(&r);
        assert!((c[0] - 0.5).abs() < 1e-15 && c[1] == 0.0, "centroid {c:?}");
        assert_eq!(axis_angle(&r), 0.0);
    }

    #[test]
    fn link_angles_round_trip_and_end_angle_extrapolates() {
        let angles: Vec<f64> = (0..20).map(|i| 0.3 + 0.01 * i as f64).collect();
        let r = from_link_angles([0.0, 0.0], &angles);
        assert!(max_link_error(&r, 1.0 / 20.0) < 1e-14);
        assert!((link_angle(&r, 3) - angles[3]).abs() < 1e-14);
        // Linear in s: extrapolation to s = 0 is exact.
        assert!((end_angle(&r) - 0.295).abs() < 1e-12, "{}", end_angle(&r));
    }

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        for a in [-7.0, -3.2, 0.0, 3.2, 7.0, std::f64::consts::PI] {
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI && w <= std::f64::consts::PI);
            assert!(((a - w) / (2.0 * std::f64::consts::PI)).fract().abs() < 1e-12);
        }
    }
}
