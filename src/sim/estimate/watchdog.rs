//! The watchdog of a tolerance-driven solve: it stops a run whose cycle
//! velocities jump about instead of settling ([`erratic`]), a state no
//! number of cycles mends, so that the solver can refine the step at once.

use crate::sim::observe::erratic;
use crate::sim::run::Progress;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Watches one run's cycle velocities and trips once they are
/// [`erratic`]: the step is then too long for the stroke, and running on
/// to the cycle limit would spend minutes on a state no result uses. The
/// solver watches each iteration's main run (and stops its companions with
/// it); [`run_all`](super::companions::run_all) watches the half-steps companion, which a step that
/// suits the main run can leave too long.
#[derive(Default)]
pub(super) struct Watchdog {
    velocities: Mutex<Vec<f64>>,
    tripped: AtomicBool,
}

impl Watchdog {
    /// Records the cycle `p` reports and says whether the run is tripped.
    pub(super) fn trips(&self, p: &Progress) -> bool {
        if let Ok(mut v) = self.velocities.lock() {
            v.push(p.last.velocity);
            if erratic(&v) {
                self.tripped.store(true, Ordering::Relaxed);
            }
        }
        self.tripped()
    }

    pub(super) fn tripped(&self) -> bool {
        self.tripped.load(Ordering::Relaxed)
    }
}
