//! Cycle averages, the convergence rule and the optional outputs.
//!
//! Definitions (docs/model.md): the velocity is the swimming velocity, the
//! bead centroid's displacement over one period projected on the
//! filament's mean principal axis over that period (oriented from the
//! driven end towards the free end), in filament lengths per cycle,
//! negative towards the driven end. It does not depend on the orientation
//! the start-up transient leaves (a torque drive is a couple: nothing pins
//! the axis). `velocity_x` and `velocity_y` are the lab-frame components of
//! the same displacement. The power is the drive's work over the cycle
//! divided by the period; the efficiency is eta = xi_par L U^2 / <P> with U
//! the swimming velocity per unit time, velocity * L / T.

use crate::sim::filament::{axis_angle, centroid, end_angle, wrap_angle};
use serde::Serialize;

/// Averages over one drive period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct CycleAverage {
    /// Swimming velocity: centroid displacement along the cycle's mean
    /// axis, lengths per cycle.
    pub velocity: f64,
    /// Centroid x-displacement per cycle (lab frame), lengths per cycle.
    pub velocity_x: f64,
    /// Centroid y-displacement per cycle (lab frame), lengths per cycle.
    pub velocity_y: f64,
    /// Mean drive power.
    pub power: f64,
    pub efficiency: f64,
}

/// The three cycle averages an estimate covers: their values, or their
/// errors, each in its own unit (or relative, where a name says so).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, Default)]
pub struct Observables {
    pub velocity: f64,
    pub power: f64,
    pub efficiency: f64,
}

impl Observables {
    /// The three of one cycle's averages.
    pub fn of(c: &CycleAverage) -> Observables {
        Observables {
            velocity: c.velocity,
            power: c.power,
            efficiency: c.efficiency,
        }
    }

    /// `f` applied to each of the three.
    #[must_use]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Observables {
        Observables {
            velocity: f(self.velocity),
            power: f(self.power),
            efficiency: f(self.efficiency),
        }
    }

    /// `f` applied to each of the three and its counterpart in `other`.
    #[must_use]
    pub fn zip(self, other: Observables, f: impl Fn(f64, f64) -> f64) -> Observables {
        Observables {
            velocity: f(self.velocity, other.velocity),
            power: f(self.power, other.power),
            efficiency: f(self.efficiency, other.efficiency),
        }
    }

    /// The sum of the magnitudes of `parts`.
    pub fn sum_abs(parts: &[Observables]) -> Observables {
        let zero = Observables::default();
        (parts.iter()).fold(zero, |a, p| a.zip(*p, |x, y| x + y.abs()))
    }
}

/// Below this fraction of [`unit_efficiency_velocity`] (an efficiency of
/// 1e-12) a velocity's changes and errors are measured against that floor,
/// not against the velocity itself: a filament that does not swim (equal
/// drags) has no relative change to settle or relative error to refine for.
pub const STILL_VELOCITY: f64 = 1e-6;

/// eta = xi_par L U^2 / P with xi_par = 1 / drag_ratio (units of docs/model.md).
pub fn efficiency(velocity_per_cycle: f64, power: f64, drag_ratio: f64, period: f64) -> f64 {
    let u = velocity_per_cycle / period;
    if power > 0.0 {
        u * u / (drag_ratio * power)
    } else {
        0.0
    }
}

/// The velocity per cycle at which the efficiency would be 1 for this
/// power: `T sqrt(gamma <P>)`, the inverse of [`efficiency`]. A scale for
/// velocities that does not vanish when the filament does not swim.
pub fn unit_efficiency_velocity(power: f64, drag_ratio: f64, period: f64) -> f64 {
    period * (drag_ratio * power.max(0.0)).sqrt()
}

/// Accumulates one cycle: centroid displacement, work, axis and end angle.
#[derive(Debug, Clone)]
pub struct CycleMeter {
    start: [f64; 2],
    work: f64,
    axis_sum: f64,
    axis_ref: f64,
    steps: usize,
    angle: PeakTracker,
}

