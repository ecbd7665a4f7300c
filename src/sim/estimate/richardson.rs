//! Richardson's ladder: the error of the main run from its companions,
//! and of the values extrapolated from them (the module docs of
//! [`super`] give the scheme).

use super::companions::Runs;
use super::{ErrorEstimate, Observables, Reported};
use crate::sim::model::Scene;
use crate::sim::run::Run;

/// (velocity, power) of a run.
fn vp(r: &Run) -> [f64; 2] {
    let c = &r.report.cycle_averages;
    [c.velocity, c.power]
}

/// Efficiency of a (velocity, power) pair in the scene's units.
fn eta(scene: &Scene, q: [f64; 2]) -> f64 {
    crate::sim::observe::efficiency(q[0], q[1], scene.drag_ratio(), scene.period())
}

/// A (velocity, power) error pair with efficiency's error, from
/// d eta / eta = 2 dU / U - dP / P, taken in magnitude.
fn triple(scene: &Scene, at: [f64; 2], d: [f64; 2]) -> Observables {
    let e = eta(scene, at);
    let rel = |i: usize| if at[i] != 0.0 { d[i] / at[i] } else { 0.0 };
    Observables {
        velocity: d[0].abs(),
        power: d[1].abs(),
        efficiency: (e * (2.0 * rel(0).abs() + rel(1).abs())).abs(),
    }
}

fn sum(parts: &[Observables]) -> Observables {
    (parts.iter()).fold(Observables::default(), |a, t| a.zip(*t, |x, y| x + y))
}

/// Relative change still to come of a run's (velocity, power), capped at
/// 100 %: a run that did not settle has no finite tail estimate and counts
/// as wholly uncertain rather than infinite (null in JSON).
fn unsettled(r: &Run) -> [f64; 2] {
    let cap = |x: f64| if x.is_finite() { x.min(1.0) } else { 1.0 };
    [cap(r.tail.velocity), cap(r.tail.power)]
}

/// Richardson's weight on (q_time - q_main) in dt, order 2: 2^2 / (2^2 - 1).
const TIME_WEIGHT: f64 = 4.0 / 3.0;

/// A run's change still to come in (velocity, power), in their units: the
/// velocity's is relative to the velocity or to `still` when that is
/// larger (`observe::settled`).
fn unsettled_abs(r: &Run, still: f64) -> [f64; 2] {
    let (u, q) = (unsettled(r), vp(r));
    [u[0] * q[0].abs().max(still), u[1] * q[1].abs()]
}

/// The space companion that carries the correction, and its weight w in
/// x = ... + w (q_space - m): the fine one, (2^p) / (2^p - 1), or without it
/// the coarse one, -1 / (2^p - 1).
type SpaceCorrection<'a> = Option<(&'a Run, f64)>;

/// The transient parts of the (extrapolated, raw) values. Each run's
/// cycle averages carry their own change still to come, and the Richardson
/// corrections are differences of runs, so the companions' transients enter
/// the correction as much as the main run's: a companion started from a
/// resampled shape settles onto its own periodic state, not the main
/// run's, so the two need not cancel. The extrapolated value is
/// m + 4/3 (q_time - m) + w (q_space - m) ([`SpaceCorrection`]), whose
/// transient is bounded by its weights' magnitudes; the raw value's is the
/// main run's own, plus what the same transients do to the two corrections
/// at these weights (the raw error may take a larger factor from an
/// observed order, and the remainders a small share more: not counted).
fn transients(r: &Runs, space: SpaceCorrection, still: f64) -> ([f64; 2], [f64; 2]) {
    let abs = |run: &Run| unsettled_abs(run, still);
    let (em, et) = (abs(&r.main), abs(&r.time_fine));
    let (es, space_weight) = space.map_or(([0.0; 2], 0.0), |(run, w)| (abs(run), w));
    let w = space_weight.abs();
    let main_weight = (1.0 - TIME_WEIGHT - space_weight).abs();
    let x = [0, 1].map(|i| main_weight * em[i] + TIME_WEIGHT * et[i] + w * es[i]);
    let raw = [0, 1].map(|i| em[i] + TIME_WEIGHT * (et[i] + em[i]) + w * (es[i] + em[i]));
    (x, raw)
}

