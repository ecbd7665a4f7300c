//! How many claims and heartbeats per second a store sustains: the
//! figures behind the README's estimate of how many workers one
//! PostgreSQL serves.
//!
//! Opens the store named by the first argument (a `postgres://` URL or a
//! redb directory), creates `JOBS` queued jobs, then for `SECONDS` runs
//! `THREADS` threads that each claim a job and finish it at once (the
//! store's cost of one job, whatever its run time: claim + finish), and
//! then as long again `THREADS` threads heartbeating held claims in a loop.
//! Prints both rates. No assertion: it reports.
//!
//! ```sh
//! cargo run --release --example store_load -- postgres://postgres@127.0.0.1:5432/filament
//! ```

use filament::service::model::{JobRecord, JobStatus, Progress};
use filament::service::store::{self, NewWork, StoreSpec};
use filament::sim::estimate::Parallel;
use filament::sim::{solve, Scene};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

const JOBS: usize = 20_000;
const THREADS: usize = 8;
const SECONDS: u64 = 10;
const SPEC: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 20,
    "steps_per_cycle": 50, "cycles": 5}"#;

fn main() -> Result<(), String> {
    let target = std::env::args()
        .nth(1)
        .ok_or("usage: store_load postgres://...|DIR")?;
    let store = store::open(&StoreSpec::parse(&target)).map_err(|e| e.to_string())?;
    let spec: filament::sim::SpecInput = serde_json::from_str(SPEC).map_err(|e| e.to_string())?;
    // One real result, stored again for every job: its size is a job's.
    let scene = Scene::from_json(SPEC).map_err(|e| e.to_string())?;
    let result = solve(&scene, &|_| true, Parallel::No).map_err(|e| e.to_string())?;
    let jobs: Vec<JobRecord> = (0..JOBS)
        .map(|_| JobRecord::new(spec.clone(), 5, None))
        .collect();
    for chunk in jobs.chunks(1000) {
        let work = NewWork {
            sweep: None,
            jobs: chunk,
            max_queue: usize::MAX,
        };
        store.create(work, None).map_err(|e| e.to_string())?;
    }
    let lease = Duration::from_secs(60);
    let claims = AtomicU64::new(0);
    let deadline = Instant::now() + Duration::from_secs(SECONDS);
    std::thread::scope(|s| {
        for t in 0..THREADS {
            let (store, claims, result) = (&store, &claims, &result);
            s.spawn(move || {
                while Instant::now() < deadline {
                    match store.claim(&format!("load-{t}"), lease) {
                        Ok(Some(c)) => {
                            let mut done = c.job.clone();
                            done.status = JobStatus::Succeeded;
                            done.result = Some(result.clone());
                            if store.finish(c.held(), &done).unwrap_or(false) {
                                claims.fetch_add(1, Ordering::Relaxed);
                            }
                        }
                        Ok(None) => break,
                        Err(e) => eprintln!("claim: {e}"),
                    }
                }
            });
        }
    });
    let claimed = claims.load(Ordering::Relaxed);
    println!(
        "{} claim+finish per second ({claimed} jobs, {THREADS} threads, {SECONDS} s)",
        claimed / SECONDS
    );
    // Heartbeats: each thread holds one claim and renews it in a loop.
    let beats = AtomicU64::new(0);
    let deadline = Instant::now() + Duration::from_secs(SECONDS);
    std::thread::scope(|s| {
        for t in 0..THREADS {
            let (store, beats) = (&store, &beats);
            s.spawn(move || {
                let Ok(Some(c)) = store.claim(&format!("beat-{t}"), lease) else {
                    return;
                };
                let mut p = Progress::default();
                while Instant::now() < deadline {
                    p.cycles_done += 1;
                    if let Ok(b) = store.heartbeat(c.held(), p, lease) {
                        if b.held {
                            beats.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                }
            });
        }
    });
    let beaten = beats.load(Ordering::Relaxed);
    println!(
        "{} heartbeats per second ({beaten} heartbeats, {THREADS} threads, {SECONDS} s)",
        beaten / SECONDS
    );
    Ok(())
}