impl CycleMeter {
    pub fn begin(r: &[f64]) -> Self {
        CycleMeter {
            start: centroid(r),
            work: 0.0,
            axis_sum: 0.0,
            axis_ref: axis_angle(r),
            steps: 0,
            angle: PeakTracker::default(),
        }
    }

    /// Records the state after one step and the work done during it.
    pub fn record(&mut self, r: &[f64], work: f64) {
        self.work += work;
        self.axis_sum += wrap_angle(axis_angle(r) - self.axis_ref);
        self.steps += 1;
        self.angle.push(end_angle(r));
    }

    /// The cycle's averages and its angle diagnostics.
    pub fn finish(&self, r: &[f64], period: f64, drag_ratio: f64) -> (CycleAverage, CycleAngles) {
        let c = centroid(r);
        let (dx, dy) = (c[0] - self.start[0], c[1] - self.start[1]);
        let axis = self.axis_ref + self.axis_sum / self.steps.max(1) as f64;
        let velocity = dx * axis.cos() + dy * axis.sin();
        let power = self.work / period;
        let avg = CycleAverage {
            velocity,
            velocity_x: dx,
            velocity_y: dy,
            power,
            efficiency: efficiency(velocity, power, drag_ratio, period),
        };
        let angles = CycleAngles {
            axis,
            end_amplitude: self.angle.amplitude(),
        };
        (avg, angles)
    }
}

/// Angle diagnostics of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleAngles {
    /// Mean angle of the filament's principal axis, radians.
    pub axis: f64,
    /// Half the peak-to-peak swing of the tangent angle at s = 0, radians.
    pub end_amplitude: f64,
}

/// Running maximum and minimum of a sampled smooth signal, each refined by
/// a parabola through the sample at the extremum and its two neighbours
/// (the error drops from O(dt^2) to O(dt^3) relative).
#[derive(Debug, Clone, Default)]
pub struct PeakTracker {
    last: [f64; 2],
    count: usize,
    max: f64,
    min: f64,
}

impl PeakTracker {
    pub fn push(&mut self, v: f64) {
        if self.count == 0 {
            self.max = v;
            self.min = v;
        } else {
            self.max = self.max.max(v);
            self.min = self.min.min(v);
        }
        if self.count >= 2 {
            let [a, b] = self.last;
            if (b >= a && b >= v) || (b <= a && b <= v) {
                let curv = a - 2.0 * b + v;
                if curv != 0.0 {
                    let x = 0.5 * (a - v) / curv;
                    let peak = b - 0.25 * (a - v) * x;
                    self.max = self.max.max(peak);
                    self.min = self.min.min(peak);
                }
            }
        }
        self.last = [self.last[1], v];
        self.count += 1;
    }

    pub fn amplitude(&self) -> f64 {
        0.5 * (self.max - self.min)
    }
}

/// Cycles a tolerance-driven solve waits before it may judge a run
/// erratic ([`erratic`]).
pub const ERRATIC_AFTER: usize = 12;

/// Whether a run's cycle velocities jump about instead of settling: over
/// the last eight cycle-to-cycle changes, at least six exceed 5 % of the
/// largest velocity, they go both ways (at least two up and two down), and
/// the last four add up to at least half the four before (no decay). A
/// step too long for a large, fast stroke gives such a state (measured:
/// heave h0 0.5 at Sp 30 is erratic at 50 to 200 steps per cycle and
/// settles in 8 cycles at 400), which no number of cycles mends; a true
/// transient, even a slow or oscillating one, shrinks. Never true before
/// [`ERRATIC_AFTER`] cycles.
pub fn erratic(velocities: &[f64]) -> bool {
    let k = velocities.len();
    if k < ERRATIC_AFTER {
        return false;
    }
    let w = &velocities[k - 9..];
    let scale = w.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return false;
    }
    let d: Vec<f64> = w.windows(2).map(|p| (p[1] - p[0]) / scale).collect();
    let big = d.iter().filter(|x| x.abs() > 0.05).count();
    let ups = d.iter().filter(|x| **x > 0.0).count();
    let downs = d.iter().filter(|x| **x < 0.0).count();
    let size = |d: &[f64]| d.iter().map(|x| x.abs()).sum::<f64>();
    big >= 6 && ups >= 2 && downs >= 2 && size(&d[4..]) >= 0.5 * size(&d[..4])
}

