//! The scenes the experiments run: the paper's constants, the resolution
//! rule of quick and full runs, the typed spec builders (`heave`,
//! `heave_with`, `torque_angle`, `torque_b`) and [`Series`], the runs of
//! one scene along an axis (Sp or h0) as plans keep them.

use super::*;

/// The paper's drag ratio.
pub(super) const GAMMA: f64 = 1.5;
/// The small amplitude of figs. 2 and 3.
pub(super) const SMALL: f64 = 0.01;
pub(super) const COLORS: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// Large amplitude at high Sp: the end angle nears 90 degrees and the
/// time-step error grows (10 % at 200 steps per cycle for h0 = 0.5 at
/// Sp 30), so these scenes take four times the steps.
pub(super) fn hard(h0: f64, sp: f64) -> bool {
    (h0 >= 0.25 && sp >= 12.0) || (h0 >= 0.8 && sp >= 6.0)
}

/// Fewest beads of a quick scene: below about 80 the bead model is not yet
/// in its first-order range (measured at Sp 10, h0 0.01, 100 steps: the
/// observed order in n is 0.50 at 61 beads, 0.68 at 81), and the error
/// estimate then reports the raw values, 4.5 % from the theory there. The
/// count grows as 6 Sp + 21 up to 201 (Sp 30: order 0.45 at 141 beads, raw
/// 6.7 % off; 0.70 at 201, extrapolated within 0.01 %).
pub(super) const QUICK_MIN_BEADS: usize = 81;

/// (beads, steps per cycle) of a scene. Below Sp 2 the steps follow the
/// implicit integrator's default rule (`model::default_steps_per_cycle`:
/// a step at most half the slowest bending mode's relaxation time, else
/// BDF2 leaves its asymptotic range and the extrapolation is not trusted);
/// the quick mode takes half of it.
pub(super) fn resolution(mode: Mode, sp: f64, hard: bool) -> (usize, usize) {
    let factor = if hard { 4 } else { 1 };
    let small_sp = default_steps_per_cycle(sp);
    match mode {
        Mode::Quick => (
            ((6.0 * sp).ceil() as usize + 21).clamp(QUICK_MIN_BEADS, 201),
            (100 * factor).max(small_sp / 2),
        ),
        Mode::Full => (
            default_beads(sp).min(MAX_ESTIMATED_BEADS),
            (200 * factor).max(small_sp),
        ),
    }
}

pub(super) fn spec(
    mode: Mode,
    sp: f64,
    drive: DriveInput,
    ratio: f64,
    hard: bool,
    snaps: Option<usize>,
) -> SpecInput {
    let (beads, steps) = resolution(mode, sp, hard);
    // The paper's own model, whose resolutions `resolution` was tuned for.
    SpecInput {
        drag_ratio: Some(ratio),
        beads: Some(beads),
        discretisation: Some(Discretisation::Paper),
        steps_per_cycle: Some(steps),
        start: Some(Start::Linear),
        outputs: snaps.map(|snapshots| OutputsRequest {
            waveform: Some(WaveformRequest { snapshots }),
            time_series: None,
        }),
        ..SpecInput::new(drive, sp)
    }
}

pub(super) fn heave_with(
    mode: Mode,
    sp: f64,
    h0: f64,
    ratio: f64,
    snaps: Option<usize>,
) -> SpecInput {
    spec(
        mode,
        sp,
        DriveInput::Heave { amplitude: h0 },
        ratio,
        hard(h0, sp),
        snaps,
    )
}

pub(super) fn heave(mode: Mode, sp: f64, h0: f64) -> SpecInput {
    heave_with(mode, sp, h0, GAMMA, None)
}

pub(super) fn torque_angle(mode: Mode, sp: f64, deg: f64) -> SpecInput {
    spec(
        mode,
        sp,
        DriveInput::Torque {
            amplitude: None,
            max_angle_deg: Some(deg),
        },
        GAMMA,
        false,
        None,
    )
}

pub(super) fn torque_b(mode: Mode, sp: f64, b: f64) -> SpecInput {
    spec(
        mode,
        sp,
        DriveInput::Torque {
            amplitude: Some(b),
            max_angle_deg: None,
        },
        GAMMA,
        false,
        None,
    )
}

/// Runs along one axis (Sp or h0): each x with the run planned for it.
pub(super) struct Series(Vec<(f64, RunId)>);

impl Series {
    /// Plans, for each x, the run `job(x)` gives (its label and spec).
    pub(super) fn plan(
        runs: &mut Plan,
        xs: impl IntoIterator<Item = f64>,
        job: impl Fn(f64) -> (String, SpecInput),
    ) -> Series {
        Series(
            xs.into_iter()
                .map(|x| {
                    let (label, spec) = job(x);
                    (x, runs.add(label, spec))
                })
                .collect(),
        )
    }

    /// Each x with its run's outcome, in the order planned.
    pub(super) fn outcomes<'a>(&self, results: &'a Results) -> Vec<(f64, &'a Outcome)> {
        self.0.iter().map(|&(x, id)| (x, results.get(id))).collect()
    }

    /// The xs, in the order planned.
    pub(super) fn xs(&self) -> Vec<f64> {
        self.0.iter().map(|&(x, _)| x).collect()
    }
}

/// Snapshots per cycle: divides the steps per cycle, so they are equally
/// spaced and the first harmonic comes out exactly.
pub(super) fn snapshots(mode: Mode) -> usize {
    match mode {
        Mode::Quick => 10,
        Mode::Full => 20,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapshots_divide_the_steps_per_cycle() {
        for mode in [Mode::Quick, Mode::Full] {
            let (_, steps) = resolution(mode, 4.0, false);
            assert_eq!(steps % snapshots(mode), 0);
        }
    }
}