/// Accepted observed orders in n, around the discretisation's order p:
/// [p / 2, p + 2] ([0.5, 3] for the paper's model, [1, 4] for the trapezoid
/// one), and in dt (expected 2). Richardson's step with the assumed order
/// shrinks the error for any positive observed order when the convergence
/// is monotone, and the estimate then adds the difference the observed
/// order makes ([`order_mismatch`]); only orders this far off mean the runs
/// are not in the asymptotic range at all.
fn order_beads_range(p: f64) -> (f64, f64) {
    (0.5 * p, p + 2.0)
}
const ORDER_STEPS: (f64, f64) = (0.5, 4.0);
/// A difference counts as observed when it is this many times the two
/// runs' settling noise.
const OBSERVABLE: f64 = 5.0;

/// How one quantity converges along a ladder of three runs whose
/// resolution doubles from `coarse` to `main` to `fine`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ladder {
    /// No ladder, or differences at the settling noise.
    Unobserved,
    /// The observed order.
    Order(f64),
    /// The differences change sign (not monotone): `coarse_diff` is
    /// q_main - q_coarse.
    SignChange { coarse_diff: f64 },
}

impl Ladder {
    /// `floor`: the quantity's still floor (`Scene::still_velocity` for the
    /// velocity, 0 for the power). Three values below it are zero to the
    /// precision the solver measures them in, so their differences are
    /// round-off and their ladder says nothing (equal drags: the velocity is
    /// zero by symmetry, and its ladder must not make the power's
    /// extrapolation distrusted).
    fn of(coarse: &Run, main: &Run, fine: &Run, i: usize, floor: f64) -> Ladder {
        let (c, m, f) = (vp(coarse)[i], vp(main)[i], vp(fine)[i]);
        let noise = |a: &Run, b: &Run| {
            OBSERVABLE * m.abs() * (unsettled(a)[i] + unsettled(b)[i]).max(1e-12)
        };
        let (dc, df) = (m - c, f - m);
        let still = [c, m, f].iter().all(|q| q.abs() < floor);
        if still || dc.abs() <= noise(coarse, main) || df.abs() <= noise(main, fine) {
            Ladder::Unobserved
        } else if dc * df <= 0.0 {
            Ladder::SignChange { coarse_diff: dc }
        } else {
            Ladder::Order((dc / df).log2())
        }
    }

    fn order(self) -> Option<f64> {
        match self {
            Ladder::Order(p) => Some(p),
            _ => None,
        }
    }

    /// Why this ladder makes the extrapolation untrustworthy, if it does.
    fn distrust(self, range: (f64, f64), what: &str) -> Option<String> {
        match self {
            Ladder::SignChange { .. } => {
                Some(format!("the differences between {what} change sign"))
            }
            Ladder::Order(p) if !(range.0..=range.1).contains(&p) => Some(format!(
                "observed order {p:.2} in {what} is outside [{}, {}]",
                range.0, range.1
            )),
            _ => None,
        }
    }

    /// The main run's error from this ladder: `assumed` is the estimate
    /// from the assumed order; an observed lower order, or a sign change,
    /// can only make it larger. Orders below `floor` (or negative: growing
    /// differences) are pre-asymptotic and say nothing of the error's
    /// size, which is then taken as that of an order-`floor` power law.
    fn raw_error(self, assumed: f64, diff_fine: f64, floor: f64) -> f64 {
        let observed = match self {
            Ladder::Unobserved => 0.0,
            Ladder::Order(p) => {
                let q = 2f64.powf(p.max(floor));
                (diff_fine * q / (q - 1.0)).abs()
            }
            Ladder::SignChange { coarse_diff } => coarse_diff.abs(),
        };
        assumed.abs().max(observed)
    }
}

/// The ladders of (velocity, power) in n and in dt.
#[derive(Debug, Clone, Copy)]
struct Ladders {
    beads: [Ladder; 2],
    steps: [Ladder; 2],
}