/// Whether the cycle averages have settled (docs/model.md, "The observables"): the
/// change still to come in velocity and power, estimated from the geometric
/// decay of successive differences, d_k r / (1 - r) with r = d_k / d_{k-1}
/// (the larger of the last two ratios), is below `tol` (relative), and so
/// is the last change. Slow modes (r near 1) thus keep the run going until
/// their tail is small, not merely their last step. A change far below the
/// tolerance (1e-3 tol) counts as settled whatever its ratio, since
/// round-off makes the ratio meaningless there. Velocity changes are
/// relative to the velocity, or to `still` when it is smaller (the floor
/// of a filament that does not swim, `Scene::still_velocity`).
pub fn settled(history: &[CycleAverage], tol: f64, still: f64) -> bool {
    let Some(tails) = tails(history, still) else {
        return false;
    };
    tails
        .iter()
        .all(|t| t.last <= NOISE_SHARE * tol || (t.last <= tol && t.tail <= tol))
}

/// Least share of the last cycle-to-cycle change that counts as still to
/// come: one or two decay ratios measured over a few cycles may catch a
/// fast mode and miss a slower one behind it.
const LEAST_TAIL_SHARE: f64 = 0.25;

/// Estimated relative change still to come in the cycle averages, or None
/// with fewer than three cycles; infinite when the differences do not
/// decay. The change of a geometric decay still to come, d_k r / (1 - r)
/// ([`settled`]), but at least [`LEAST_TAIL_SHARE`] of the last change; a
/// change below [`NOISE_SHARE`] of `tol`, which settles a run whatever its
/// ratio, counts as itself. The efficiency's follows from eta ~ U^2 / P.
/// `still` as in [`settled`].
pub fn remaining_change(history: &[CycleAverage], tol: f64, still: f64) -> Option<Observables> {
    let t = tails(history, still)?;
    let left = |t: &Tail| {
        if t.last <= NOISE_SHARE * tol {
            t.last
        } else {
            t.tail.max(LEAST_TAIL_SHARE * t.last)
        }
    };
    let (velocity, power) = (left(&t[0]), left(&t[1]));
    Some(Observables {
        velocity,
        power,
        efficiency: 2.0 * velocity + power,
    })
}

/// A cycle-to-cycle change below this share of the tolerance settles a run
/// whatever its decay ratio: round-off makes the ratio meaningless there.
const NOISE_SHARE: f64 = 1e-3;

/// Last relative change and estimated relative tail of one quantity.
#[derive(Debug, Clone, Copy)]
struct Tail {
    last: f64,
    tail: f64,
}

fn tails(history: &[CycleAverage], still: f64) -> Option<[Tail; 2]> {
    let k = history.len();
    if k < 3 {
        return None;
    }
    let est = |q: fn(&CycleAverage) -> f64, floor: f64| {
        let v: Vec<f64> = history[k.saturating_sub(4)..].iter().map(q).collect();
        let scale = v[v.len() - 1].abs().max(floor);
        let d: Vec<f64> = v.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
        let last = d[d.len() - 1];
        if last <= 1e-14 * scale {
            return Tail {
                last: 0.0,
                tail: 0.0,
            };
        }
        let ratio = d
            .windows(2)
            .map(|w| if w[0] > 0.0 { w[1] / w[0] } else { 1.0 })
            .fold(0.0, f64::max);
        let tail = if ratio < 1.0 {
            last * ratio / (1.0 - ratio)
        } else {
            f64::INFINITY
        };
        Tail {
            last: last / scale,
            tail: tail / scale,
        }
    };
    Some([
        est(|c| c.velocity, still.max(1e-300)),
        est(|c| c.power, 1e-300),
    ])
}

