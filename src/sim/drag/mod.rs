//! The drag law: how the beads' velocities follow from the forces on them.
//!
//! The bead chain, its bending, its links, its drives and its observables
//! are the same under every law; only this relation changes (docs/model.md,
//! "Hydrodynamics"). Two laws:
//! - [`LocalDrag`], resistive force theory (the paper's): each bead feels
//!   only its own velocity, F_i = -(xi_par t t + xi_perp n n)_i v_i, with
//!   the drag ratio standing in for the filament's thickness;
//! - [`Rpy`], hydrodynamic interactions between the beads as spheres of
//!   radius a: V = M(X) F with the Rotne-Prager-Yamakawa mobility, dense and
//!   positive definite for every configuration.
//!
//! A scene has one [`DragLaw`]; `run` picks the integrator's linear algebra
//! from it once (a banded step for the local law, a dense one for RPY:
//! `integrate::implicit`), and nothing downstream asks which law it is.

pub mod local;
pub mod rpy;

pub use local::LocalDrag;
pub use rpy::Rpy;

/// The drag law of a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DragLaw {
    Local(LocalDrag),
    Rpy(Rpy),
}
