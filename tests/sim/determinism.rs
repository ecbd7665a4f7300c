//! Determinism: a scene's result does not depend on the size of the rayon
//! pool that runs it, bit for bit (each scene runs on one thread with no
//! shared state).

use crate::common::scene;
use filament::sim::run_many;
use serde_json::json;

fn results_with_threads(threads: usize) -> Vec<String> {
    let scenes: Vec<_> = [2.0, 4.0, 7.0]
        .iter()
        .map(|&sp| {
            scene(
                json!({"drive": {"kind": "heave", "amplitude": 0.2}, "sp": sp, "beads": 30,
                         "steps_per_cycle": 100, "cycles": 5}),
            )
        })
        .chain([scene(
            json!({"drive": {"kind": "torque", "max_angle_deg": 45.0}, "sp": 3.0,
                              "beads": 30, "steps_per_cycle": 100, "cycles": 20}),
        )])
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| run_many(&scenes))
        .into_iter()
        .map(|r| {
            let r = r.expect("run succeeds");
            // Everything but the wall-clock time must match.
            serde_json::to_string(&(
                &r.cycle_averages,
                &r.cycles,
                &r.drive,
                r.numerics.max_link_error,
            ))
            .expect("json")
        })
        .collect()
}

#[test]
fn results_are_bit_identical_across_pool_sizes() {
    let one = results_with_threads(1);
    let two = results_with_threads(2);
    assert_eq!(one.len(), 4);
    for (k, (a, b)) in one.iter().zip(&two).enumerate() {
        assert_eq!(a, b, "scene {k} differs between 1 and 2 threads");
    }
}
