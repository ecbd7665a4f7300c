//! The simulator core: the paper's bead-rod filament, its integrators, the
//! observables and the exact linear theory. Knows nothing of HTTP, storage
//! or async runtimes; `service` depends on it, never the reverse.

pub mod banded;
pub mod constraint;
pub mod drag;
pub mod error;
pub mod estimate;
pub mod filament;
pub mod forces;
pub mod integrate;
pub mod model;
pub mod observe;
pub mod physical;
pub mod run;
pub mod theory;

pub use error::{SimError, SpecError};
pub use estimate::{solve, Estimated};
pub use model::{Scene, SpecInput};
pub use run::{run, run_many, run_with, RunResult};
