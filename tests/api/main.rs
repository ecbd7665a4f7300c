//! Integration tests of the HTTP service (`filament serve`), each run
//! against a real child process on an ephemeral loopback port with its own
//! temporary data directory; one module per behaviour.
//!
//! With `FILAMENT_TEST_STORE=postgres` every server keeps its jobs in a
//! throwaway PostgreSQL cluster instead (one database per data directory,
//! so a restart on "the same data" finds its jobs again); `scale` runs
//! several processes on one PostgreSQL whatever that variable says.

mod helpers;
#[path = "../support/pg.rs"]
mod pg;

mod access;
mod bodies;
mod cancel;
mod crash;
mod documented;
mod errors;
mod events;
mod forget;
mod job_lifecycle;
mod lab_client;
mod limits;
mod numerical;
mod pg_access;
mod plots;
mod priority;
mod ready;
mod restart;
mod scale;
mod shutdown;
mod sweep;
mod telemetry;
mod validation;
