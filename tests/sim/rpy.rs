//! The RPY bead model (docs/model.md, "Hydrodynamics"), held to what does
//! not come from its own code path: the mobility is symmetric positive
//! definite for any shape, overlaps included; beads far apart feel only
//! their own drag; a straight rod's drag tends to slender-body theory's as
//! it thins (across 1, along 1 / gamma(a), in the units that make xi_perp
//! 1); a small heave's motion is the linearised problem's, solved in the
//! frequency domain apart from the integrator; the velocity scales as the
//! amplitude squared; results converge in the bead count at second order;
//! a torque given by its end angle reaches it; over a cycle the drive's
//! work is the dissipation F . M F; the mobility turns with the shape.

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

/// The mobility of one component (0: x, 1: y) of beads on the x axis at
/// `x`: on a straight rod x and y decouple, so a rod's drags are n x n
/// solves.
fn rod_mobility(law: &Rpy, x: &[f64], c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(x.len(), x.len(), |i, j| {
        if i == j {
            law.self_mobility()
        } else {
            law.pair([x[j] - x[i], 0.0])[2 * c]
        }
    })
}

/// A straight rod of `n` beads: its drag per length along (x), across
/// (y), and its rotational drag about its centre per unit angular
/// velocity: F = M^-1 U summed, U uniform or (x - 1/2) across.
fn rod_drags(a: f64, n: usize) -> [f64; 3] {
    let law = Rpy::of_radius(a);
    let x: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let solve = |c: usize, u: &dyn Fn(f64) -> f64| {
        let v = DVector::from_fn(n, |i, _| u(x[i]));
        let f = rod_mobility(&law, &x, c).cholesky().expect("SPD").solve(&v);
        (0..n).map(|i| f[i] * u(x[i])).sum::<f64>()
    };
    [
        solve(0, &|_| 1.0),
        solve(1, &|_| 1.0),
        solve(1, &|x| x - 0.5),
    ]
}

/// Slender-body theory is RPY's thin limit: the rod's drag per length
/// across tends to xi_perp = 1 and along to xi_perp / gamma(a), the
/// relative difference shrinking as a does, and across / along rises
/// towards 2.
#[test]
fn a_thinning_straight_rod_tends_to_slender_body_drag() {
    let mut last = [f64::INFINITY; 2];
    let mut last_ratio = 0.0;
    for a in [0.03f64, 0.01, 0.001] {
        let n = (1.0 / a).ceil() as usize + 1;
        let [along, across, _] = rod_drags(a, n);
        let gamma = filament::sim::drag::rpy::local_drag_ratio(a);
        let off = [rel(across, 1.0).abs(), rel(along * gamma, 1.0).abs()];
        let ratio = across / along;
        eprintln!(
            "a = {a}: across {across:.4}, along {along:.4} (slender body 1, {:.4}), ratio {ratio:.4}, off {off:.3?}",
            1.0 / gamma
        );
        assert!(
            off[0] < last[0] && off[1] < last[1] && off[0] < 0.15 && off[1] < 0.15,
            "a = {a}: relative differences {off:?}, previous {last:?}"
        );
        assert!(
            ratio > last_ratio && ratio < 2.0,
            "a = {a}: across / along {ratio}, previous {last_ratio}"
        );
        (last, last_ratio) = (off, ratio);
    }
}

/// At a = 0.03 the rod's drags converge in n at second order (once dl is
/// below a), and their Richardson limit from 161 and 321 beads agrees
/// with an independent evaluation (1.1076 across, 0.7514 along, 0.1573
/// rotational, at 641 beads, within 6e-5 of 321) to the error the
/// extrapolation estimates, its distance from 641 beads.
#[test]
fn a_straight_rods_drags_converge_to_the_reference() {
    let a = 0.03;
    let d: Vec<[f64; 3]> = [81, 161, 321, 641]
        .iter()
        .map(|&n| rod_drags(a, n))
        .collect();
    let reference = [0.7514, 1.1076, 0.1573];
    for (k, name) in ["along", "across", "rotational"].iter().enumerate() {
        let (c, m, f, ff) = (d[0][k], d[1][k], d[2][k], d[3][k]);
        let order = ((m - c) / (f - m)).abs().log2();
        let limit = f + (f - m) / 3.0;
        let error = (limit - ff).abs() + (ff - f).abs() / 3.0;
        eprintln!(
            "{name}: {c:.6} {m:.6} {f:.6} {ff:.6}, order {order:.2}, limit {limit:.6} +- {error:.1e}"
        );
        assert!(
            (1.5..=3.0).contains(&order),
            "{name}: observed order {order}"
        );
        assert!(
            (limit - reference[k]).abs() <= error + 5e-5,
            "{name}: limit {limit} +- {error:e}, reference {}",
            reference[k]
        );
    }
}

