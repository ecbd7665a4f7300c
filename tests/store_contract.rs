//! The store contract, run against both backends: the embedded redb store
//! and PostgreSQL (a throwaway cluster; skipped with a printed line when
//! PostgreSQL is not installed, unless FILAMENT_REQUIRE_PG is set).
//!
//! Each contract is one function over `&dyn Store`, called once per
//! backend: a sweep and its jobs are created together and counted by the
//! store; the queue limit stores nothing; claims take the oldest job and
//! never the same job twice, even from concurrent threads; heartbeat,
//! finish and release are fenced by the attempt number; a lease that
//! expires is reclaimed within two lease periods; cancels end queued jobs
//! and flag running ones; lists page by cursor with a status filter;
//! sweeps list newest first, paged, with their derived status counted by
//! the store and filtered by it; deletes take only ended jobs and sweeps
//! (a sweep with its points, a sweep's point never alone) and leave the
//! counts, lists and queue as if they had never been; a keyed submission
//! creates once per key until the key expires, and a full queue stores no
//! key.

#[path = "support/pg.rs"]
mod pg;

use filament::service::model::{JobRecord, JobStatus, Progress, SweepPoint, SweepRecord};
use filament::service::store::{
    Created, Deleted, JobsPage, KeyHold, Keyed, ListOrder, NewWork, PgStore, RedbStore, Store,
    Submitted, SweepEntry, IDEMPOTENCY_TTL,
};
use filament::service::sweep::{RangeInput, VaryInput};
use filament::sim::estimate::Parallel;
use filament::sim::{solve, Estimated, Scene};
use std::collections::HashSet;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn spec() -> filament::sim::SpecInput {
    serde_json::from_value(serde_json::json!({
        "drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0
    }))
    .expect("spec")
}

/// A real (coarse) result whose velocity is `velocity`, so that a store
/// is seen to keep the bits of a value it did not compute.
fn result(velocity: f64) -> Estimated {
    static RUN: std::sync::OnceLock<Estimated> = std::sync::OnceLock::new();
    let mut r = RUN
        .get_or_init(|| {
            let scene = Scene::from_json(
                r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "beads": 5,
                    "steps_per_cycle": 20, "cycles": 3}"#,
            )
            .expect("scene");
            solve(&scene, &|_| true, Parallel::No).expect("run")
        })
        .clone();
    r.run.cycle_averages.velocity = velocity;
    r
}

fn jobs(n: usize, sweep: Option<&str>) -> Vec<JobRecord> {
    (0..n)
        .map(|_| JobRecord::new(spec(), 20, sweep.map(str::to_string)))
        .collect()
}

fn sweep_of(id: &str, jobs: &[JobRecord]) -> SweepRecord {
    SweepRecord {
        id: id.to_string(),
        created_at: "2026-01-01T00:00:00.000Z".into(),
        base: spec(),
        vary: VaryInput {
            sp: Some(RangeInput::List(vec![1.0])),
            ..VaryInput::default()
        },
        points: jobs
            .iter()
            .map(|j| SweepPoint {
                job_id: j.id.clone(),
                sp: 4.0,
                amplitude: Some(0.1),
                max_angle_deg: None,
                drag_ratio: 1.5,
                model: filament::sim::model::HydrodynamicsModel::Local,
                radius: None,
            })
            .collect(),
        cancel_requested: false,
    }
}

const LEASE: Duration = Duration::from_secs(30);

