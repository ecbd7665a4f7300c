//! Why a run could not produce an answer.
//!
//! Every numerical failure is an error that names its cause and the
//! simulated time it happened at, never NaN in an output.

use crate::sim::theory::TheoryError;
use thiserror::Error;

/// A spec field that failed validation: the field's path and the rule.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {message}")]
pub struct SpecError {
    /// Dotted path of the field, e.g. `drive.amplitude`.
    pub field: String,
    /// The rule it broke and the value it had.
    pub message: String,
}

impl SpecError {
    pub fn new(field: &str, message: impl Into<String>) -> Self {
        SpecError {
            field: field.to_string(),
            message: message.into(),
        }
    }
}

/// `v` when it is finite and > 0, else the error naming `field`.
pub(crate) fn check_positive(field: &str, v: f64) -> Result<f64, SpecError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SpecError::new(
            field,
            format!("must be a finite number > 0; got {v}"),
        ))
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    #[error(transparent)]
    Spec(#[from] SpecError),
    #[error(transparent)]
    Theory(#[from] TheoryError),
    #[error("non-finite position at bead {bead}, t = {t:e}")]
    NonFinite { t: f64, bead: usize },
    #[error("link lengths drifted: relative error {residual:e} at t = {t:e}")]
    ConstraintDrift { t: f64, residual: f64 },
    #[error("time step {dt:e} is above the integrator's stability bound {bound:e}; use at least {min_steps_per_cycle} steps_per_cycle")]
    StepAboveBound {
        dt: f64,
        bound: f64,
        min_steps_per_cycle: usize,
    },
    #[error("nonlinear solve did not converge at t = {t:e} after {iterations} iterations (last correction {residual:e})")]
    NoConvergence {
        t: f64,
        iterations: usize,
        residual: f64,
    },
    #[error("singular linear system at t = {t:e}")]
    Singular { t: f64 },
    #[error("run cancelled after {cycles} cycles")]
    Cancelled { cycles: usize },
}

impl SimError {
    /// A stable machine-readable code for the error's kind.
    pub fn code(&self) -> &'static str {
        match self {
            SimError::Spec(_) => "invalid_field",
            SimError::Theory(_) => "invalid_field",
            SimError::NonFinite { .. } => "non_finite",
            SimError::ConstraintDrift { .. } => "constraint_drift",
            SimError::StepAboveBound { .. } => "step_above_bound",
            SimError::NoConvergence { .. } => "no_convergence",
            SimError::Singular { .. } => "singular",
            SimError::Cancelled { .. } => "cancelled",
        }
    }

    /// Simulated time of a numerical failure, when it has one.
    pub fn time(&self) -> Option<f64> {
        match self {
            SimError::NonFinite { t, .. }
            | SimError::ConstraintDrift { t, .. }
            | SimError::NoConvergence { t, .. }
            | SimError::Singular { t } => Some(*t),
            _ => None,
        }
    }
}