/// The mobility is a property of the shape alone: the same under a
/// translation, and rotated (or mirrored) with it, M(Q r) = Q M(r) Q^T
/// block by block.
#[test]
fn the_mobility_turns_with_the_shape() {
    let law = Rpy::of_radius(0.03);
    let r: Vec<f64> = (0..15)
        .flat_map(|i| {
            let s = i as f64 / 14.0;
            [s, 0.2 * (4.0 * s).sin()]
        })
        .collect();
    let m = mobility(&law, &r);
    let (c, s) = (0.6f64, 0.8f64);
    for (name, q) in [
        ("rotation", [[c, -s], [s, c]]),
        ("mirror y -> -y", [[1.0, 0.0], [0.0, -1.0]]),
    ] {
        let moved: Vec<f64> = r
            .chunks(2)
            .flat_map(|p| {
                [
                    q[0][0] * p[0] + q[0][1] * p[1] + 3.0,
                    q[1][0] * p[0] + q[1][1] * p[1] - 7.0,
                ]
            })
            .collect();
        let big_q = DMatrix::from_fn(
            30,
            30,
            |i, j| {
                if i / 2 == j / 2 {
                    q[i % 2][j % 2]
                } else {
                    0.0
                }
            },
        );
        let expected = &big_q * &m * big_q.transpose();
        let off = (mobility(&law, &moved) - expected).abs().max();
        assert!(
            off < 1e-12 * law.self_mobility(),
            "{name} and a translation: M off by {off:e}"
        );
    }
}

/// Beads far apart for their size drag almost isotropically, and an
/// isotropic drag cannot swim (the local model's equal drags): the
/// velocity falls faster than a / dl itself.
#[test]
fn beads_far_apart_for_their_size_hardly_swim() {
    let v = |a: f64| {
        let spec = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 11,
            "steps_per_cycle": 200, "cycles": 40, "tolerance": 1e-8,
            "hydrodynamics": {"model": "rpy", "radius": a}, "error_estimate": false});
        run_ok(spec).cycle_averages.velocity
    };
    let (thick, thin, thinner) = (v(0.03), v(1e-3), v(1e-4));
    eprintln!("a = 0.03: {thick:e}, 1e-3: {thin:e}, 1e-4: {thinner:e}");
    assert!(
        thin.abs() < 0.2 * thick.abs() && thinner.abs() < 0.2 * thin.abs(),
        "velocities {thick:e}, {thin:e}, {thinner:e}"
    );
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
    let (small, double) = (v(0.005), v(0.01));
    let ratio = double / small;
    eprintln!("v(0.005) = {small:e}, v(0.01) = {double:e}, ratio {ratio:.5}");
    assert!(small < 0.0, "a heave swims towards the driven end: {small}");
    assert!((ratio - 4.0).abs() < 0.01, "v(0.01) / v(0.005) = {ratio}");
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

/// The mean dissipation V . M^-1 V over the last cycle of `steps` steps,
/// the velocities by second-order differences of the snapshots (every
/// step), beside the reported mean drive power.
fn dissipation_and_power(steps: usize) -> (f64, f64) {
    let mut spec = heave(0.1, 31, steps);
    spec["outputs"] = json!({"waveform": {"snapshots": steps}});
    let result = run_ok(spec);
    let w = result.waveform.expect("the waveform asked for");
    let law = Rpy::of_radius(0.03);
    let (s, dt) = (w.t.len(), w.t[1] - w.t[0]);
    let at = |k: usize| -> Vec<f64> {
        w.x[k]
            .iter()
            .zip(&w.y[k])
            .flat_map(|(x, y)| [*x, *y])
            .collect()
    };
    let shapes: Vec<Vec<f64>> = (0..s).map(at).collect();
    let velocity = |k: usize| -> DVector<f64> {
        let (a, b, c, sign) = match k {
            0 => (0, 1, 2, -1.0),
            k if k == s - 1 => (s - 1, s - 2, s - 3, 1.0),
            k => (k - 1, k, k + 1, 0.0),
        };
        DVector::from_fn(shapes[0].len(), |i, _| {
            if sign == 0.0 {
                (shapes[c][i] - shapes[a][i]) / (2.0 * dt)
            } else {
                sign * (3.0 * shapes[a][i] - 4.0 * shapes[b][i] + shapes[c][i]) / (2.0 * dt)
            }
        })
    };
    let mean: f64 = (0..s)
        .map(|k| {
            let v = velocity(k);
            let f = mobility(&law, &shapes[k])
                .cholesky()
                .expect("SPD")
                .solve(&v);
            v.dot(&f)
        })
        .sum::<f64>()
        / s as f64;
    (mean, result.cycle_averages.power)
}