impl Ladders {
    /// `still`: the velocity's still floor ([`Ladder::of`]).
    fn of(r: &Runs, still: f64) -> Ladders {
        let floors = [still, 0.0];
        let three = |c: Option<&Run>, f: Option<&Run>| {
            let at = |i: usize| match (c, f) {
                (Some(c), Some(f)) => Ladder::of(c, &r.main, f, i, floors[i]),
                _ => Ladder::Unobserved,
            };
            [at(0), at(1)]
        };
        Ladders {
            beads: three(r.space_coarse.as_ref(), r.space_fine.as_ref()),
            steps: three(r.time_coarse.as_ref(), Some(&r.time_fine)),
        }
    }

    /// Why the extrapolation cannot be trusted, if it cannot (module docs).
    fn distrust(&self, r: &Runs, beads_range: (f64, f64)) -> Option<String> {
        if !r.main.report.cycle_averages.converged {
            return Some("the main run did not settle".into());
        }
        let unsettled = |c: &Run| !c.report.cycle_averages.converged;
        if let Some((role, _)) = r.companions().find(|(_, c)| unsettled(c)) {
            return Some(format!(
                "the {} companion did not settle within its cycles",
                role.name()
            ));
        }
        let named = ["velocity", "power"];
        (0..2).find_map(|i| {
            let what = |res| format!("{res} of the {}", named[i]);
            self.beads[i]
                .distrust(beads_range, &what("bead counts"))
                .or_else(|| self.steps[i].distrust(ORDER_STEPS, &what("step counts")))
        })
    }
}

/// What is left of the error after a Richardson step that assumed order
/// `assumed` when the observed order is `observed`: the difference between
/// the two extrapolations, (q_fine - q_main) (1 / (2^p - 1) - 1 / (2^a - 1)).
fn order_mismatch(diff_fine: f64, assumed: f64, observed: Option<f64>) -> f64 {
    observed.map_or(0.0, |p| {
        (diff_fine * (1.0 / (2f64.powf(p) - 1.0) - 1.0 / (2f64.powf(assumed) - 1.0))).abs()
    })
}

