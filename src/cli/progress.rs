//! The progress bar of `filament run` on a terminal: cycle, how far the
//! cycle averages still move (the settling change) and an estimate of the
//! time left, on stderr.
//!
//! Invariants:
//! - nothing is drawn unless stderr is a terminal, and nothing before the
//!   run has taken [`DELAY`] (a quick run prints no bar at all);
//! - the bar is cleared when the run ends, so that stderr is left with the
//!   one-line error contract alone;
//! - it only observes: [`Bar::monitor`] never cancels the run.
//!
//! It is fed by the simulator's per-cycle hook (`sim::run::Progress`), the
//! same one the service uses for a job's progress.

use crate::sim::observe::{remaining_change, CycleAverage};
use crate::sim::run::Progress;
use crate::sim::Scene;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How long a run goes before its bar appears.
pub const DELAY: Duration = Duration::from_secs(1);

/// What the bar knows between cycles.
struct State {
    started: Instant,
    /// Cycle averages of the current main run (restarted when a
    /// tolerance-driven solve refines and runs again).
    history: Vec<CycleAverage>,
    main_started: Instant,
    companion_cycles: usize,
    bar: Option<ProgressBar>,
}

/// A progress bar for one `filament run`, or nothing when stderr is not a
/// terminal.
pub struct Bar {
    scene: Scene,
    state: Option<Mutex<State>>,
}

impl Bar {
    /// A bar for a run of `scene` (its settling tolerance and no-swimming
    /// floor); inert when stderr is not a terminal.
    pub fn for_stderr(scene: &Scene) -> Self {
        let now = Instant::now();
        Bar {
            scene: scene.clone(),
            state: std::io::stderr().is_terminal().then(|| {
                Mutex::new(State {
                    started: now,
                    history: Vec::new(),
                    main_started: now,
                    companion_cycles: 0,
                    bar: None,
                })
            }),
        }
    }

    /// The simulator's per-cycle hook; always lets the run go on.
    pub fn monitor(&self, p: &Progress) -> bool {
        let Some(state) = &self.state else {
            return true;
        };
        // A poisoned lock means a panic elsewhere in the run: show nothing more.
        let Ok(mut s) = state.lock() else {
            return true;
        };
        if p.companion {
            s.companion_cycles += 1;
        } else {
            if p.cycles_done == 1 {
                s.history.clear();
                s.main_started = Instant::now();
            }
            s.history.push(p.last);
        }
        if s.bar.is_none() && s.started.elapsed() >= DELAY {
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
                .with_elapsed(s.started.elapsed());
            bar.set_style(
                ProgressStyle::with_template("{spinner} [{elapsed}] cycle {pos}/{len} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            bar.enable_steady_tick(Duration::from_millis(200));
            s.bar = Some(bar);
        }
        let Some(bar) = s.bar.as_ref() else {
            return true;
        };
        if !p.companion {
            bar.set_length(p.max_cycles as u64);
            bar.set_position(p.cycles_done as u64);
        }
        let per_cycle = s.main_started.elapsed().as_secs_f64() / s.history.len().max(1) as f64;
        let still = (s.history.last()).map_or(0.0, |c| self.scene.still_velocity(c.power));
        bar.set_message(message(
            &s.history,
            self.scene.tolerance(),
            still,
            per_cycle,
            p.max_cycles,
            s.companion_cycles,
        ));
        true
    }

    /// Clears the bar from the terminal.
    pub fn finish(&self) {
        if let Some(Ok(s)) = self.state.as_ref().map(Mutex::lock) {
            if let Some(b) = &s.bar {
                b.finish_and_clear();
            }
        }
    }
}

/// Cycles still needed for a change `change` that shrinks by `ratio` per
/// cycle to fall below `tolerance`; None when it does not shrink.
pub fn cycles_to_settle(change: f64, ratio: f64, tolerance: f64) -> Option<f64> {
    if change <= tolerance {
        return Some(0.0);
    }
    (ratio > 0.0 && ratio < 1.0).then(|| (tolerance / change).ln() / ratio.ln())
}

/// Largest relative cycle-to-cycle change of velocity and power over the
/// last `back`-th pair of cycles (1: the last two).
fn relative_change(history: &[CycleAverage], back: usize) -> Option<f64> {
    let k = history.len();
    if k < back + 1 {
        return None;
    }
    let (a, b) = (&history[k - back - 1], &history[k - back]);
    let rel = |x: f64, y: f64| (y - x).abs() / y.abs().max(1e-300);
    Some(rel(a.velocity, b.velocity).max(rel(a.power, b.power)))
}

/// The text after the bar: the settling change and the time left.
fn message(
    history: &[CycleAverage],
    tolerance: f64,
    still: f64,
    seconds_per_cycle: f64,
    max_cycles: usize,
    companion_cycles: usize,
) -> String {
    let mut m = String::new();
    // The simulator's own estimate of what is still to come.
    if let Some(left) = remaining_change(history, tolerance, still) {
        let change = left.velocity.max(left.power);
        m.push_str(&format!(
            "settling change {change:.1e} (tolerance {tolerance:.0e})"
        ));
        let ratio = match (relative_change(history, 1), relative_change(history, 2)) {
            (Some(last), Some(before)) if before > 0.0 => last / before,
            _ => f64::NAN,
        };
        let left_cycles = cycles_to_settle(change, ratio, tolerance)
            .map(|c| c.min(max_cycles.saturating_sub(history.len()) as f64));
        if let Some(c) = left_cycles.filter(|c| c.is_finite()) {
            m.push_str(&format!(
                ", about {} left",
                human(c.ceil() * seconds_per_cycle)
            ));
        }
    } else {
        m.push_str("settling: needs three cycles");
    }
    if companion_cycles > 0 {
        m.push_str(&format!(
            "; error estimate: {companion_cycles} companion cycles"
        ));
    }
    m
}

fn human(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{seconds:.0} s")
    } else if seconds < 5400.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometric_decay_gives_the_cycles_left() {
        // 1e-2 shrinking tenfold per cycle reaches 1e-4 in two cycles.
        let c = cycles_to_settle(1e-2, 0.1, 1e-4).expect("decays");
        assert!((c - 2.0).abs() < 1e-9, "measured {c}, expected 2");
        assert_eq!(cycles_to_settle(1e-5, 0.5, 1e-4), Some(0.0));
        assert_eq!(cycles_to_settle(1e-2, 1.2, 1e-4), None);
    }
}
