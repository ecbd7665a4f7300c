//! Experiment 10: the actin example, in lab units through `sim::physical`.

use super::*;
use crate::sim::physical::{Physical, PhysicalInput};

experiment!(ActinExample, plan_actin, ActinRuns, report_actin);

/// The actin filament of the paper's example, and the assumptions: lab
/// units as a spec's `physical` takes them, so that the drags and Sp come
/// from `sim::physical` (slender-body drag), as they would for a user.
pub(super) struct Actin {
    pub units: PhysicalInput,
    /// Heave amplitude h0 / L.
    pub amplitude: f64,
}

pub(super) const ACTIN: Actin = Actin {
    units: PhysicalInput {
        length_um: 50.0,
        // Persistence length ~16 um times kT = 4.1e-3 pN um.
        bending_rigidity_pn_um2: 0.065,
        frequency_hz: 1.0,
        // Water, and a radius of 4 nm.
        viscosity_mpa_s: Some(1.0),
        radius_nm: Some(4.0),
        xi_perp_pn_s_um2: None,
        xi_par_pn_s_um2: None,
    },
    amplitude: 0.25,
};

impl Actin {
    /// The drags and Sp of these units (valid: a unit test checks it).
    fn physical(&self) -> Physical {
        Physical::from_input(&self.units).expect("the actin example's lab units are valid")
    }

    /// xi_perp, pN s / um^2.
    pub fn xi_perp(&self) -> f64 {
        self.physical().xi_perp
    }

    /// xi_par, pN s / um^2.
    pub fn xi_par(&self) -> f64 {
        self.physical().xi_par
    }

    /// Sp = L (omega xi_perp / k)^(1/4).
    pub fn sp(&self) -> f64 {
        self.physical().sp()
    }

    /// k, pN um^2.
    pub fn rigidity_pn_um2(&self) -> f64 {
        self.units.bending_rigidity_pn_um2
    }

    /// um/s of a velocity in lengths per cycle.
    pub fn um_per_s(&self, v: f64) -> f64 {
        v * self.units.length_um * self.units.frequency_hz
    }
}

pub(super) fn actin_ratios() -> [f64; 2] {
    [GAMMA, ACTIN.xi_perp() / ACTIN.xi_par()]
}

/// The runs of experiment 10: the actin scene at each of
/// [`actin_ratios`], and experiment 5's h0 = 0.25 series (planned again,
/// the same runs) for the plot.
pub(super) struct ActinRuns {
    by_ratio: Series,
    curve: Series,
}

pub(super) fn plan_actin(mode: Mode, runs: &mut Plan) -> ActinRuns {
    let sp = ACTIN.sp();
    let by_ratio = Series::plan(runs, actin_ratios(), |r| {
        (
            format!("10 actin drag ratio {}", g(r)),
            heave_with(mode, sp, ACTIN.amplitude, r, None),
        )
    });
    ActinRuns {
        by_ratio,
        curve: plan_large_h0(mode, runs, ACTIN.amplitude),
    }
}

/// A line of `actin.csv`.
#[derive(Serialize, Default)]
pub(super) struct ActinRow {
    sp: f64,
    drag_ratio: f64,
    amplitude: f64,
    theory_um_per_s: f64,
    simulation_um_per_s: f64,
    simulation_err_um_per_s: f64,
    ratio: f64,
    status: String,
}

