//! Integration tests of the HTTP service (`filament serve`), each run
//! against a real child process on an ephemeral loopback port with its own
//! temporary data directory; one module per behaviour.

mod helpers;

mod access;
mod cancel;
mod crash;
mod errors;
mod events;
mod job_lifecycle;
mod lab_client;
mod limits;
mod numerical;
mod plots;
mod restart;
mod shutdown;
mod sweep;
mod telemetry;
mod validation;
