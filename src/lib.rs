//! filament: elastohydrodynamics of a driven elastic filament (the
//! "one-armed swimmer"). `sim` is the simulator core; `cli` holds what the
//! command-line subcommands do; `bench` the benchmark table.
pub mod bench;
pub mod cli;
pub mod service;
pub mod sim;