/// Runs `check` against a fresh redb store and a fresh PostgreSQL database.
fn both(name: &str, check: impl Fn(&dyn Store)) {
    let dir = std::env::temp_dir().join(format!("filament-contract-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    {
        let redb = RedbStore::open(&dir).expect("open redb");
        check(&redb);
    }
    let _ = std::fs::remove_dir_all(&dir);
    if let Some(c) = pg::cluster(name) {
        let url = c.new_database(name);
        let store = PgStore::connect(&url).unwrap_or_else(|e| panic!("connect {url}: {e}"));
        check(&store);
    }
}

#[test]
fn sweep_and_jobs_are_created_together_and_counted() {
    both("create", |s| {
        let js = jobs(3, Some("swp-a"));
        let sw = sweep_of("swp-a", &js);
        assert_eq!(create(s, Some(&sw), &js, 100), Created::Yes);
        let got = s.get_sweep("swp-a").expect("get").expect("stored");
        assert_eq!(got, sw);
        let ids: Vec<String> = js.iter().map(|j| j.id.clone()).collect();
        let back = s.get_jobs(&ids).expect("get jobs");
        assert_eq!(back, js, "jobs read back as written, in the order asked");
        let c = s.counts().expect("counts");
        assert_eq!((c.get(JobStatus::Queued), c.sweeps), (3, 1));
        assert!(s.get_job("job-none").expect("get").is_none());
    });
}

#[test]
fn queue_limit_stores_nothing() {
    both("limit", |s| {
        assert_eq!(create(s, None, &jobs(2, None), 3), Created::Yes);
        let js = jobs(2, Some("swp-b"));
        let r = create(s, Some(&sweep_of("swp-b", &js)), &js, 3);
        assert_eq!(r, Created::QueueFull { queued: 2 });
        assert!(s.get_sweep("swp-b").expect("get").is_none());
        assert!(s.get_job(&js[0].id).expect("get").is_none());
        assert_eq!(s.counts().expect("counts").get(JobStatus::Queued), 2);
    });
}

#[test]
fn claims_take_the_oldest_and_never_one_job_twice() {
    both("claims", |s| {
        let js = jobs(24, None);
        create(s, None, &js, 100);
        let first = s.claim("w", LEASE).expect("claim").expect("a job");
        assert_eq!(first.job.id, js[0].id, "the oldest job first");
        assert_eq!((first.job.status, first.attempt), (JobStatus::Running, 1));
        let claimed = std::sync::Mutex::new(vec![first.job.id.clone()]);
        std::thread::scope(|scope| {
            for t in 0..4 {
                let claimed = &claimed;
                scope.spawn(move || {
                    while let Some(c) = s.claim(&format!("w{t}"), LEASE).expect("claim") {
                        claimed.lock().expect("lock").push(c.job.id);
                    }
                });
            }
        });
        let claimed = claimed.into_inner().expect("lock");
        let unique: HashSet<&String> = claimed.iter().collect();
        assert_eq!(
            (claimed.len(), unique.len()),
            (24, 24),
            "each job claimed once"
        );
        assert_eq!(s.counts().expect("counts").get(JobStatus::Running), 24);
    });
}

#[test]
fn writes_are_fenced_by_the_attempt_number() {
    both("fencing", |s| {
        let js = jobs(1, None);
        create(s, None, &js, 10);
        let short = Duration::from_millis(200);
        let a = s.claim("a", short).expect("claim").expect("job");
        std::thread::sleep(Duration::from_millis(400));
        let b = s
            .claim("b", LEASE)
            .expect("claim")
            .expect("the expired job");
        assert_eq!((b.job.id.as_str(), b.attempt), (js[0].id.as_str(), 2));
        let p = Progress {
            fraction: 0.5,
            cycles_done: 10,
            max_cycles: 20,
        };
        assert!(!s.heartbeat(a.held(), p, LEASE).expect("beat").held);
        assert!(s.heartbeat(b.held(), p, LEASE).expect("beat").held);
        assert_eq!(s.get_job(&b.job.id).expect("get").expect("job").progress, p);
        let mut done = a.job.clone();
        done.status = JobStatus::Succeeded;
        done.result = Some(result(1.0));
        assert!(
            !s.finish(a.held(), &done).expect("finish"),
            "a's claim is gone"
        );
        assert!(!s.release(a.held()).expect("release"));
        done.result = Some(result(0.1 + 0.2));
        assert!(s.finish(b.held(), &done).expect("finish"));
        let stored = s.get_job(&b.job.id).expect("get").expect("job");
        assert_eq!(stored.result, done.result, "b's result, bit for bit");
        assert_eq!(stored.status, JobStatus::Succeeded);
        assert!(!s.finish(b.held(), &done).expect("again"), "final is final");
        assert!(s.claim("c", LEASE).expect("claim").is_none());
    });
}

#[test]
fn an_expired_lease_is_reclaimed_within_two_lease_periods() {
    both("lease", |s| {
        create(s, None, &jobs(1, None), 10);
        let lease = Duration::from_secs(1);
        let a = s.claim("dead", lease).expect("claim").expect("job");
        let start = Instant::now();
        let b = loop {
            if let Some(b) = s.claim("alive", lease).expect("claim") {
                break b;
            }
            assert!(
                start.elapsed() < 2 * lease,
                "not reclaimed within two leases"
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        let took = start.elapsed();
        assert_eq!((b.job.id, b.attempt), (a.job.id, 2));
        assert!(
            took >= lease - Duration::from_millis(100),
            "reclaimed before expiry: {took:?}"
        );
    });
}

#[test]
fn release_requeues_and_cancels_end_or_flag() {
    both("cancel", |s| {
        let js = jobs(3, None);
        create(s, None, &js, 10);
        let c = s.claim("w", LEASE).expect("claim").expect("job");
        assert!(s.release(c.held()).expect("release"));
        let back = s.get_job(&c.job.id).expect("get").expect("job");
        assert_eq!((back.status, back.started_at), (JobStatus::Queued, None));
        let c = s.claim("w", LEASE).expect("claim").expect("job again");
        assert_eq!((c.job.id.as_str(), c.attempt), (js[0].id.as_str(), 2));

        let r = s.cancel_job(&js[0].id).expect("cancel").expect("known");
        assert_eq!(
            (r.before, r.job.status, r.job.cancel_requested),
            (JobStatus::Running, JobStatus::Running, true)
        );
        let beat = s
            .heartbeat(c.held(), Progress::default(), LEASE)
            .expect("beat");
        assert!(beat.held && beat.cancel_requested);
        let q = s.cancel_job(&js[1].id).expect("cancel").expect("known");
        assert_eq!(
            (q.before, q.job.status),
            (JobStatus::Queued, JobStatus::Cancelled)
        );
        let again = s.cancel_job(&js[1].id).expect("cancel").expect("known");
        assert_eq!(again.before, JobStatus::Cancelled);
        assert!(s.cancel_job("job-none").expect("cancel").is_none());
        // The one left queued is claimed; the cancelled one never is, and
        // the running one flagged for cancel stays with its worker.
        let n = s.claim("w", LEASE).expect("claim").expect("job");
        assert_eq!(n.job.id, js[2].id);
        assert!(s.claim("w", LEASE).expect("claim").is_none());
        let flagged = s.get_job(&js[0].id).expect("get").expect("job");
        assert_eq!(
            (flagged.status, flagged.cancel_requested),
            (JobStatus::Running, true)
        );
        assert!(
            s.heartbeat(c.held(), Progress::default(), LEASE)
                .expect("beat")
                .held,
            "the cancel left the claim with its worker"
        );
    });
}

#[test]
fn sweep_cancel_ends_queued_points_and_flags_running_ones() {
    both("sweep-cancel", |s| {
        let js = jobs(3, Some("swp-c"));
        create(s, Some(&sweep_of("swp-c", &js)), &js, 10);
        let c = s.claim("w", LEASE).expect("claim").expect("job");
        assert!(s.cancel_sweep("swp-c").expect("cancel"));
        assert!(!s.cancel_sweep("swp-none").expect("cancel"));
        assert!(
            s.get_sweep("swp-c")
                .expect("get")
                .expect("sweep")
                .cancel_requested
        );
        let ids: Vec<String> = js.iter().map(|j| j.id.clone()).collect();
        let st: Vec<(JobStatus, bool)> = s
            .get_jobs(&ids)
            .expect("get")
            .iter()
            .map(|j| (j.status, j.cancel_requested))
            .collect();
        assert_eq!(
            st,
            vec![
                (JobStatus::Running, true),
                (JobStatus::Cancelled, false),
                (JobStatus::Cancelled, false)
            ]
        );
        assert_eq!(c.job.id, js[0].id);
    });
}

/// Stores `jobs` (and `sweep`) with no idempotency key.
fn create(
    s: &dyn Store,
    sweep: Option<&SweepRecord>,
    jobs: &[JobRecord],
    max_queue: usize,
) -> Created {
    match submit(s, None, sweep, jobs, max_queue) {
        Submitted::New(c) => c,
        Submitted::Existing(k) => panic!("a submission without a key found {k:?}"),
    }
}

/// Stores `jobs` (and `sweep`) under `keyed`, remembered for `ttl`.
fn create_keyed(
    s: &dyn Store,
    keyed: &Keyed,
    ttl: Duration,
    sweep: Option<&SweepRecord>,
    jobs: &[JobRecord],
    max_queue: usize,
) -> Submitted {
    let key = KeyHold {
        keyed: keyed.clone(),
        ttl,
    };
    submit(s, Some(&key), sweep, jobs, max_queue)
}

fn submit(
    s: &dyn Store,
    key: Option<&KeyHold>,
    sweep: Option<&SweepRecord>,
    jobs: &[JobRecord],
    max_queue: usize,
) -> Submitted {
    let work = NewWork {
        sweep,
        jobs,
        max_queue,
    };
    s.create(work, key).expect("create")
}

/// The ids of every job, listed in `order` three at a time, each page
/// after (or before, newest first) the last one's cursor; lists carry no
/// results.
fn every_page(s: &dyn Store, order: ListOrder) -> Vec<String> {
    let mut seen = Vec::new();
    let mut cursor: Option<String> = None;
    loop {
        let page = s
            .list_jobs(JobsPage {
                status: None,
                order,
                cursor: cursor.as_deref(),
                limit: 3,
            })
            .expect("list");
        if page.is_empty() {
            return seen;
        }
        assert!(
            page.iter().all(|j| j.result.is_none()),
            "no results in lists"
        );
        cursor = page.last().map(|j| j.id.clone());
        seen.extend(page.into_iter().map(|j| j.id));
    }
}

#[test]
fn lists_page_by_cursor_with_a_status_filter() {
    both("list", |s| {
        let js = jobs(7, None);
        create(s, None, &js, 100);
        for _ in 0..2 {
            s.claim("w", LEASE).expect("claim").expect("job");
        }
        let seen = every_page(s, ListOrder::Oldest);
        let all: Vec<String> = js.iter().map(|j| j.id.clone()).collect();
        assert_eq!(seen, all, "every job once, in creation order");
        use JobStatus::{Queued, Running};
        use ListOrder::{Newest, Oldest};
        assert_eq!(listed(s, Some(Queued), Oldest, None, 100), all[2..]);
        assert_eq!(listed(s, Some(Queued), Oldest, Some(&all[3]), 2), all[4..6]);
        assert_eq!(listed(s, Some(Running), Oldest, None, 100).len(), 2);

        // Newest first: the same jobs backwards, a page before its cursor.
        let newest = every_page(s, Newest);
        let backwards: Vec<String> = all.iter().rev().cloned().collect();
        assert_eq!(newest, backwards, "every job once, newest first");
        assert_eq!(
            listed(s, Some(Queued), Newest, Some(&all[5]), 2),
            vec![all[4].clone(), all[3].clone()],
            "queued jobs before the cursor, newest first"
        );
    });
}

/// The ids of one page of jobs.
fn listed(
    s: &dyn Store,
    status: Option<JobStatus>,
    order: ListOrder,
    cursor: Option<&str>,
    limit: usize,
) -> Vec<String> {
    let page = JobsPage {
        status,
        order,
        cursor,
        limit,
    };
    let jobs = s.list_jobs(page).expect("list");
    jobs.into_iter().map(|j| j.id).collect()
}

/// Ends a job a worker holds with `status`.
fn end_claimed(s: &dyn Store, status: JobStatus) {
    let c = s.claim("w", LEASE).expect("claim").expect("a queued job");
    let mut done = c.job.clone();
    done.status = status;
    assert!(s.finish(c.held(), &done).expect("finish"));
}

fn ids_and_status(page: &[SweepEntry]) -> Vec<(String, JobStatus)> {
    page.iter()
        .map(|e| (e.record.id.clone(), e.status()))
        .collect()
}

#[test]
fn sweeps_list_newest_first_by_derived_status() {
    both("sweep-list", |s| {
        let new_sweep = |id: &str, n: usize| {
            let js = jobs(n, Some(id));
            create(s, Some(&sweep_of(id, &js)), &js, 100);
        };
        new_sweep("swp-1", 1);
        end_claimed(s, JobStatus::Succeeded);
        new_sweep("swp-2", 2);
        end_claimed(s, JobStatus::Failed);
        end_claimed(s, JobStatus::Succeeded);
        new_sweep("swp-3", 2);
        s.claim("w", LEASE).expect("claim").expect("job");
        new_sweep("swp-4", 2);
        assert!(s.cancel_sweep("swp-4").expect("cancel"));
        new_sweep("swp-5", 3);

        use JobStatus::*;
        let expected: Vec<(String, JobStatus)> = [
            ("swp-5", Queued),
            ("swp-4", Cancelled),
            ("swp-3", Running),
            ("swp-2", Failed),
            ("swp-1", Succeeded),
        ]
        .iter()
        .map(|(id, st)| (id.to_string(), *st))
        .collect();
        let all = s.list_sweeps(None, None, 100).expect("list");
        assert_eq!(ids_and_status(&all), expected, "newest first");
        let progress: Vec<(usize, usize)> =
            all.iter().map(|e| (e.tally.done, e.tally.total)).collect();
        assert_eq!(progress, vec![(0, 3), (2, 2), (0, 2), (2, 2), (1, 1)]);
        assert_eq!(all[0].record.points.len(), 3, "the record as stored");

        let mut seen = Vec::new();
        let mut before: Option<String> = None;
        loop {
            let page = s.list_sweeps(None, before.as_deref(), 2).expect("list");
            if page.is_empty() {
                break;
            }
            assert!(page.len() <= 2);
            before = page.last().map(|e| e.record.id.clone());
            seen.extend(ids_and_status(&page));
        }
        assert_eq!(seen, expected, "pages by cursor, every sweep once");

        for (id, st) in &expected {
            let only = s.list_sweeps(Some(*st), None, 100).expect("list");
            assert_eq!(ids_and_status(&only), vec![(id.clone(), *st)], "{st:?}");
        }
        let older = s
            .list_sweeps(Some(Running), Some("swp-3"), 100)
            .expect("list");
        assert!(older.is_empty(), "the filter and the cursor together");
        let limited = s.list_sweeps(None, Some("swp-4"), 1).expect("list");
        assert_eq!(ids_and_status(&limited), expected[2..3].to_vec());
    });
}

#[test]
fn deletes_take_only_what_has_ended() {
    both("delete", |s| {
        let lone = jobs(2, None);
        create(s, None, &lone, 100);
        end_claimed(s, JobStatus::Succeeded); // lone[0]
        assert_eq!(s.delete_job("job-none").expect("delete"), Deleted::NotFound);
        assert_eq!(
            s.delete_job(&lone[1].id).expect("delete"),
            Deleted::NotEnded(JobStatus::Queued)
        );
        let running = s.claim("w", LEASE).expect("claim").expect("lone[1]");
        assert_eq!(
            s.delete_job(&lone[1].id).expect("delete"),
            Deleted::NotEnded(JobStatus::Running)
        );
        assert_eq!(s.delete_job(&lone[0].id).expect("delete"), Deleted::Yes);
        assert_eq!(s.get_job(&lone[0].id).expect("get"), None);
        assert_eq!(s.delete_job(&lone[0].id).expect("again"), Deleted::NotFound);

        let pts = jobs(2, Some("swp-d"));
        create(s, Some(&sweep_of("swp-d", &pts)), &pts, 100);
        end_claimed(s, JobStatus::Failed); // pts[0]
        assert_eq!(
            s.delete_job(&pts[0].id).expect("delete"),
            Deleted::InSweep("swp-d".into()),
            "an ended point goes only with its sweep"
        );
        assert_eq!(
            s.delete_sweep("swp-d").expect("delete"),
            Deleted::NotEnded(JobStatus::Running)
        );
        assert_eq!(
            s.delete_sweep("swp-none").expect("delete"),
            Deleted::NotFound
        );
        assert!(s.cancel_sweep("swp-d").expect("cancel"));
        assert_eq!(s.delete_sweep("swp-d").expect("delete"), Deleted::Yes);
        assert_eq!(s.get_sweep("swp-d").expect("get"), None);
        let ids: Vec<String> = pts.iter().map(|j| j.id.clone()).collect();
        assert!(
            s.get_jobs(&ids).expect("get").is_empty(),
            "its points went too"
        );
        assert!(s.list_sweeps(None, None, 100).expect("list").is_empty());

        let left: Vec<String> = s
            .list_jobs(JobsPage {
                status: None,
                order: ListOrder::Oldest,
                cursor: None,
                limit: 100,
            })
            .expect("list")
            .into_iter()
            .map(|j| j.id)
            .collect();
        assert_eq!(
            left,
            vec![lone[1].id.clone()],
            "only the running job is left"
        );
        let c = s.counts().expect("counts");
        assert_eq!(
            (
                c.get(JobStatus::Running),
                c.get(JobStatus::Succeeded),
                c.sweeps
            ),
            (1, 0, 0)
        );
        assert_eq!(c.jobs.values().sum::<u64>(), 1);
        assert!(
            s.claim("w", LEASE).expect("claim").is_none(),
            "nothing queued"
        );
        let mut done = running.job.clone();
        done.status = JobStatus::Succeeded;
        assert!(s.finish(running.held(), &done).expect("finish"));
        assert_eq!(s.delete_job(&running.job.id).expect("delete"), Deleted::Yes);
        assert!(s
            .list_jobs(JobsPage {
                status: None,
                order: ListOrder::Oldest,
                cursor: None,
                limit: 100
            })
            .expect("list")
            .is_empty());
    });
}

#[test]
fn keyed_submissions_create_once_per_key_until_it_expires() {
    both("keyed", |s| {
        let keyed = |key: &str, hash: &str, js: &[JobRecord]| Keyed {
            key: key.to_string(),
            body_hash: hash.to_string(),
            resource_id: js[0].id.clone(),
        };
        let a = jobs(1, None);
        let ka = keyed("jobs:k1", "h1", &a);
        assert_eq!(
            create_keyed(s, &ka, IDEMPOTENCY_TTL, None, &a, 100),
            Submitted::New(Created::Yes)
        );
        let b = jobs(1, None);
        let kb = keyed("jobs:k1", "h2", &b);
        assert_eq!(
            create_keyed(s, &kb, IDEMPOTENCY_TTL, None, &b, 100),
            Submitted::Existing(ka.clone()),
            "the first submission's id and hash"
        );
        assert_eq!(s.get_job(&b[0].id).expect("get"), None, "nothing created");
        let other = keyed("sweeps:k1", "h1", &b);
        assert_eq!(
            create_keyed(s, &other, IDEMPOTENCY_TTL, None, &b, 100),
            Submitted::New(Created::Yes)
        );

        // Expired: the key names the new submission from then on.
        std::thread::sleep(Duration::from_millis(120));
        let c = jobs(1, None);
        let kc = keyed("jobs:k1", "h3", &c);
        let short = Duration::from_millis(50);
        assert_eq!(
            create_keyed(s, &kc, short, None, &c, 100),
            Submitted::New(Created::Yes)
        );
        assert_eq!(
            create_keyed(s, &kb, IDEMPOTENCY_TTL, None, &b, 100),
            Submitted::Existing(kc)
        );

        // A full queue stores neither the jobs nor the key.
        let queued = s.counts().expect("counts").get(JobStatus::Queued) as usize;
        let d = jobs(2, None);
        let kd = keyed("jobs:k2", "h4", &d);
        assert_eq!(
            create_keyed(s, &kd, IDEMPOTENCY_TTL, None, &d, queued + 1),
            Submitted::New(Created::QueueFull {
                queued: queued as u64
            })
        );
        assert_eq!(
            create_keyed(s, &kd, IDEMPOTENCY_TTL, None, &d, 100),
            Submitted::New(Created::Yes)
        );
        let sw = jobs(2, Some("swp-k"));
        let ks = keyed("sweeps:k3", "h5", &sw);
        let ks = Keyed {
            resource_id: "swp-k".into(),
            ..ks
        };
        assert_eq!(
            create_keyed(
                s,
                &ks,
                IDEMPOTENCY_TTL,
                Some(&sweep_of("swp-k", &sw)),
                &sw,
                100
            ),
            Submitted::New(Created::Yes)
        );
        assert!(s.get_sweep("swp-k").expect("get").is_some());
    });
}

#[test]
fn signals_wake_a_waiting_worker() {
    both("signals", |s| {
        // Let PostgreSQL's LISTEN connection settle (it wakes once when it
        // connects, in case it missed something).
        std::thread::sleep(Duration::from_millis(1000));
        let signals = Arc::clone(s.signals());
        let waiter = std::thread::spawn(move || {
            let start = Instant::now();
            signals.wait_for_work(Duration::from_secs(20));
            start.elapsed()
        });
        std::thread::sleep(Duration::from_millis(300));
        create(s, None, &jobs(1, None), 10);
        let waited = waiter.join().expect("waiter");
        assert!(
            waited < Duration::from_secs(20),
            "woken by the submission, not the timeout: {waited:?}"
        );
    });
}

#[test]
fn tls_when_the_url_says_sslmode_require() {
    let Some((cluster, ca)) = pg::own_tls_cluster("tls_when_the_url_says_sslmode_require") else {
        return;
    };
    let url = cluster.new_database("tls");
    // The server takes TCP over TLS only: a plain connection is refused...
    let plain = PgStore::connect(&url);
    assert!(
        plain.is_err(),
        "a plain connection to a TLS-only server was accepted"
    );
    // ...and one that asks for TLS, trusting the test CA, works.
    std::env::set_var("PGSSLROOTCERT", &ca);
    let store = PgStore::connect(&format!("{url}?sslmode=require"))
        .unwrap_or_else(|e| panic!("connect with sslmode=require: {e}"));
    create(&store, None, &jobs(1, None), 10);
    let c = store
        .claim("w", LEASE)
        .expect("claim over TLS")
        .expect("a job");
    assert_eq!(c.attempt, 1);
}

#[test]
fn a_cancel_leaves_a_running_job_with_its_worker() {
    both("cancel-keeps-lease", |s| {
        let js = jobs(1, None);
        create(s, None, &js, 10);
        let c = s.claim("w", LEASE).expect("claim").expect("job");
        s.cancel_job(&c.job.id).expect("cancel").expect("known");
        // No one else may take it (its lease holds) until its worker ends it.
        assert!(s.claim("other", LEASE).expect("claim").is_none());
        let flagged = s.get_job(&c.job.id).expect("get").expect("job");
        assert_eq!(
            (flagged.status, flagged.cancel_requested),
            (JobStatus::Running, true)
        );
        let mut end = c.job.clone();
        end.status = JobStatus::Cancelled;
        assert!(s.finish(c.held(), &end).expect("finish"));
        let done = s.get_job(&c.job.id).expect("get").expect("job");
        assert_eq!(
            (done.status, done.cancel_requested),
            (JobStatus::Cancelled, true)
        );
    });
}
