//! filament: elastohydrodynamics of a driven elastic filament (the
//! "one-armed swimmer"). `sim` is the simulator core; `cli` holds what the
//! command-line subcommands do; `bench` the benchmark table; `plot` the SVG
//! plots; `reproduce` the paper's experiments.
pub mod bench;
pub mod cli;
pub mod plot;
pub mod reproduce;
pub mod service;
pub mod sim;
pub mod version;