/// The estimate from the runs (module docs): the extrapolated values are
/// reported unless [`Ladders::distrust`] finds a reason not to trust them.
pub(super) fn assess(scene: &Scene, r: &Runs) -> ErrorEstimate {
    let m = vp(&r.main);
    let by = |f: &dyn Fn(usize) -> f64| [f(0), f(1)];
    let still = scene.still_velocity(m[1]);
    let lad = Ladders::of(r, still);
    let dt_fine = by(&|i| vp(&r.time_fine)[i] - m[i]);
    let dn_fine = r.space_fine.as_ref().map(|f| by(&|i| vp(f)[i] - m[i]));
    // Richardson corrections of the main run (extrapolated minus main).
    // In n the order is the discretisation's: q_fine - q_main is 1 / (2^p - 1)
    // of the main run's error, q_main - q_coarse is 2^p / (2^p - 1) of it.
    let p = scene.discretisation().order();
    let beads_range = order_beads_range(p);
    let rp = 2f64.powf(p) - 1.0;
    let t = by(&|i| dt_fine[i] * TIME_WEIGHT);
    let s_fine = dn_fine.map(|d| by(&|i| d[i] * (rp + 1.0) / rp));
    let s_coarse = r
        .space_coarse
        .as_ref()
        .map(|c| by(&|i| (m[i] - vp(c)[i]) / rp));
    let s = s_fine.or(s_coarse);
    let s0 = s.unwrap_or([0.0, 0.0]);
    let x = by(&|i| m[i] + t[i] + s0[i]);
    // The run `s` came from (s_fine exists exactly when the fine companion does).
    let correction = (r.space_fine.as_ref().map(|f| (f, (rp + 1.0) / rp)))
        .or_else(|| r.space_coarse.as_ref().map(|c| (c, -1.0 / rp)));
    let (x_unsettled, raw_unsettled) = transients(r, correction, still);
    let raw_transient = triple(scene, m, raw_unsettled);
    let dn = |i: usize| dn_fine.map_or(0.0, |d| d[i]);
    // The main run's errors, made larger where the observed convergence
    // says the assumed order understates them.
    let raw_t = by(&|i| lad.steps[i].raw_error(t[i], dt_fine[i], ORDER_STEPS.0));
    let raw_s = s.map(|s| by(&|i| lad.beads[i].raw_error(s[i], dn(i), beads_range.0)));
    // Left after extrapolation. In n: the spread of the two order-p
    // extrapolations over 2^(p+1) - 1 (they differ at the next order), or
    // half the correction with one of them only; and, where the observed
    // order is not p, the difference it makes. In dt likewise: with the
    // half-steps companion, the spread of the (N/2, N) and (N, 2N)
    // extrapolations over 2^3 - 1, but never below an eighth of the
    // correction (two extrapolations can agree by chance); half the
    // correction without it.
    let s_left = match (s_fine, s_coarse) {
        (Some(f), Some(c)) => by(&|i| (f[i] - c[i]) / (2.0 * rp + 1.0)),
        (Some(one), None) | (None, Some(one)) => by(&|i| one[i] / 2.0),
        (None, None) => [0.0, 0.0],
    };
    let s_left = by(&|i| s_left[i].abs() + order_mismatch(dn(i), p, lad.beads[i].order()));
    let t_spread = |i: usize| match &r.time_coarse {
        Some(c) => ((t[i] - (m[i] - vp(c)[i]) / 3.0) / 7.0)
            .abs()
            .max(t[i].abs() / 8.0),
        None => (t[i] / 2.0).abs(),
    };
    let t_left = by(&|i| t_spread(i) + order_mismatch(dt_fine[i], 2.0, lad.steps[i].order()));
    // The raw value's error is the correction plus what is left after it:
    // the correction alone is as likely to fall short of the error as to
    // exceed it.
    let raw_time = triple(scene, m, by(&|i| raw_t[i] + t_left[i]));
    let raw_space = raw_s.map(|s| triple(scene, m, by(&|i| s[i] + s_left[i])));
    let raw_total = sum(&[raw_time, raw_space.unwrap_or_default(), raw_transient]);
    let x_time = triple(scene, x, t_left);
    let x_space = s.map(|_| triple(scene, x, s_left));
    let x_transient = triple(scene, x, x_unsettled);
    let x_total = sum(&[x_time, x_space.unwrap_or_default(), x_transient]);
    let reason = lad.distrust(r, beads_range).or_else(|| {
        s.is_none()
            .then(|| "no space companion could run (too few or too many beads)".into())
    });
    let reported = match reason {
        None => Reported::Extrapolated,
        Some(_) => Reported::Raw,
    };
    let (time, space, transient, total) = match reported {
        Reported::Extrapolated => (x_time, x_space, x_transient, x_total),
        Reported::Raw => (raw_time, raw_space, raw_transient, raw_total),
    };
    ErrorEstimate {
        reported,
        reason,
        velocity: total.velocity,
        power: total.power,
        efficiency: total.efficiency,
        time,
        space,
        transient,
        extrapolated: Observables {
            velocity: x[0],
            power: x[1],
            efficiency: eta(scene, x),
        },
        extrapolated_error: x_total,
        raw: Observables {
            velocity: m[0],
            power: m[1],
            efficiency: r.main.report.cycle_averages.efficiency,
        },
        raw_error: raw_total,
        order_beads: lad.beads[0].order(),
        order_steps: lad.steps[0].order(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::estimate::companions::run_all;
    use crate::sim::estimate::Parallel;
    use crate::sim::run::Tail;

    /// Real runs of a small scene (13 beads, 50 steps per cycle), whose
    /// values the tests then set, so that the estimate can be checked
    /// against errors known exactly.
    fn runs_of_a_small_scene() -> (Scene, Runs) {
        let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4,
                       "beads": 13, "steps_per_cycle": 50}"#;
        let scene = Scene::from_json(spec).unwrap();
        let runs = run_all(&scene, &|_| true, Parallel::No, None).unwrap();
        (scene, runs)
    }

    /// Sets a run's velocity and power to q and its change still to come
    /// to `remaining` (relative).
    fn set(r: &mut Run, q: f64, remaining: f64) {
        r.report.cycle_averages.velocity = q;
        r.report.cycle_averages.power = q;
        r.tail = Tail {
            velocity: remaining,
            power: remaining,
        };
    }

    /// Runs whose values follow q(h) = 1 + h^2 + b h^3 in the link length
    /// h (second order, the trapezoid model's, with a third-order term),
    /// with no time error and no transient.
    fn power_law_in_beads(b: f64) -> (Scene, Runs) {
        let (scene, mut r) = runs_of_a_small_scene();
        let h = 1.0 / 12.0;
        let q = |h: f64| 1.0 + h * h + b * h * h * h;
        set(&mut r.main, q(h), 0.0);
        set(&mut r.time_fine, q(h), 0.0);
        set(r.time_coarse.as_mut().unwrap(), q(h), 0.0);
        set(r.space_fine.as_mut().unwrap(), q(h / 2.0), 0.0);
        set(r.space_coarse.as_mut().unwrap(), q(2.0 * h), 0.0);
        (scene, r)
    }

    #[test]
    fn what_is_left_in_beads_bounds_the_extrapolation_error_without_inflating_it() {
        for b in [0.5, -0.5, 2.0] {
            let (scene, runs) = power_law_in_beads(b);
            let e = assess(&scene, &runs);
            assert_eq!(e.reported, Reported::Extrapolated, "b = {b}");
            let truth = (e.extrapolated.velocity - 1.0).abs();
            let left = e.space.unwrap().velocity;
            // The spread of the fine and coarse extrapolations over 7 is the
            // fine one's error exactly for this law, and the observed order's
            // difference (orders 1.92 to 2.22 here) adds about twice as much again:
            // 2.9 to 3.5 times the error. The spread undivided would give 9.
            assert!(
                left >= truth && left <= 5.0 * truth,
                "b = {b}: left {left:e}, true error {truth:e}"
            );
        }
    }

    /// Which run of [`power_law_in_beads`] a transient is put on.
    #[derive(Clone, Copy, Debug)]
    enum Which {
        Main,
        TimeFine,
        SpaceFine,
        SpaceCoarse,
    }

    fn run_of(r: &mut Runs, which: Which) -> &mut Run {
        match which {
            Which::Main => &mut r.main,
            Which::TimeFine => &mut r.time_fine,
            Which::SpaceFine => r.space_fine.as_mut().unwrap(),
            Which::SpaceCoarse => r.space_coarse.as_mut().unwrap(),
        }
    }

    #[test]
    fn the_companions_transients_count_in_the_estimate() {
        // The extrapolated velocity's weights (trapezoid, p = 2): with the
        // fine space companion m (1 - 4/3 - 4/3) + 4/3 q_time + 4/3 q_fine;
        // without it, m (1 - 4/3 + 1/3) + 4/3 q_time - 1/3 q_coarse.
        let cases = [
            (true, Which::TimeFine, 4.0 / 3.0),
            (true, Which::SpaceFine, 4.0 / 3.0),
            (true, Which::Main, 5.0 / 3.0),
            (false, Which::SpaceCoarse, 1.0 / 3.0),
            (false, Which::Main, 0.0),
        ];
        for (with_fine, which, weight) in cases {
            let (scene, mut runs) = power_law_in_beads(0.5);
            if !with_fine {
                runs.space_fine = None;
            }
            let quiet = assess(&scene, &runs);
            let eps = 1e-6;
            let q = run_of(&mut runs, which).report.cycle_averages.velocity;
            set(run_of(&mut runs, which), q, eps);
            let e = assess(&scene, &runs);
            assert_eq!(e.reported, Reported::Extrapolated, "{which:?}");
            let expected = weight * eps * q.abs();
            let added = e.transient.velocity - quiet.transient.velocity;
            assert!(
                (added - expected).abs() <= 1e-9 * eps,
                "{which:?} (fine space companion: {with_fine}): transient grew by {added:e}, expected {expected:e}"
            );
            assert!(e.velocity >= quiet.velocity + 0.999 * expected);
        }
    }

    #[test]
    fn efficiency_error_follows_velocity_and_power() {
        let s = Scene::from_json(r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4}"#)
            .expect("scene");
        let t = triple(&s, [0.01, 2.0], [0.0001, 0.02]);
        let e = eta(&s, [0.01, 2.0]);
        assert!(
            (t.efficiency - e * (2.0 * 0.01 + 0.01)).abs() < 1e-15 * e.max(1.0),
            "{t:?}"
        );
    }
}