/// Over a periodic cycle the bending energy returns to its start, so the
/// drive's work is the fluid's dissipation F . M F = V . M^-1 V: equal to
/// the time step's error, which shrinks about fourfold as the step halves.
#[test]
fn the_drive_work_is_the_dissipation() {
    let (d1, p1) = dissipation_and_power(200);
    let (d2, p2) = dissipation_and_power(400);
    let (m1, m2) = (rel(d1, p1).abs(), rel(d2, p2).abs());
    eprintln!("200 steps: dissipation {d1:.6}, power {p1:.6}, off {m1:.2e}; 400: {d2:.6}, {p2:.6}, off {m2:.2e}");
    assert!(m1 < 1e-2 && m2 < m1 / 2.5, "mismatch {m1:e} then {m2:e}");
}

/// In lab units, `radius_nm` over `length_um` is the radius and the
/// viscosity is `viscosity_mpa_s`: the run is the dimensionless RPY run
/// at the derived Sp and radius, its velocity in um/s that one's in
/// lengths per cycle times L f.
#[test]
fn lab_units_set_the_radius_and_the_viscosity() {
    let lab = json!({"drive": {"kind": "heave", "amplitude": 0.1}, "beads": 41,
        "steps_per_cycle": 100, "cycles": 40, "error_estimate": false,
        "physical": {"length_um": 50.0, "bending_rigidity_pn_um2": 0.065, "frequency_hz": 1.0,
                     "viscosity_mpa_s": 1.0, "radius_nm": 1000.0},
        "hydrodynamics": {"model": "rpy"}});
    let e = solve(&scene(lab), &|_| true, Parallel::Yes).expect("solved");
    let h = e.run.hydrodynamics.clone().expect("the drag law as run");
    assert_eq!(h.radius, Some(0.02), "{h:?}");
    let p = e.physical.clone().expect("the physical block");
    let gamma = filament::sim::drag::rpy::local_drag_ratio(0.02);
    assert!(
        rel(p.drag_ratio, gamma).abs() < 1e-12,
        "{} against {gamma}",
        p.drag_ratio
    );
    let same = run_ok(
        json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": p.sp, "beads": 41,
        "steps_per_cycle": 100, "cycles": 40, "error_estimate": false,
        "hydrodynamics": {"model": "rpy", "radius": 0.02}}),
    );
    let v = same.cycle_averages.velocity * 50.0 * 1.0;
    assert!(
        rel(p.velocity_um_s, v).abs() < 1e-9,
        "{} um/s against {v}",
        p.velocity_um_s
    );
}

/// The swimming does not depend on where the filament starts: a torque (a
/// couple, no net force) from the straight start, rotated 30 degrees about
/// the driven end, and translated by (3, -7) swims at the same velocity
/// along its axis and with the same efficiency. (A mirrored shape's
/// mobility is the mirror image: `the_mobility_turns_with_the_shape`.)
#[test]
fn a_moved_start_swims_the_same() {
    use filament::sim::run::{rotated_start, run_from};
    let torque = scene(
        json!({"drive": {"kind": "torque", "amplitude": 2.0}, "sp": 3.0,
        "beads": 31, "steps_per_cycle": 200, "cycles": 400, "tolerance": 1e-7,
        "hydrodynamics": {"model": "rpy", "radius": 0.03}, "error_estimate": false}),
    );
    let straight = filament::sim::run(&torque).expect("straight start");
    let rotated = rotated_start(&torque, 30f64.to_radians()).expect("rotated start");
    let mut moved = rotated.clone();
    for p in moved.chunks_exact_mut(2) {
        p[0] += 3.0;
        p[1] -= 7.0;
    }
    let c0 = &straight.cycle_averages;
    for (name, r0) in [("rotated", rotated), ("rotated and translated", moved)] {
        let r = run_from(&torque, r0, &|_| true).expect(name).report;
        let c = &r.cycle_averages;
        eprintln!(
            "{name}: velocity {:e} against {:e}",
            c.velocity, c0.velocity
        );
        assert!(c.converged, "{name}: did not settle");
        assert!(
            rel(c.velocity, c0.velocity).abs() < 1e-4,
            "{name}: {} against {}",
            c.velocity,
            c0.velocity
        );
        assert!(
            rel(c.efficiency, c0.efficiency).abs() < 1e-4,
            "{name}: efficiency"
        );
    }
}
