//! What the experiments' figures share: the linear theory sampled on a
//! dense grid and drawn first, as a dashed black line, and the runs'
//! numbers as points over it.

use super::*;

/// The linear theory's `f` at each x of a grid, as the points of a curve.
pub(super) fn theory_at(
    xs: &[f64],
    f: impl Fn(f64) -> Result<f64, TheoryError>,
) -> Result<Vec<Point>, TheoryError> {
    xs.iter().map(|&x| f(x).map(|y| (x, y))).collect()
}

/// Each run's x with `f` of its numbers.
pub(super) fn column(runs: &[(f64, &Measured)], f: impl Fn(&Measured) -> f64) -> Vec<Point> {
    runs.iter().map(|&(x, m)| (x, f(m))).collect()
}

/// A figure of runs against the linear theory: the theory first, dashed
/// black (`theory`: its legend and points), so that the simulation's
/// curves added after it are drawn over it.
pub(super) fn against_theory(title: &str, x: Axis, y: Axis, theory: (&str, Vec<Point>)) -> Figure {
    Figure::new(title, x, y).curve(Curve::dashed(theory.0, "black", theory.1))
}
