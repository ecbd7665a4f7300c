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

/// The shape `r` resampled to `beads` beads of the same length (L = 1):
/// its link angles, unwrapped along the filament, interpolated linearly in
/// arc length at the new links' midpoints (extrapolated from the two end
/// links beyond the first and last midpoints), so every new link has its
/// rest length exactly; bead 0 stays where it is. `r` has at least 2
/// beads, and so does the result.
pub fn resample(r: &[f64], beads: usize) -> Vec<f64> {
    debug_assert!(bead_count(r) >= 2 && beads >= 2, "resample needs two beads");
    let links = bead_count(r) - 1;
    let mut angles: Vec<f64> = Vec::with_capacity(links);
    for l in 0..links {
        let a = link_angle(r, l);
        angles.push(match angles.last() {
            Some(&prev) => prev + wrap_angle(a - prev),
            None => a,
        });
    }
    let new_links = beads - 1;
    let at = |m: usize| {
        // Link midpoint m of the new shape, in units of the old links,
        // counted from the first old midpoint.
        let s = (m as f64 + 0.5) * links as f64 / new_links as f64 - 0.5;
        let i = (s.max(0.0).floor() as usize).min(links.saturating_sub(2));
        match angles.get(i + 1) {
            Some(next) => angles[i] + (s - i as f64) * (next - angles[i]),
            None => angles[i],
        }
    };
    let new: Vec<f64> = (0..new_links).map(at).collect();
    from_link_angles(bead(r, 0), &new)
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

    /// An arc of a circle (curvature 2, turning through 2 radians), its
    /// driven end at (0.3, -0.2), as `beads` beads.
    fn arc(beads: usize) -> Vec<f64> {
        let links = beads - 1;
        let angles: Vec<f64> = (0..links)
            .map(|l| 0.4 + 2.0 * (l as f64 + 0.5) / links as f64)
            .collect();
        from_link_angles([0.3, -0.2], &angles)
    }

    /// Resampling keeps the driven end and the link lengths exactly, gives
    /// the shape back at its own bead count, and follows the curve at
    /// another (exactly, for an arc, whose angle is linear in arc length).
    #[test]
    fn resample_keeps_the_shape_and_the_link_lengths() {
        let r = arc(21);
        let same = resample(&r, 21);
        let d = r
            .iter()
            .zip(&same)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(d < 1e-14, "same count: {d:e}");
        for beads in [5, 41, 161] {
            let fine = resample(&r, beads);
            assert_eq!(bead_count(&fine), beads);
            assert_eq!(bead(&fine, 0), [0.3, -0.2]);
            assert!(max_link_error(&fine, 1.0 / (beads - 1) as f64) < 1e-13);
            let truth = arc(beads);
            let off = fine
                .iter()
                .zip(&truth)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(off < 1e-13, "{beads} beads: {off:e} from the arc");
        }
        // Angles past a half turn are unwrapped, not interpolated across -pi.
        let spiral: Vec<f64> = (0..20).map(|l| 2.5 + 0.1 * l as f64).collect();
        let r = from_link_angles([0.0, 0.0], &spiral);
        let back = resample(&resample(&r, 61), 21);
        let d = r
            .iter()
            .zip(&back)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(d < 1e-2, "through -pi: {d:e}");
    }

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
