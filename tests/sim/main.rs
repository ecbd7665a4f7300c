//! The physics tests in one binary (one link of the crate instead of ten):
//! each module checks one behaviour of the simulator core against the
//! exact linear theory, a conservation law, an invariance or convergence
//! in resolution. Run one with `cargo test --test sim MODULE::`.

mod common;
mod convergence_order;
mod determinism;
mod error_estimate;
mod extreme_scenes;
mod hard_corner;
mod honest_error_bars;
mod linear_theory_agreement;
mod no_numerical_swimming;
mod physical_units;
mod rpy;
mod spec_limits;
mod start_invariance;
mod torque_drive;
mod warm_start;
