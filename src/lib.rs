//! filament: elastohydrodynamics of a driven elastic filament (the
//! "one-armed swimmer").
//!
//! What each cargo feature gives (all are on by default; the binary needs
//! `cli`):
//!
//! | module | feature | what it is |
//! |---|---|---|
//! | [`sim`] | always | the simulator core and the linear theory |
//! | [`version`], [`provenance`] | always | the build's version; timestamps and "measured on" lines |
//! | `plot` | `plot` (on with any of the three below) | self-contained SVG plots |
//! | `service` | `service` | the HTTP service, its workers and job stores (axum, tokio, redb, PostgreSQL) |
//! | `bench` | `bench` | the speed table and the work-precision study |
//! | `reproduce` | `reproduce` | the paper's experiments |
//! | `cli` | `cli` (turns on the three above) | what the subcommands do; the argument grammar (clap) |
//!
//! `filament = { version = "...", default-features = false }` is the
//! simulator and the theory alone: no HTTP, async runtime, storage or
//! argument parser is compiled.
#[cfg(feature = "bench")]
pub mod bench;
#[cfg(feature = "cli")]
pub mod cli;
#[cfg(feature = "plot")]
pub mod plot;
pub mod provenance;
#[cfg(feature = "reproduce")]
pub mod reproduce;
#[cfg(feature = "service")]
pub mod service;
pub mod sim;
pub mod version;
