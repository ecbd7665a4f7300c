//! Richardson's ladder: the error of the main run from its companions, and
//! of the values extrapolated from them (the scheme is in the module docs
//! of [`super`]).
//!
//! Each direction of refinement (the links, the steps) is a ladder of three
//! runs whose h doubles from the fine companion to the main run to the
//! coarse one. The fine pair gives the correction; the coarse pair gives a
//! second extrapolation, and the two differ by the next order's term, which
//! is what is left of the error after the first ([`Direction::left`]). The
//! run at half the links and half the steps measures the term the two
//! corrections leave between them ([`cross`]).

use super::companions::Runs;
use super::{ErrorEstimate, Observables, Reported};
use crate::sim::model::{Drive, Scene};
use crate::sim::observe::efficiency;
use crate::sim::run::Run;

/// A run's velocity, power and efficiency.
fn values(r: &Run) -> Observables {
    let c = &r.report.cycle_averages;
    Observables {
        velocity: c.velocity,
        power: c.power,
        efficiency: c.efficiency,
    }
}

/// Richardson's weight on (q_fine - q_main) for order p and a halved h:
/// 2^p / (2^p - 1).
fn fine_weight(p: f64) -> f64 {
    let r = 2f64.powf(p);
    r / (r - 1.0)
}

/// The spread of the fine and coarse extrapolations over what is left of
/// the fine one's error when the next term is of order p + 1 (7 for p = 2
/// and a coarse ratio of 2). `r` is the coarse run's h over the main run's.
/// With q = q* + A h^p + B h^(p+1), the fine extrapolation is off by
/// -B h_f^(p+1) k(2) and the coarse one by -B h^(p+1) k(r), with
/// k(r) = r^p (r - 1) / (r^p - 1).
fn spread_divisor(p: f64, r: f64) -> f64 {
    let k = |r: f64| r.powf(p) * (r - 1.0) / (r.powf(p) - 1.0);
    2f64.powf(p + 1.0) * k(r) / k(2.0) - 1.0
}

/// The lowest observed order that counts as asymptotic: half the scheme's
/// (0.5 in dt and for the paper's model in n, 1 for the trapezoid model).
/// Below it the runs are not in the asymptotic range, and the spread of
/// the two extrapolations is all that is known of what is left.
fn least_order(p: f64) -> f64 {
    0.5 * p
}
/// A difference counts as observed when it is this many times the two
/// runs' settling noise.
const OBSERVABLE: f64 = 5.0;
/// A quantity whose observed order is within this of the scheme's shows
/// the runs to be in the asymptotic range.
const CLEAN_ORDER: f64 = 0.3;
/// The share of the parts' sizes added to the size of their signed sum:
/// the error model's signs hold only roughly at coarse resolutions.
const MODEL_SHARE: f64 = 0.25;
/// What is left after extrapolation, from the spread of two
/// extrapolations, is counted this many times over: the coarse rungs sit
/// nearest the edge of the asymptotic range, where the next term is not
/// yet the only one (docs/numerics.md, "How honest the estimate is").
const MARGIN: f64 = 1.25;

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

/// One quantity's values along a ladder, with their settling noise
/// (relative change still to come) and the quantity's still floor.
#[derive(Debug, Clone, Copy)]
struct Rungs {
    coarse: f64,
    main: f64,
    fine: f64,
    noise: [f64; 3],
    /// Values below it are zero to the precision the solver measures them
    /// in (`Scene::still_velocity` for the velocity): their differences are
    /// round-off, and their ladder says nothing (equal drags: the velocity
    /// is zero by symmetry, and its ladder must not distrust the power's).
    floor: f64,
}