/// Stroboscopic snapshots over one cycle, at steps round(m N / k).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Waveform {
    /// Snapshot times, from the start of the cycle, in periods.
    pub phase: Vec<f64>,
    /// Absolute snapshot times.
    pub t: Vec<f64>,
    /// Bead x of each snapshot.
    pub x: Vec<Vec<f64>>,
    /// Bead y of each snapshot.
    pub y: Vec<Vec<f64>>,
}

/// Records a [`Waveform`] each cycle; keeps the last complete one.
#[derive(Debug, Clone)]
pub struct WaveformRecorder {
    steps: Vec<usize>,
    current: Waveform,
    last: Option<Waveform>,
}

impl WaveformRecorder {
    pub fn new(snapshots: usize, steps_per_cycle: usize) -> Self {
        let steps = (0..snapshots)
            .map(|m| (m * steps_per_cycle + snapshots / 2) / snapshots)
            .collect();
        WaveformRecorder {
            steps,
            current: Self::empty(),
            last: None,
        }
    }

    fn empty() -> Waveform {
        Waveform {
            phase: vec![],
            t: vec![],
            x: vec![],
            y: vec![],
        }
    }

    /// Called at step `j` of the cycle (0 = the cycle's start state).
    pub fn record(&mut self, j: usize, steps_per_cycle: usize, t: f64, r: &[f64]) {
        if self.steps.binary_search(&j).is_ok() {
            self.current.phase.push(j as f64 / steps_per_cycle as f64);
            self.current.t.push(t);
            self.current.x.push(r.iter().step_by(2).copied().collect());
            self.current
                .y
                .push(r.iter().skip(1).step_by(2).copied().collect());
        }
    }

    pub fn end_cycle(&mut self) {
        self.last = Some(std::mem::replace(&mut self.current, Self::empty()));
    }

    pub fn into_last(self) -> Option<Waveform> {
        self.last
    }
}

/// Sampled time series over the run.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, Default)]
pub struct TimeSeries {
    pub t: Vec<f64>,
    pub centroid_x: Vec<f64>,
    pub centroid_y: Vec<f64>,
    pub driven_x: Vec<f64>,
    pub driven_y: Vec<f64>,
    /// Drive force on bead 0 in y (heave) or torque (torque drive).
    pub drive: Vec<f64>,
    /// Instantaneous drive power (work over the last step / dt).
    pub power: Vec<f64>,
}

impl TimeSeries {
    pub fn push(&mut self, t: f64, r: &[f64], drive: f64, power: f64) {
        let c = centroid(r);
        self.t.push(t);
        self.centroid_x.push(c[0]);
        self.centroid_y.push(c[1]);
        self.driven_x.push(r[0]);
        self.driven_y.push(r[1]);
        self.drive.push(drive);
        self.power.push(power);
    }
}

