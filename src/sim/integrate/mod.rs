//! Time integrators, one per file, behind the small [`Integrator`] trait.
//!
//! An integrator owns the filament's state and advances it by one fixed
//! step. The loop that drives it, the cycle averages and the optional
//! outputs live in `crate::sim::run` and `crate::sim::observe`.

pub mod implicit;
pub mod paper;

use crate::sim::error::SimError;
use crate::sim::filament::max_link_error;

/// Physical parameters of the discrete filament that an integrator needs
/// (the drag law is apart: `crate::sim::drag`).
#[derive(Debug, Clone, Copy)]
pub struct Params {
    pub beads: usize,
    pub dl: f64,
    /// Bending constant A of the paper's energy.
    pub bending: f64,
    pub dt: f64,
}

/// The drive acting on the first beads (docs/model.md, "The drives").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Forcing {
    /// y of bead 0 prescribed: h0 sin(omega t).
    Heave { h0: f64, omega: f64 },
    /// A couple of torque B sin(omega t) on beads 0 and 1.
    Torque { b: f64, omega: f64 },
}

impl Forcing {
    /// Prescribed y of bead 0 (heave).
    pub fn heave_y(&self, t: f64) -> f64 {
        match *self {
            Forcing::Heave { h0, omega } => h0 * (omega * t).sin(),
            Forcing::Torque { .. } => 0.0,
        }
    }

    /// Applied torque (torque drive).
    pub fn torque(&self, t: f64) -> f64 {
        match *self {
            Forcing::Torque { b, omega } => b * (omega * t).sin(),
            Forcing::Heave { .. } => 0.0,
        }
    }

    /// The drive's generalised force at time t: the constraint force `mu`
    /// on bead 0 in y (heave) or the applied torque (torque drive).
    pub fn generalised_force(&self, mu: f64, t: f64) -> f64 {
        match self {
            Forcing::Heave { .. } => mu,
            Forcing::Torque { .. } => self.torque(t),
        }
    }

    pub fn is_heave(&self) -> bool {
        matches!(self, Forcing::Heave { .. })
    }
}

/// Fixed-step time integrator of the constrained, overdamped filament.
pub trait Integrator {
    /// Advances the state by one step and returns the work the drive did
    /// on the filament during it.
    fn step(&mut self) -> Result<f64, SimError>;
    /// Bead positions, flat `[x0, y0, x1, y1, ...]`.
    fn positions(&self) -> &[f64];
    /// Current time.
    fn time(&self) -> f64;
    /// The drive's generalised force now: the y-force on bead 0 (heave) or
    /// the torque (torque drive).
    fn drive_force(&self) -> f64;
    /// Changes the drive amplitude from the next step on (used to find the
    /// torque that gives a requested end angle).
    fn set_forcing(&mut self, forcing: Forcing);
}

/// Link length tolerance: beyond this relative error a step has failed.
pub const LINK_TOLERANCE: f64 = 1e-9;

/// Checks a new state for non-finite values and constraint drift.
pub fn check_state(r: &[f64], dl: f64, t: f64) -> Result<f64, SimError> {
    if let Some(k) = r.iter().position(|v| !v.is_finite()) {
        return Err(SimError::NonFinite { t, bead: k / 2 });
    }
    let err = max_link_error(r, dl);
    if err > LINK_TOLERANCE {
        return Err(SimError::ConstraintDrift { t, residual: err });
    }
    Ok(err)
}

/// Checks both integrators' tests share.
#[cfg(test)]
pub(crate) mod testing {
    use super::{Forcing, Integrator};
    use crate::sim::filament::max_link_error;

    /// A heave of amplitude `h0` and a torque of amplitude `b` at `omega`.
    pub fn drives(h0: f64, b: f64, omega: f64) -> [Forcing; 2] {
        [Forcing::Heave { h0, omega }, Forcing::Torque { b, omega }]
    }

    /// Steps `sim` and returns the largest distance any coordinate moved
    /// from where it started and the total |work| the drive did.
    pub fn drift_and_work(sim: &mut dyn Integrator, steps: usize) -> (f64, f64) {
        let r0 = sim.positions().to_vec();
        let mut work = 0.0;
        for _ in 0..steps {
            work += sim.step().expect("step").abs();
        }
        let moved = r0
            .iter()
            .zip(sim.positions())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (moved, work)
    }

    /// Over `steps` steps, the largest relative link error, the largest
    /// distance of y_0 from the heave's h0 sin(omega t) (0 for a torque),
    /// and the largest |y| of any bead but the first.
    pub struct Excursion {
        pub link_error: f64,
        pub heave_error: f64,
        pub max_y: f64,
    }

    pub fn excursion(
        sim: &mut dyn Integrator,
        forcing: Forcing,
        dl: f64,
        steps: usize,
    ) -> Excursion {
        let mut e = Excursion {
            link_error: 0.0,
            heave_error: 0.0,
            max_y: 0.0,
        };
        for _ in 0..steps {
            sim.step().expect("step");
            let r = sim.positions();
            e.link_error = e.link_error.max(max_link_error(r, dl));
            if forcing.is_heave() {
                let off = (r[1] - forcing.heave_y(sim.time())).abs();
                e.heave_error = e.heave_error.max(off);
            }
            e.max_y = r
                .iter()
                .skip(3)
                .step_by(2)
                .fold(e.max_y, |m, y| m.max(y.abs()));
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::filament::straight;

    #[test]
    fn each_drive_has_its_own_coordinate_and_force() {
        let (omega, t) = (3.0, 0.4);
        let heave = Forcing::Heave { h0: 0.2, omega };
        let torque = Forcing::Torque { b: 5.0, omega };
        assert_eq!(heave.heave_y(t), 0.2 * (omega * t).sin());
        assert_eq!(heave.torque(t), 0.0);
        assert_eq!(torque.torque(t), 5.0 * (omega * t).sin());
        assert_eq!(torque.heave_y(t), 0.0);
        // The heave's generalised force is the constraint force mu; the
        // torque drive's is the torque, whatever mu.
        assert_eq!(heave.generalised_force(-1.25, t), -1.25);
        assert_eq!(torque.generalised_force(-1.25, t), torque.torque(t));
        assert!(heave.is_heave() && !torque.is_heave());
    }

    #[test]
    fn check_state_refuses_non_finite_beads_and_stretched_links() {
        let dl = 1.0 / 4.0;
        let r = straight(5);
        assert!(check_state(&r, dl, 0.0).expect("straight") < 1e-15);
        let mut bad = r.clone();
        bad[7] = f64::NAN;
        assert_eq!(
            check_state(&bad, dl, 0.5),
            Err(SimError::NonFinite { t: 0.5, bead: 3 })
        );
        let mut long = r.clone();
        long[8] += 10.0 * LINK_TOLERANCE * dl;
        match check_state(&long, dl, 0.5) {
            Err(SimError::ConstraintDrift { t, residual }) => {
                assert_eq!(t, 0.5);
                assert!(residual > LINK_TOLERANCE, "{residual}");
            }
            other => panic!("expected constraint_drift, got {other:?}"),
        }
        let mut within = r;
        within[8] += 0.1 * LINK_TOLERANCE * dl;
        assert!(check_state(&within, dl, 0.5).is_ok());
    }
}
