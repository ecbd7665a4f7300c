//! Shared fixtures for the integration tests: scenes from JSON, runs that
//! must succeed, and the exact linear theory they are checked against.
#![allow(dead_code)]

use filament::sim::theory::{linear_theory, DriveKind, TheoryResult};
use filament::sim::{run, RunResult, Scene};
use serde_json::Value;

/// A validated scene from a JSON value; panics with the validation message.
pub fn scene(spec: Value) -> Scene {
    Scene::from_json(&spec.to_string()).unwrap_or_else(|e| panic!("invalid spec {spec}: {e}"))
}

/// Runs a spec that must succeed.
pub fn run_ok(spec: Value) -> RunResult {
    let s = scene(spec.clone());
    run(&s).unwrap_or_else(|e| panic!("run failed for {spec}: {e}"))
}

/// Heave theory at drag ratio gamma.
pub fn heave_theory(sp: f64, h0: f64, gamma: f64) -> TheoryResult {
    linear_theory(DriveKind::Heave, sp, h0, gamma).expect("valid theory input")
}

/// Relative difference a / b - 1.
pub fn rel(a: f64, b: f64) -> f64 {
    a / b - 1.0
}

/// Beads that keep the paper's model within 1 % of the continuum at small
/// amplitude (first-order convergence measured in tests/sim/convergence_order.rs).
pub fn accurate_beads(sp: f64) -> usize {
    (120.0 * (1.0 + 0.3 * sp)).ceil() as usize
}
