//! Time integrators, one per file, behind the small [`Integrator`] trait.
//!
//! An integrator owns the filament's state and advances it by one fixed
//! step. The loop that drives it, the cycle averages and the optional
//! outputs live in `crate::sim::run` and `crate::sim::observe`.

pub mod implicit;
pub mod paper;

use crate::sim::error::SimError;
use crate::sim::filament::max_link_error;

/// Physical parameters of the discrete filament that an integrator needs.
#[derive(Debug, Clone, Copy)]
pub struct Params {
    pub beads: usize,
    pub dl: f64,
    /// Drag coefficients of an interior bead.
    pub zeta_par: f64,
    pub zeta_perp: f64,
    /// Drag of the two end beads over that of an interior one (1 in the
    /// paper's model, 1/2 in the trapezoid rule).
    pub end_drag: f64,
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