impl Ladder {
    fn of(q: Rungs) -> Ladder {
        let noise = |a: f64, b: f64| OBSERVABLE * q.main.abs() * (a + b).max(1e-12);
        let (dc, df) = (q.main - q.coarse, q.fine - q.main);
        let still = [q.coarse, q.main, q.fine].iter().all(|v| v.abs() < q.floor);
        if still
            || dc.abs() <= noise(q.noise[0], q.noise[1])
            || df.abs() <= noise(q.noise[1], q.noise[2])
        {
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

    /// Whether the ladder looks asymptotic: monotone, with an order of at
    /// least `least` (or differences at the noise). A higher order than
    /// the scheme's is no sign of trouble: the leading term is small, and
    /// the next one, which the spread measures, is what is left.
    fn asymptotic(self, least: f64) -> bool {
        match self {
            Ladder::Unobserved => true,
            Ladder::Order(p) => p >= least,
            Ladder::SignChange { .. } => false,
        }
    }

    /// The main run's error from this ladder: `assumed` is the correction
    /// at the assumed order; an observed lower order, or a sign change, can
    /// only make it larger. Orders below `floor` (or negative: growing
    /// differences) are pre-asymptotic and say nothing of the error's size,
    /// which is then taken as that of an order-`floor` power law.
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

/// Each quantity's own value of a per-quantity pair of observables.
fn pick(o: &Observables, i: usize) -> f64 {
    [o.velocity, o.power, o.efficiency][i]
}

/// Three per-quantity results as observables.
fn from_fn(f: impl Fn(usize) -> f64) -> Observables {
    Observables {
        velocity: f(0),
        power: f(1),
        efficiency: f(2),
    }
}

/// A run's relative change still to come, capped at 100 %: a run that did
/// not settle has no finite tail estimate and counts as wholly uncertain
/// rather than infinite (null in JSON).
fn tail(r: &Run) -> Observables {
    r.tail.map(|x| if x.is_finite() { x.min(1.0) } else { 1.0 })
}

/// A run's error from its transient, relative, as a size: which way the
/// change still to come goes, read off two or three decaying differences,
/// is not to be trusted (a decay that alternates reverses it).
fn transient_size(r: &Run) -> Share {
    Share {
        signed: Observables::default(),
        unsigned: tail(r),
    }
}

/// One direction of refinement: the main run between the companion that
/// halves its h and the one that doubles it.
struct Direction<'a> {
    /// The order of convergence assumed.
    order: f64,
    /// The lowest observed order that counts as asymptotic.
    least: f64,
    main: &'a Run,
    fine: Option<&'a Run>,
    /// With its h over the main run's.
    coarse: Option<(&'a Run, f64)>,
    /// False when a run at this direction's coarse h turned erratic and was
    /// left out: the coarse rung is then outside the asymptotic range,
    /// whatever its ladder shows.
    trusted: bool,
}

/// What is left of an extrapolated value's error, in one part: where the
/// error model holds (the runs are in the asymptotic range), the next
/// term itself, with its sign; where it does not, only a size.
#[derive(Debug, Clone, Copy, Default)]
struct Left {
    signed: Observables,
    unsigned: Observables,
}

impl Left {
    /// Its size, as the part is reported.
    fn size(&self) -> Observables {
        self.signed.zip(self.unsigned, |s, u| s.abs() + u)
    }
}

/// What a direction says of the main run's error.
struct Assessed<'a> {
    /// Extrapolated minus main.
    correction: Observables,
    /// The run that carries the correction and its weight w in
    /// x = ... + w (q_run - q_main).
    carrier: Option<(&'a Run, f64)>,
    /// What is left of the error after the correction.
    left: Left,
    /// The main run's own error in this direction.
    raw: Observables,
    velocity_order: Option<f64>,
}

impl<'a> Direction<'a> {
    fn ladders(&self, floor: &Observables) -> [Ladder; 3] {
        let (Some(fine), Some((coarse, _))) = (self.fine, self.coarse) else {
            return [Ladder::Unobserved; 3];
        };
        let runs = [coarse, self.main, fine];
        let (vals, tails) = (runs.map(values), runs.map(tail));
        [0, 1, 2].map(|i| {
            Ladder::of(Rungs {
                coarse: pick(&vals[0], i),
                main: pick(&vals[1], i),
                fine: pick(&vals[2], i),
                noise: [0, 1, 2].map(|k| pick(&tails[k], i)),
                floor: pick(floor, i),
            })
        })
    }

    fn assess(&self, floor: &Observables) -> Option<Assessed<'a>> {
        let (p, m) = (self.order, values(self.main));
        let w = fine_weight(p);
        let fine = self.fine.map(|f| (f, values(f).zip(m, |q, m| (q - m) * w)));
        let coarse = self.coarse.map(|(c, r)| {
            let rp = r.powf(p) - 1.0;
            (c, r, m.zip(values(c), |m, q| (m - q) / rp), -1.0 / rp)
        });
        let ladders = self.ladders(floor);
        let (correction, carrier) = match (fine, coarse) {
            (Some((run, corr)), _) => (corr, Some((run, w))),
            (None, Some((run, _, corr, wc))) => (corr, Some((run, wc))),
            (None, None) => return None,
        };
        // The runs, not a quantity, are in the asymptotic range or not: a
        // quantity whose ladder looks pre-asymptotic beside one whose order
        // is the scheme's has a leading term near zero, not a bad rung.
        let clean = ladders
            .iter()
            .any(|l| l.order().is_some_and(|o| (o - p).abs() <= CLEAN_ORDER));
        let modelled = |i: usize| self.trusted && (clean || ladders[i].asymptotic(self.least));
        let left = match (fine, coarse) {
            (Some((_, f)), Some((_, r, c, _))) => {
                // The fine extrapolation is off by -spread / divisor
                // (`spread_divisor`).
                let spread = f.zip(c, |f, c| f - c);
                let next = |i: usize| -MARGIN * pick(&spread, i) / spread_divisor(p, r);
                Left {
                    signed: from_fn(|i| if modelled(i) { next(i) } else { 0.0 }),
                    unsigned: from_fn(|i| {
                        if modelled(i) {
                            0.0
                        } else {
                            pick(&spread, i).abs()
                        }
                    }),
                }
            }
            _ => Left {
                signed: Observables::default(),
                unsigned: correction.map(|c| c.abs() / 2.0),
            },
        };
        let diff_fine = |i: usize| fine.map_or(0.0, |(_, f)| pick(&f, i) / w);
        let sizes = left.size();
        let raw = from_fn(|i| {
            let corr = pick(&correction, i);
            ladders[i].raw_error(corr, diff_fine(i), self.least) + pick(&sizes, i)
        });
        Some(Assessed {
            correction,
            carrier,
            left,
            raw,
            velocity_order: ladders[0].order(),
        })
    }
}

/// The term the corrections in n and in dt leave between them: with
/// q = q* + a h^p + b dt^2 + c h^p dt^2, the extrapolated value is off by
/// -c h^p dt^2, which the run at half the links and half the steps
/// measures together with the two halves: q_cc - q_sc - q_tc + q_main is
/// c h^p dt^2 (r_s^p - 1)(2^2 - 1).
fn cross(r: &Runs, p: f64, space_ratio: f64) -> Option<Left> {
    let (tc, sc, cc) = (
        r.time_coarse.as_ref()?,
        r.space_coarse.as_ref()?,
        r.coarse.as_ref()?,
    );
    let [m, tc, sc, cc] = [&r.main, tc, sc, cc].map(values);
    let divisor = (space_ratio.powf(p) - 1.0) * 3.0;
    let x = from_fn(|i| pick(&cc, i) - pick(&sc, i) - pick(&tc, i) + pick(&m, i));
    Some(Left {
        signed: x.map(|x| -MARGIN * x / divisor),
        unsigned: Observables::default(),
    })
}

/// A value below its still floor (`Scene::still_velocity` for the
/// velocity: equal drags, where the filament cannot swim) is zero to the
/// precision the solver measures it in, so its error is at least its size.
fn at_least_its_size_when_still(
    err: Observables,
    value: Observables,
    floor: &Observables,
) -> Observables {
    from_fn(|i| {
        let (e, v) = (pick(&err, i), pick(&value, i).abs());
        if v < pick(floor, i) {
            e.max(v)
        } else {
            e
        }
    })
}

/// The estimated error of the extrapolated values from its parts (in n, in
/// dt, between them, the transients, the drive's mismatch): the size of
/// the signed parts' sum, which the error model gives, plus
/// [`MODEL_SHARE`] of their sizes, plus the parts whose sign is unknown.
fn extrapolated_left(lefts: &[Option<Left>]) -> Observables {
    let zero = Observables::default();
    let parts: Vec<Left> = lefts.iter().flatten().copied().collect();
    let signed = (parts.iter()).fold(zero, |a, l| a.zip(l.signed, |x, y| x + y));
    let signed_sizes = Observables::sum_abs(&parts.iter().map(|l| l.signed).collect::<Vec<_>>());
    let unsigned = Observables::sum_abs(&parts.iter().map(|l| l.unsigned).collect::<Vec<_>>());
    Observables::sum_abs(&[signed, signed_sizes.map(|s| MODEL_SHARE * s), unsigned])
}

/// The cross term when the run that measures it could not run (it turned
/// erratic, or there are too few beads): that of errors that compound,
/// q = q* (1 + a h^p)(1 + b dt^2), whose cross term is the product of the
/// two corrections over the value.
fn guessed_cross(
    time: &Option<Assessed>,
    space: &Option<Assessed>,
    m: Observables,
) -> Option<Left> {
    let (t, s) = (time.as_ref()?.correction, space.as_ref()?.correction);
    let product = from_fn(|i| {
        let q = pick(&m, i);
        if q == 0.0 {
            0.0
        } else {
            (pick(&t, i) * pick(&s, i) / q).abs()
        }
    });
    Some(Left {
        signed: Observables::default(),
        unsigned: product,
    })
}

/// A run's relative share of some uncertainty (its transient, its drive's
/// mismatch) in the units of its values; the velocity's relative to the
/// velocity or to `still` when that is larger (`observe::settled`).
fn absolute(run: &Run, share: Share, still: f64) -> Share {
    let v = values(run);
    let scale = Observables {
        velocity: v.velocity.abs().max(still),
        power: v.power.abs(),
        efficiency: v.efficiency.abs(),
    };
    Share {
        signed: share.signed.zip(scale, |s, q| s * q),
        unsigned: share.unsigned.zip(scale, |s, q| s * q),
    }
}

/// A run's error from one cause, relative to its values: signed where the
/// cause says which way it goes, else only its size.
#[derive(Debug, Clone, Copy, Default)]
struct Share {
    signed: Observables,
    unsigned: Observables,
}

/// How a per-run uncertainty reaches the (extrapolated, raw) values. The
/// corrections are differences of runs, so a companion's share enters them
/// as much as the main run's does: the extrapolated value is
/// m + w_t (q_time - m) + w_s (q_space - m), bounded by its weights'
/// magnitudes; the raw value's error estimate carries the main run's own
/// share, plus what the shares do to the two corrections at these weights.
fn through_weights(
    main: Share,
    time: (Share, f64),
    space: Option<(Share, f64)>,
) -> (Left, Observables) {
    let (et, wt) = time;
    let (es, ws) = space.unwrap_or_default();
    let wm = 1.0 - wt - ws;
    let sum = |f: &dyn Fn(&Share) -> Observables, abs: bool| {
        let w = |w: f64| if abs { w.abs() } else { w };
        from_fn(|i| {
            w(wm) * pick(&f(&main), i) + w(wt) * pick(&f(&et), i) + w(ws) * pick(&f(&es), i)
        })
    };
    let x = Left {
        signed: sum(&|s| s.signed, false),
        unsigned: sum(&|s| s.unsigned, true),
    };
    let size = |s: &Share| s.signed.zip(s.unsigned, |a, b| a.abs() + b);
    let (em, et, es) = (size(&main), size(&et), size(&es));
    let raw = from_fn(|i| {
        let m = pick(&em, i);
        m + wt.abs() * (pick(&et, i) + m) + ws.abs() * (pick(&es, i) + m)
    });
    (x, raw)
}

/// A run's error from its mismatch of the end angle asked for (a torque
/// given by angle), relative: to leading order the speed and the power go
/// as the angle squared, and the efficiency (U^2 / P) then as the angle
/// squared too.
fn mismatch(scene: &Scene, run: &Run) -> Option<Share> {
    let Drive::TorqueAngle { max_angle_deg } = scene.drive() else {
        return None;
    };
    let d = (run.report.drive.max_angle_deg - max_angle_deg) / max_angle_deg;
    let speed = run.report.cycle_averages.velocity.signum();
    Some(Share {
        signed: Observables {
            velocity: 2.0 * d * speed,
            power: 2.0 * d,
            efficiency: 2.0 * d,
        },
        unsigned: Observables::default(),
    })
}

/// The estimate from the runs (module docs of [`super`]).
pub(super) fn assess(scene: &Scene, r: &Runs) -> ErrorEstimate {
    let m = values(&r.main);
    let still = scene.still_velocity(m.power);
    let floor = Observables {
        velocity: still,
        power: 0.0,
        efficiency: efficiency(still, m.power, scene.drag_ratio(), scene.period()),
    };
    let p = scene.discretisation().order();
    let n_links = (r.main.report.numerics.beads - 1) as f64;
    let space_ratio = |c: &Run| n_links / (c.report.numerics.beads - 1) as f64;
    let time = Direction {
        order: 2.0,
        least: least_order(2.0),
        main: &r.main,
        fine: Some(&r.time_fine),
        coarse: r.time_coarse.as_ref().map(|c| (c, 2.0)),
        trusted: !r.erratic_half_steps,
    }
    .assess(&floor);
    let space = Direction {
        order: p,
        least: least_order(p),
        main: &r.main,
        fine: r.space_fine.as_ref(),
        coarse: r.space_coarse.as_ref().map(|c| (c, space_ratio(c))),
        trusted: true,
    }
    .assess(&floor);
    let zero = Observables::default();
    let correction = |d: &Option<Assessed>| d.as_ref().map_or(zero, |d| d.correction);
    let measured = (r.space_coarse.as_ref()).and_then(|c| cross(r, p, space_ratio(c)));
    let cross = measured.or_else(|| guessed_cross(&time, &space, m));
    let x = m
        .zip(correction(&time), |a, b| a + b)
        .zip(correction(&space), |a, b| a + b);
    // Each run's transient and drive mismatch, through the weights of the
    // runs that carry the corrections.
    let carried = |d: &Option<Assessed>, share: &dyn Fn(&Run) -> Share| {
        d.as_ref()
            .and_then(|d| d.carrier)
            .map(|(run, w)| (absolute(run, share(run), still), w))
    };
    let spread = |share: &dyn Fn(&Run) -> Share| {
        let main = absolute(&r.main, share(&r.main), still);
        let t = carried(&time, share).unwrap_or((Share::default(), 0.0));
        through_weights(main, t, carried(&space, share))
    };
    // The companions' transients need not go the way the main run's does:
    // one that starts from a resampled shape settles onto its own periodic
    // state, so they count at the weights' sizes.
    let (x_transient, raw_transient) = spread(&transient_size);
    let drive_share = |run: &Run| mismatch(scene, run).unwrap_or_default();
    let drive = mismatch(scene, &r.main).map(|_| spread(&drive_share));
    let lefts = [
        time.as_ref().map(|d| d.left),
        space.as_ref().map(|d| d.left),
        cross,
        Some(x_transient),
        drive.map(|d| d.0),
    ];
    let x_total = at_least_its_size_when_still(extrapolated_left(&lefts), x, &floor);
    let raw = |d: &Option<Assessed>| d.as_ref().map(|d| d.raw);
    let cross_size = cross.map(|c| c.size());
    let raw_parts = [
        raw(&time),
        raw(&space),
        cross_size,
        Some(raw_transient),
        drive.map(|d| d.1),
    ];
    let raw_total = Observables::sum_abs(&raw_parts.iter().flatten().copied().collect::<Vec<_>>());
    let raw_total = at_least_its_size_when_still(raw_total, m, &floor);
    let x_parts = lefts.map(|l| l.map(|l| l.size()));
    let reason = distrust(r).or_else(|| {
        space
            .is_none()
            .then(|| "no space companion could run (too few or too many beads)".into())
    });
    let reported = match reason {
        None => Reported::Extrapolated,
        Some(_) => Reported::Raw,
    };
    let (parts, total) = match reported {
        Reported::Extrapolated => (x_parts, x_total),
        Reported::Raw => (raw_parts, raw_total),
    };
    let [time_part, space_part, cross_part, transient_part, drive_part] = parts;
    ErrorEstimate {
        reported,
        reason,
        velocity: total.velocity,
        power: total.power,
        efficiency: total.efficiency,
        time: time_part.unwrap_or_default(),
        space: space_part,
        cross: cross_part,
        transient: transient_part.unwrap_or_default(),
        drive: drive_part,
        max_angle_deg: angle_error(scene, r, reported, &time, &space),
        extrapolated: x,
        extrapolated_error: x_total,
        raw: m,
        raw_error: raw_total,
        order_beads: space.as_ref().and_then(|d| d.velocity_order),
        order_steps: time.as_ref().and_then(|d| d.velocity_order),
    }
}

/// Why the extrapolation cannot be trusted, if it cannot: a run that did
/// not settle has no periodic value to extrapolate.
fn distrust(r: &Runs) -> Option<String> {
    if !r.main.report.cycle_averages.converged {
        return Some("the main run did not settle".into());
    }
    let unsettled = |c: &Run| !c.report.cycle_averages.converged;
    r.companions().find(|(_, c)| unsettled(c)).map(|(role, _)| {
        format!(
            "the {} companion did not settle within its cycles",
            role.name()
        )
    })
}

/// The estimated error, in degrees, of the end angle the reported values
/// belong to, against the angle asked for (a torque given by angle). Every
/// run matches its own measured angle, and the measurement's own error in
/// n and dt is extrapolated away with the values, so the extrapolated
/// values' angle is off by the runs' mismatches at the correction weights.
/// The main run's is off by its own mismatch and by its measurement's
/// error: the B that matches the angle in the limit is the extrapolated
/// one, B_x, and the main run's true angle is about target B / B_x.
fn angle_error(
    scene: &Scene,
    r: &Runs,
    reported: Reported,
    time: &Option<Assessed>,
    space: &Option<Assessed>,
) -> Option<f64> {
    let Drive::TorqueAngle { max_angle_deg } = scene.drive() else {
        return None;
    };
    let off = |run: &Run| (run.report.drive.max_angle_deg - max_angle_deg).abs();
    let weighted = |d: &Option<Assessed>| {
        d.as_ref()
            .and_then(|d| d.carrier)
            .map_or((0.0, 0.0), |(run, w)| (off(run) * w.abs(), w))
    };
    let ((t_off, wt), (s_off, ws)) = (weighted(time), weighted(space));
    match reported {
        Reported::Extrapolated => Some((1.0 - wt - ws).abs() * off(&r.main) + t_off + s_off),
        Reported::Raw => {
            let b = |run: &Run| run.report.drive.amplitude;
            let step = |d: &Option<Assessed>| {
                (d.as_ref().and_then(|d| d.carrier))
                    .map_or(0.0, |(run, w)| w * (b(run) - b(&r.main)))
            };
            let bx = b(&r.main) + step(time) + step(space);
            let measured = max_angle_deg * ((b(&r.main) - bx) / bx).abs();
            Some(off(&r.main) + measured)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::estimate::companions::run_all;
    use crate::sim::estimate::Parallel;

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

    /// Sets a run's three values to q and its change still to come to
    /// `remaining` (relative).
    fn set(r: &mut Run, q: f64, remaining: f64) {
        let c = &mut r.report.cycle_averages;
        (c.velocity, c.power, c.efficiency) = (q, q, q);
        r.tail = Observables::default().map(|_| remaining);
    }

    /// Runs whose values follow q(h, k) = 1 + h^2 + b h^3 + k^2 + c h^2 k^2
    /// in the link length h and the step k (second order in both, the
    /// trapezoid model's and BDF2's, with a third-order term in h and a
    /// cross term), with no transient.
    fn power_law(b: f64, c: f64) -> (Scene, Runs) {
        let (scene, mut r) = runs_of_a_small_scene();
        let (h, k) = (1.0 / 12.0, 0.05);
        let q = |h: f64, k: f64| 1.0 + h * h + b * h * h * h + k * k + c * h * h * k * k;
        set(&mut r.main, q(h, k), 0.0);
        set(&mut r.time_fine, q(h, k / 2.0), 0.0);
        set(r.time_coarse.as_mut().unwrap(), q(h, 2.0 * k), 0.0);
        set(r.space_fine.as_mut().unwrap(), q(h / 2.0, k), 0.0);
        set(r.space_coarse.as_mut().unwrap(), q(2.0 * h, k), 0.0);
        set(r.coarse.as_mut().unwrap(), q(2.0 * h, 2.0 * k), 0.0);
        (scene, r)
    }

    #[test]
    fn what_is_left_is_the_next_terms_and_the_cross_term() {
        for (b, c) in [(0.5, 0.0), (-0.5, 3.0), (2.0, -2.0), (0.0, 5.0)] {
            let (scene, runs) = power_law(b, c);
            let e = assess(&scene, &runs);
            assert_eq!(e.reported, Reported::Extrapolated, "b = {b}, c = {c}");
            let truth = (e.extrapolated.velocity - 1.0).abs();
            // The spread of the two extrapolations over 7 is the fine one's
            // error in h exactly for this law, and the cross term is
            // measured exactly, each counted MARGIN times over; their signed
            // sum is then MARGIN times the error, and the estimate adds
            // MODEL_SHARE of the parts' sizes.
            let space = e.space.unwrap().velocity;
            let cross = e.cross.unwrap().velocity;
            let exact_space = MARGIN * (b * (1.0f64 / 24.0).powi(3) * 4.0 / 3.0).abs();
            let exact_cross = MARGIN * (c * (1.0f64 / 12.0).powi(2) * 0.05f64.powi(2)).abs();
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b + 1e-15;
            assert!(
                close(space, exact_space),
                "b = {b}: space {space:e}, exact {exact_space:e}"
            );
            assert!(
                close(cross, exact_cross),
                "c = {c}: cross {cross:e}, exact {exact_cross:e}"
            );
            assert!(
                e.time.velocity < 1e-12,
                "no time remainder for this law: {:e}",
                e.time.velocity
            );
            let most = MARGIN * truth + MODEL_SHARE * (space + cross);
            assert!(
                e.velocity >= truth && e.velocity <= most * (1.0 + 1e-9),
                "b = {b}, c = {c}: estimated {:e}, true error {truth:e}, at most {most:e}",
                e.velocity
            );
        }
    }

    /// Which run of [`power_law`] a transient is put on.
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
        // The extrapolated value's weights (trapezoid, p = 2): with the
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
            let (scene, mut runs) = power_law(0.5, 0.0);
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
    fn the_spread_divisor_is_seven_for_halved_steps_of_a_second_order_scheme() {
        assert!((spread_divisor(2.0, 2.0) - 7.0).abs() < 1e-12);
        assert!((spread_divisor(1.0, 2.0) - 3.0).abs() < 1e-12);
        // A coarse companion of 5 links under a main run of 11 is 2.2 times
        // coarser: its extrapolation is off by more, so the spread is a
        // larger multiple of the fine one's error.
        assert!(spread_divisor(2.0, 2.2) > 7.0);
    }
}