/// Whether step j (1-based within the cycle) is a sample step for S
/// samples per cycle of N steps: exactly S of them per cycle.
pub fn is_sample_step(j: usize, samples: usize, steps: usize) -> bool {
    (j * samples) / steps != ((j - 1) * samples) / steps
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The main run of heave h0 0.5 at Sp 30, 91 beads, 200 steps per
    /// cycle (the first 20 cycle velocities, rounded): erratic.
    const JUMPY: [f64; 20] = [
        -0.06119, -0.01467, -0.01913, -0.01345, 0.00668, -0.00053, 0.01127, 0.00689, 0.00212,
        0.00767, -0.00437, -0.01112, -0.01512, -0.00582, -0.01648, -0.01868, -0.01318, 0.00619,
        -0.00664, -0.00848,
    ];

    #[test]
    fn a_step_too_long_for_the_stroke_is_erratic() {
        assert!(!erratic(&JUMPY[..ERRATIC_AFTER - 1]), "too early to judge");
        assert!(erratic(&JUMPY));
    }

    #[test]
    fn transients_that_shrink_are_not_erratic() {
        // Slow and monotone (a slow bending mode), fast and oscillating,
        // slow and oscillating, and a settled run at 400 steps per cycle.
        let slow: Vec<f64> = (0..40).map(|k| -0.02 - 0.01 * 0.98_f64.powi(k)).collect();
        let ringing: Vec<f64> = (0..40).map(|k| -0.02 + 0.02 * (-0.7_f64).powi(k)).collect();
        let slow_ringing: Vec<f64> = (0..40)
            .map(|k| -0.02 + 0.004 * 0.9_f64.powi(k) * (1.3 * k as f64).cos())
            .collect();
        let settled = [
            -0.06204, -0.02893, -0.02432, -0.02325, -0.02292, -0.02281, -0.02278, -0.02277,
            -0.02277, -0.02277, -0.02277, -0.02277, -0.02277,
        ];
        for (name, v) in [
            ("slow", &slow[..]),
            ("ringing", &ringing[..]),
            ("slow ringing", &slow_ringing[..]),
            ("settled", &settled[..]),
        ] {
            assert!(!erratic(v), "{name}");
        }
    }

    fn avg(v: f64, p: f64) -> CycleAverage {
        CycleAverage {
            velocity: v,
            velocity_x: v,
            velocity_y: 0.0,
            power: p,
            efficiency: 0.0,
        }
    }

    #[test]
    fn settled_needs_small_change_and_small_remaining_tail() {
        // Geometric approach with ratio 0.5: the tail equals the last change.
        let h: Vec<_> = (0..6).map(|k| avg(1.0 - 0.5f64.powi(k), 2.0)).collect();
        let v = remaining_change(&h, 1e-2, 0.0).unwrap().velocity;
        assert!((v - 0.03125 / 0.96875).abs() < 1e-12, "{v}");
        assert!(!settled(&h, 1e-2, 0.0));
        assert!(settled(&h, 0.05, 0.0));
        // Slow decay (ratio 0.99): a small last change is not enough.
        let slow: Vec<_> = (0..4)
            .map(|k| avg(1.0 - 1e-3 * 0.99f64.powi(k), 1.0))
            .collect();
        assert!(
            !settled(&slow, 1e-4, 0.0),
            "{:?}",
            remaining_change(&slow, 1e-4, 0.0)
        );
        assert!(remaining_change(&h[..2], 1e-2, 0.0).is_none());
    }

    #[test]
    fn peak_tracker_refines_a_sampled_sine() {
        let mut p = PeakTracker::default();
        for k in 0..=20 {
            p.push(0.3 * (2.0 * std::f64::consts::PI * (k as f64 + 0.37) / 20.0).sin());
        }
        assert!((p.amplitude() - 0.3).abs() < 3e-4, "{}", p.amplitude());
    }

    #[test]
    fn sample_steps_are_exactly_s_per_cycle() {
        let n = (1..=200).filter(|&j| is_sample_step(j, 7, 200)).count();
        assert_eq!(n, 7);
        assert_eq!((1..=10).filter(|&j| is_sample_step(j, 10, 10)).count(), 10);
    }

    #[test]
    fn efficiency_matches_definition() {
        // U = 0.1 / 0.5 = 0.2, xi_par = 1 / 2: eta = 0.5 * 0.04 / 0.01.
        assert!((efficiency(0.1, 0.01, 2.0, 0.5) - 2.0).abs() < 1e-12);
        assert_eq!(efficiency(0.1, 0.0, 2.0, 0.5), 0.0);
        let v = unit_efficiency_velocity(0.01, 2.0, 0.5);
        assert!((efficiency(v, 0.01, 2.0, 0.5) - 1.0).abs() < 1e-12, "{v}");
    }
}
