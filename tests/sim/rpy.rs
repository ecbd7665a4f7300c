//! The RPY bead model (docs/model.md, "Hydrodynamics"), held to what does
//! not come from its own code path: the mobility is symmetric positive
//! definite for any shape, overlaps included; beads far apart feel only
//! their own drag; a straight rod's drag tends to slender-body theory's as
//! it thins (across 1, along 1 / gamma(a), in the units that make xi_perp
//! 1); a small heave's motion is the linearised problem's, solved in the
//! frequency domain apart from the integrator; the velocity scales as the
//! amplitude squared; results converge in the bead count at second order;
//! a torque given by its end angle reaches it.

use crate::common::{rel, run_ok, scene};
use filament::sim::drag::Rpy;
use filament::sim::estimate::Parallel;
use filament::sim::forces::for_each_bending_entry;
use filament::sim::solve;
use nalgebra::{Complex, DMatrix, DVector};
use serde_json::{json, Value};

/// The 2n x 2n mobility of the beads at `r` (flat x, y pairs).
fn mobility(law: &Rpy, r: &[f64]) -> DMatrix<f64> {
    let size = r.len();
    let mut m = vec![0.0; size * size];
    law.fill(r, &mut m);
    DMatrix::from_column_slice(size, size, &m)
}

/// A deterministic pseudo-random number in [0, 1) (a linear congruential
/// generator: the test needs spread, not quality).
fn uniform(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// Shapes that curl back on themselves, links from half a radius (beads
/// overlapping their neighbours and, across a fold, beads further down)
/// to three radii.
#[test]
fn the_mobility_is_symmetric_positive_definite_for_any_shape() {
    let law = Rpy::of_radius(0.03);
    let mut seed = 7u64;
    for shape in 0..40 {
        let n = 12 + shape % 20;
        let mut r = vec![0.0, 0.0];
        let mut angle = 0.0f64;
        for _ in 1..n {
            let step = law.radius * (0.5 + 2.5 * uniform(&mut seed));
            angle += 2.5 * (uniform(&mut seed) - 0.5);
            let last = [r[r.len() - 2], r[r.len() - 1]];
            r.extend([last[0] + step * angle.cos(), last[1] + step * angle.sin()]);
        }
        let m = mobility(&law, &r);
        let asym = (&m - m.transpose()).abs().max();
        assert!(asym == 0.0, "shape {shape}: M - M^T = {asym:e}");
        let smallest = m.clone().symmetric_eigenvalues().min();
        assert!(
            smallest > 1e-6 * law.self_mobility(),
            "shape {shape} ({n} beads): smallest eigenvalue {smallest:e}"
        );
        assert!(m.cholesky().is_some(), "shape {shape}: no Cholesky factor");
    }
}

#[test]
fn beads_far_apart_feel_only_their_own_drag() {
    let law = Rpy::of_radius(0.03);
    let m = mobility(&law, &[0.0, 0.0, 1e4, 0.0, 0.0, -1e4]);
    let own = law.self_mobility();
    for i in 0..6 {
        for j in 0..6 {
            let expected = if i == j { own } else { 0.0 };
            assert!(
                (m[(i, j)] - expected).abs() < 1e-5 * own,
                "M[{i}][{j}] = {:e}, expected {expected:e}",
                m[(i, j)]
            );
        }
    }
}

/// The force per length that moves a straight rod of `n` beads at unit
/// velocity `u` (every bead alike): F = M^-1 U, summed.
fn rod_drag(law: &Rpy, n: usize, u: [f64; 2]) -> f64 {
    let r: Vec<f64> = (0..n)
        .flat_map(|i| [i as f64 / (n - 1) as f64, 0.0])
        .collect();
    let m = mobility(law, &r);
    let v = DVector::from_fn(2 * n, |k, _| u[k % 2]);
    let f = m.cholesky().expect("SPD").solve(&v);
    let along_u: f64 = (0..n).map(|i| f[2 * i] * u[0] + f[2 * i + 1] * u[1]).sum();
    along_u
}

/// Slender-body theory is RPY's thin limit: the rod's drag per length
/// across tends to xi_perp = 1 and along to xi_perp / gamma(a), the
/// relative difference shrinking as a does (as 1 / ln(L / a) and the
/// ends' share, a).
#[test]
fn a_thinning_straight_rod_tends_to_slender_body_drag() {
    let mut last = [f64::INFINITY; 2];
    for a in [0.1f64, 0.03, 0.01] {
        let law = Rpy::of_radius(a);
        let n = (1.0 / a).ceil() as usize + 1;
        let across = rod_drag(&law, n, [0.0, 1.0]);
        let along = rod_drag(&law, n, [1.0, 0.0]);
        let gamma = filament::sim::drag::rpy::local_drag_ratio(a);
        let off = [rel(across, 1.0).abs(), rel(along * gamma, 1.0).abs()];
        eprintln!(
            "a = {a}: across {across:.4}, along {along:.4} (slender body 1, {:.4}), off {off:.3?}",
            1.0 / gamma
        );
        assert!(
            off[0] < last[0] && off[1] < last[1] && off[0] < 0.25 && off[1] < 0.25,
            "a = {a}: relative differences {off:?}, previous {last:?}"
        );
        assert!(across > along, "a = {a}: across {across}, along {along}");
        last = off;
    }
}

/// The RPY heave scene: Sp 4, radius 0.03, `beads`, `steps` per cycle.
fn heave(h0: f64, beads: usize, steps: usize) -> Value {
    json!({"drive": {"kind": "heave", "amplitude": h0}, "sp": 4.0, "beads": beads,
           "steps_per_cycle": steps, "cycles": 40, "tolerance": 1e-8,
           "hydrodynamics": {"model": "rpy", "radius": 0.03}, "error_estimate": false})
}

/// The complex amplitudes Y of the beads' y (y_j = Im(Y_j e^{i w t})) of
/// the linearised problem: on the straight rod the tensions and x stay
/// still at first order, so i w Y = M_yy (-K Y + e_0 f), with Y_0 = h0
/// (the heave) and f the drive's force on the first bead.
fn linear_response(h0: f64, n: usize, sp: f64, a: f64) -> Vec<Complex<f64>> {
    let law = Rpy::of_radius(a);
    let dl = 1.0 / (n - 1) as f64;
    let r: Vec<f64> = (0..n).flat_map(|i| [i as f64 * dl, 0.0]).collect();
    let m = mobility(&law, &r);
    let myy = DMatrix::from_fn(n, n, |i, j| m[(2 * i + 1, 2 * j + 1)]);
    let mut k = DMatrix::<f64>::zeros(n, n);
    // The trapezoid model's bending, A = k / dl (docs/model.md).
    for_each_bending_entry(n, (1.0 / dl) / (dl * dl), |i, j, v| k[(i, j)] += v);
    let omega = sp.powi(4);
    // Unknowns Y_0..Y_{n-1} and f; rows: the n velocity equations, Y_0 = h0.
    let mk = &myy * &k;
    let mut sys = DMatrix::<Complex<f64>>::zeros(n + 1, n + 1);
    let mut rhs = DVector::<Complex<f64>>::zeros(n + 1);
    for i in 0..n {
        for j in 0..n {
            sys[(i, j)] = Complex::new(mk[(i, j)], if i == j { omega } else { 0.0 });
        }
        sys[(i, n)] = Complex::new(-myy[(i, 0)], 0.0);
    }
    sys[(n, 0)] = Complex::new(1.0, 0.0);
    rhs[n] = Complex::new(h0, 0.0);
    let y = sys.lu().solve(&rhs).expect("the linear problem is regular");
    (0..n).map(|i| y[i]).collect()
}

/// The first harmonic -i Y of y(t) = Im(Y e^{i w t}) from a cycle of
/// evenly spaced snapshots.
fn first_harmonic(t: &[f64], y: &[f64], omega: f64) -> Complex<f64> {
    let s = t.len() as f64;
    t.iter()
        .zip(y)
        .map(|(t, y)| Complex::new(0.0, -omega * t).exp() * (2.0 * y / s))
        .sum()
}

/// At h0 = 1e-3 the simulated motion of every bead is the linear
/// problem's to the time step's error: each bead's first harmonic within
/// 2e-4 of the tail's amplitude.
#[test]
fn a_small_heave_moves_as_the_linearised_frequency_domain_problem() {
    let (h0, n, sp) = (1e-3, 31, 4.0);
    let mut spec = heave(h0, n, 800);
    spec["outputs"] = json!({"waveform": {"snapshots": 40}});
    spec["start"] = json!("straight");
    let result = run_ok(spec);
    let w = result.waveform.expect("the waveform asked for");
    let linear = linear_response(h0, n, sp, 0.03);
    let omega = sp.powi(4);
    let scale = linear[n - 1].norm();
    let mut worst = 0.0f64;
    for (bead, y_lin) in linear.iter().enumerate() {
        let y: Vec<f64> = w.y.iter().map(|snapshot| snapshot[bead]).collect();
        let simulated = first_harmonic(&w.t, &y, omega);
        let expected = y_lin * Complex::new(0.0, -1.0);
        worst = worst.max((simulated - expected).norm() / scale);
    }
    eprintln!("worst first-harmonic difference {worst:.2e} of the tail's {scale:.3e}");
    assert!(worst < 2e-4, "worst first-harmonic difference {worst:e}");
}

#[test]
fn the_velocity_scales_as_the_amplitude_squared() {
    let v = |h0: f64| run_ok(heave(h0, 31, 200)).cycle_averages.velocity;
    let (small, double) = (v(0.01), v(0.02));
    let ratio = double / small;
    eprintln!("v(0.01) = {small:e}, v(0.02) = {double:e}, ratio {ratio:.5}");
    assert!(small < 0.0, "a heave swims towards the driven end: {small}");
    assert!((ratio - 4.0).abs() < 0.02, "v(0.02) / v(0.01) = {ratio}");
}

/// Once the beads are a radius apart or closer, halving the link length
/// shrinks the change by about four, not two: second order in 1 / n.
#[test]
fn results_converge_in_the_beads_at_second_order() {
    let v: Vec<f64> = [21, 41, 81]
        .iter()
        .map(|&n| run_ok(heave(0.1, n, 200)).cycle_averages.velocity)
        .collect();
    let shrink = (v[1] - v[0]) / (v[2] - v[1]);
    eprintln!("velocities {v:?}, differences shrink {shrink:.2} times");
    assert!(
        (3.0..=8.0).contains(&shrink),
        "differences shrink {shrink} times"
    );
}

/// A torque given by its end angle reaches it with hydrodynamic
/// interactions as with local drag, and the tolerance-driven solve meets
/// its tolerance by its own estimate.
#[test]
fn a_torque_by_angle_reaches_its_angle() {
    let spec = json!({"drive": {"kind": "torque", "max_angle_deg": 60.0}, "sp": 4.0,
                      "hydrodynamics": {"model": "rpy", "radius": 0.03}, "tolerance": 1e-2});
    let e = solve(&scene(spec), &|_| true, Parallel::Yes).expect("solved");
    let angle = e.run.drive.max_angle_deg;
    eprintln!(
        "end angle {angle:.4} degrees, velocity {}",
        e.run.cycle_averages.velocity
    );
    assert!((angle - 60.0).abs() < 0.6, "end angle {angle}");
    let res = e.resolution.expect("a solver's resolution");
    assert!(res.met, "tolerance met: {res:?}");
}