pub(super) fn report_actin(runs: &ActinRuns, ctx: &Ctx) -> Result<Section, ReproduceError> {
    let a = &ACTIN;
    let sp = a.sp();
    let mut lines = Vec::new();
    let mut rows = vec![Row {
        exp: 10,
        claim: "Actin, 50 um, 1 Hz, amplitude 25 % of the length: Sp (not stated; much higher than 4)".into(),
        ours: format!(
            "Sp = {} from k = {} pN um^2, eta = 1 mPa s, r = 4 nm, xi_perp = 4 pi eta / (ln(L/r) + 1/2) = {} pN s/um^2",
            g(sp),
            g(a.rigidity_pn_um2()),
            g2(a.xi_perp())
        ),
        verdict: Verdict::Info,
        note: format!(
            "k = 0.06 to 0.07 pN um^2 gives Sp {} to {}",
            g(sp * (a.rigidity_pn_um2() / 0.07).powf(0.25)),
            g(sp * (a.rigidity_pn_um2() / 0.06).powf(0.25))
        ),
    }];
    let mut curve_sim = Vec::new();
    for (k, (r, o)) in runs.by_ratio.outcomes(ctx.results).into_iter().enumerate() {
        let th = th_heave(sp, a.amplitude, r)?;
        let th_um = a.um_per_s(th.velocity);
        let (sim_um, sim_err, st) = match o {
            Ok(m) => (
                a.um_per_s(m.velocity),
                a.um_per_s(m.velocity_err),
                status(o),
            ),
            Err(_) => (f64::NAN, f64::NAN, status(o)),
        };
        lines.push(ActinRow {
            sp,
            drag_ratio: r,
            amplitude: a.amplitude,
            theory_um_per_s: th_um,
            simulation_um_per_s: sim_um,
            simulation_err_um_per_s: sim_err,
            ratio: sim_um / th_um,
            status: st,
        });
        curve_sim.push((r, sim_um.abs()));
        let ratio = sim_um / th_um;
        let ratio_err = (sim_err / th_um).abs();
        if k == 0 {
            rows.push(Row {
                exp: 10,
                claim: "Small-deviation estimate of the speed: about 1.7 um/s".into(),
                ours: format!(
                    "{} um/s (linear theory at Sp {}, drag ratio 1.5, h0 = 0.25 L)",
                    g(th_um.abs()),
                    g(sp)
                ),
                verdict: Verdict::from((th_um.abs() / 1.7 - 1.0).abs() <= 0.1),
                note: "assumed drag ratio 1.5 (the paper's); velocity towards the driven end"
                    .into(),
            });
            rows.push(Row {
                exp: 10,
                claim: "The simulation gives about a quarter of that estimate".into(),
                ours: format!(
                    "{} um/s, {} of the estimate",
                    pm(sim_um.abs(), sim_err),
                    pm(ratio, ratio_err)
                ),
                verdict: Verdict::from((ratio - 0.25).abs() <= 0.06 + 2.0 * ratio_err),
                note: "same scene as exp. 5 at h0 = 0.25 near Sp 30 (converged in beads and steps); the paper's phrase \"a reduction by a factor 1/4\" may also mean to 3/4".into(),
            });
        } else {
            rows.push(Row {
                exp: 10,
                claim: "(not in the paper) with the slender-body drag ratio instead of 1.5".into(),
                ours: format!(
                    "drag ratio {} (xi_par = 2 pi eta / (ln(L/r) - 1/2)): estimate {} um/s, simulation {} um/s ({} of it)",
                    g(r),
                    g(th_um.abs()),
                    pm(sim_um.abs(), sim_err),
                    g(ratio)
                ),
                verdict: Verdict::Info,
                note: String::new(),
            });
        }
    }
    ctx.csv("actin.csv", &lines)?;
    // The actin point on the h0 = 0.25 curve of exp. 5 (speed in um/s against Sp).
    let grid = runs.curve.xs();
    let curve = column(&ok_points(&runs.curve.outcomes(ctx.results)), |m| {
        -a.um_per_s(m.velocity)
    });
    let dense = logspace(grid[0], grid[grid.len() - 1] * 1.1, 80);
    let th_curve = theory_at(&dense, |s| {
        Ok(-a.um_per_s(th_heave(s, a.amplitude, GAMMA)?.velocity))
    })?;
    let fig = against_theory(
        "Actin, 50 um at 1 Hz, h0 = 0.25 L: speed if only Sp varied",
        Axis::log("Sp"),
        Axis::log("speed (um/s)"),
        ("linear theory", th_curve),
    )
    .curve(Curve::line_markers(
        "simulation, h0 = 0.25 L",
        COLORS[0],
        curve,
    ))
    .curve(Curve::markers(
        "actin, Sp from lab values",
        COLORS[1],
        vec![(sp, curve_sim.first().map_or(f64::NAN, |c| c.1))],
    ));
    ctx.write("actin.svg", fig.render())?;
    Ok(Section {
        exp: 10,
        title: "The actin example".into(),
        text: format!(
            "A 50 um actin filament (bending rigidity {} pN um^2, i.e. persistence length about \
             16 um), radius 4 nm, in water (1 mPa s), driven by heave at 1 Hz with h0 = 0.25 L. \
             Drag per length from slender-body theory for a rod of length L and radius r \
             (Batchelor 1970, Cox 1970, as quoted by Lauga and Powers, Rep. Prog. Phys. 72, \
             096601 (2009)): xi_perp = 4 pi eta / (ln(L/r) + 1/2), xi_par = 2 pi eta / \
             (ln(L/r) - 1/2). The speed is v L f with v in lengths per cycle. The paper's drag \
             ratio 1.5 is assumed for the comparison; the slender-body ratio {} is shown too. \
             The plot puts the actin point on the h0 = 0.25 L curve of experiment 5 in um/s.",
            g(a.rigidity_pn_um2()),
            g(a.xi_perp() / a.xi_par())
        ),
        figures: vec![("actin.svg".into(), "The actin example".into())],
        csvs: vec!["actin.csv".into()],
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actin_units_are_valid_and_slender() {
        let p = Physical::from_input(&ACTIN.units).expect("valid units");
        // ln(L / a) = ln(50 um / 4 nm) = 9.43: xi_perp / xi_par = 1.78.
        assert!((1.7..1.85).contains(&p.drag_ratio()), "{}", p.drag_ratio());
    }

    #[test]
    fn actin_sperm_number_and_the_paper_estimate() {
        let sp = ACTIN.sp();
        assert!((29.0..30.5).contains(&sp), "Sp {sp}");
        let v = th_heave(sp, 0.25, GAMMA).expect("theory").velocity;
        // The paper: about 1.7 um/s from the small-deviation model.
        assert!(
            (ACTIN.um_per_s(v).abs() - 1.7).abs() < 0.1,
            "{}",
            ACTIN.um_per_s(v)
        );
    }
}
