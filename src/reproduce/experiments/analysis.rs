//! Analysis shared by the experiments: log spacing, log-log slopes, peaks
//! and extrema refined by a parabola in ln x, the first harmonic of a
//! waveform, run status for the tables (and the row of a run that gave
//! no waveform).

use super::*;

pub(super) fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a * (b / a).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// The linear theory of heave `h0` at `sp` and drag ratio `ratio`.
pub(super) fn th_heave(sp: f64, h0: f64, ratio: f64) -> Result<TheoryResult, TheoryError> {
    linear_theory(DriveKind::Heave, sp, h0, ratio)
}

/// Log-log slope between two points.
pub(super) fn slope(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.1 / a.1).ln() / (b.0 / a.0).ln()
}

/// The maximum of y over x: a parabola in ln x through the largest sample
/// and its neighbours (the sample itself at an end of the range).
pub(super) fn peak(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let k = (0..points.len()).max_by(|&i, &j| points[i].1.total_cmp(&points[j].1))?;
    Some(refine_max(points, k))
}

/// The maximum near sample `k`, by a parabola in ln x through it and its
/// neighbours. A parabola through samples far apart overshoots: only when
/// the neighbours are within a factor 1.6 in x.
pub(super) fn refine_max(points: &[(f64, f64)], k: usize) -> (f64, f64) {
    if k == 0
        || k + 1 == points.len()
        || points[k].0 / points[k - 1].0 > 1.6
        || points[k + 1].0 / points[k].0 > 1.6
    {
        return points[k];
    }
    let (x0, x1, x2) = (points[k - 1].0.ln(), points[k].0.ln(), points[k + 1].0.ln());
    let (y0, y1, y2) = (points[k - 1].1, points[k].1, points[k + 1].1);
    let d01 = (y1 - y0) / (x1 - x0);
    let d12 = (y2 - y1) / (x2 - x1);
    let a = (d12 - d01) / (x2 - x0);
    if a >= 0.0 {
        return points[k];
    }
    let b = d01 - a * (x0 + x1);
    let xm = (-b / (2.0 * a)).clamp(x0, x2);
    let ym = y1 + d01 * (xm - x1) + a * (xm - x0) * (xm - x1);
    (xm.exp(), ym)
}

/// A sample (x, y).
pub(super) type Point = (f64, f64);

/// The first interior local maximum of the samples and the first local
/// minimum after it, each refined by a parabola ([`refine_max`]).
pub(super) fn max_then_min(points: &[Point]) -> (Option<Point>, Option<Point>) {
    let y = |i: usize| points[i].1;
    let interior = 1..points.len().saturating_sub(1);
    let Some(k) = interior
        .clone()
        .find(|&i| y(i) > y(i - 1) && y(i) >= y(i + 1))
    else {
        return (None, None);
    };
    let negated: Vec<(f64, f64)> = points.iter().map(|&(x, v)| (x, -v)).collect();
    let min = interior
        .filter(|&j| j > k && y(j) < y(j - 1) && y(j) <= y(j + 1))
        .map(|j| {
            let (x, v) = refine_max(&negated, j);
            (x, -v)
        })
        .next();
    (Some(refine_max(points, k)), min)
}

/// The successful runs of a series' outcomes, with their x.
pub(super) fn ok_points<'a>(outcomes: &[(f64, &'a Outcome)]) -> Vec<(f64, &'a Measured)> {
    outcomes
        .iter()
        .filter_map(|&(x, o)| o.as_ref().ok().map(|m| (x, m)))
        .collect()
}

pub(super) fn status(o: &Outcome) -> String {
    match o {
        Ok(m) if m.converged => "ok".into(),
        Ok(m) => format!("not_converged({})", m.cycles_run),
        Err(f) => format!("failed({})", f.code),
    }
}

/// A run's numbers and its waveform, when it succeeded with one.
pub(super) fn with_waveform(o: &Outcome) -> Option<(&Measured, &Waveform)> {
    let m = o.as_ref().ok()?;
    Some((m, m.waveform.as_ref()?))
}

/// Experiment `exp`'s row for `claim` when its run `o` gave no waveform.
pub(super) fn no_waveform(exp: u32, claim: &str, o: &Outcome) -> Row {
    Row {
        exp,
        claim: claim.into(),
        ours: format!("no waveform: {}", status(o)),
        verdict: Verdict::Differs,
        note: "the run failed".into(),
    }
}

/// " Runs not used: x (status), ...." for the runs of a series' outcomes
/// that are not ok, or nothing.
pub(super) fn failed_note(outcomes: &[(f64, &Outcome)]) -> String {
    not_used(outcomes.iter().map(|&(x, o)| (x, status(o))))
}

fn not_used(statuses: impl Iterator<Item = (f64, String)>) -> String {
    let bad: Vec<String> = statuses
        .filter(|(_, s)| s != "ok")
        .map(|(x, s)| format!("{} ({s})", g(x)))
        .collect();
    if bad.is_empty() {
        String::new()
    } else {
        format!(" Runs not used: {}.", bad.join(", "))
    }
}

/// Relative error of a measured velocity.
pub(super) fn rel_v(m: &Measured) -> f64 {
    m.velocity_err / m.velocity.abs().max(1e-300)
}

pub(super) fn rel_eta(m: &Measured) -> f64 {
    m.efficiency_err / m.efficiency.abs().max(1e-300)
}

/// First harmonic of equally spaced snapshots at each bead:
/// Y1 = (2 / N) sum_k y_k e^{-i omega t_k}, so that y = Re[Y1 e^{i omega t}].
pub(super) fn first_harmonic(w: &Waveform, omega: f64) -> Vec<Complex<f64>> {
    let n = w.y.first().map_or(0, Vec::len);
    let k = w.y.len() as f64;
    (0..n)
        .map(|i| {
            w.y.iter()
                .zip(&w.t)
                .map(|(y, &t)| Complex::from_polar(y[i], -omega * t))
                .sum::<Complex<f64>>()
                * (2.0 / k)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_of_a_parabola_in_ln_x() {
        let pts: Vec<(f64, f64)> = [1.0f64, 1.5, 2.25, 3.375, 5.0625]
            .iter()
            .map(|&x| (x, 1.0 - (x.ln() - 3f64.ln()).powi(2)))
            .collect();
        let (x, y) = peak(&pts).expect("a peak");
        assert!((x - 3.0).abs() < 1e-9 && (y - 1.0).abs() < 1e-9, "{x} {y}");
        assert_eq!(peak(&[(1.0, 2.0), (2.0, 1.0)]), Some((1.0, 2.0)));
        // Samples too far apart for a parabola: the largest sample.
        assert_eq!(
            peak(&[(1.0, 1.0), (4.0, 2.0), (16.0, 1.5)]),
            Some((4.0, 2.0))
        );
    }

    #[test]
    fn first_harmonic_recovers_the_complex_amplitude() {
        let omega = 3.0;
        let h = Complex::new(0.3, -0.4);
        let t: Vec<f64> = (0..10)
            .map(|k| 0.1 + k as f64 * 2.0 * PI / omega / 10.0)
            .collect();
        let w = Waveform {
            phase: vec![0.0; 10],
            t: t.clone(),
            x: vec![vec![0.0]; 10],
            y: t.iter()
                .map(|&t| vec![(h * Complex::from_polar(1.0, omega * t)).re])
                .collect(),
        };
        let y1 = first_harmonic(&w, omega);
        assert!((y1[0] - h).norm() < 1e-12, "{:?}", y1[0]);
    }

    #[test]
    fn logspace_spans_both_ends_evenly_in_ln() {
        let v = logspace(1.0, 100.0, 3);
        assert_eq!(v.len(), 3);
        assert!(
            (v[0] - 1.0).abs() < 1e-12 && (v[1] - 10.0).abs() < 1e-12,
            "{v:?}"
        );
        assert!((v[2] - 100.0).abs() < 1e-10, "{v:?}");
    }

    #[test]
    fn slope_of_a_power_law() {
        let f = |x: f64| 3.0 * x.powf(-1.5);
        assert!((slope((2.0, f(2.0)), (7.0, f(7.0))) + 1.5).abs() < 1e-12);
    }

    #[test]
    fn max_then_min_finds_the_first_hump_and_the_dip_after_it() {
        // y = sin(ln x) sampled finely: a maximum at ln x = pi/2, then a
        // minimum at 3 pi / 2.
        let pts: Vec<Point> = (0..=60)
            .map(|k| {
                let l = 0.1 * k as f64;
                (l.exp(), l.sin())
            })
            .collect();
        let (max, min) = max_then_min(&pts);
        let (max, min) = (max.expect("a maximum"), min.expect("a minimum"));
        assert!(
            (max.0.ln() - PI / 2.0).abs() < 1e-2 && (max.1 - 1.0).abs() < 1e-3,
            "{max:?}"
        );
        assert!(
            (min.0.ln() - 1.5 * PI).abs() < 1e-2 && (min.1 + 1.0).abs() < 1e-3,
            "{min:?}"
        );
        // Monotonic samples have neither.
        assert_eq!(
            max_then_min(&[(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)]),
            (None, None)
        );
    }

    #[test]
    fn status_names_failures_and_unsettled_runs() {
        use crate::reproduce::runner::Failure;
        let failed: Outcome = Err(Failure {
            code: "no_convergence".into(),
            message: "m".into(),
        });
        assert_eq!(status(&failed), "failed(no_convergence)");
        let note = not_used([(1.0, "ok".into()), (2.0, status(&failed))].into_iter());
        assert_eq!(note, " Runs not used: 2 (failed(no_convergence)).");
        assert_eq!(failed_note(&[(2.0, &failed)]), note);
        assert_eq!(not_used([(1.0, "ok".into())].into_iter()), "");
    }
}
