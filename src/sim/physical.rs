//! Physical units: a spec may give the filament and the fluid in lab units
//! instead of `sp` and `drag_ratio`, and the result then adds dimensional
//! values beside the dimensionless ones.
//!
//! Drag per unit length. Given the viscosity eta and the filament radius
//! a, the resistive-force coefficients of a slender rod of length L are
//! taken from slender-body theory (Batchelor 1970, Cox 1970; as quoted by
//! Lauga and Powers, Rep. Prog. Phys. 72, 096601 (2009), section 4):
//!   xi_perp = 4 pi eta / (ln(L / a) + 1/2),
//!   xi_par  = 2 pi eta / (ln(L / a) - 1/2).
//! Or the two coefficients are given directly.
//!
//! Units: lengths in um, bending rigidity k in pN um^2, drag per length in
//! pN s / um^2 (= Pa s), viscosity in mPa s, frequency in Hz. Then
//! Sp = L (omega xi_perp / k)^(1/4) is dimensionless, a velocity of v
//! lengths per cycle is v L f um/s, and the dimensionless power unit
//! k^2 / (xi_perp L^5) is in pN um / s = 1e-6 pW.

use crate::sim::error::{check_positive, SpecError};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The filament and the drive in lab units, as a user writes them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicalInput {
    /// Filament length L, um.
    pub length_um: f64,
    /// Bending rigidity k, pN um^2.
    pub bending_rigidity_pn_um2: f64,
    /// Drive frequency f, Hz (omega = 2 pi f).
    pub frequency_hz: f64,
    /// Fluid viscosity, mPa s (water: about 1); with `radius_nm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity_mpa_s: Option<f64>,
    /// Filament radius, nm; with `viscosity_mpa_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_nm: Option<f64>,
    /// Transverse drag per length, pN s / um^2; with `xi_par_pn_s_um2`, instead of viscosity and radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xi_perp_pn_s_um2: Option<f64>,
    /// Longitudinal drag per length, pN s / um^2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xi_par_pn_s_um2: Option<f64>,
}

/// Validated physical parameters and what follows from them.
#[derive(Debug, Clone, PartialEq)]
pub struct Physical {
    pub input: PhysicalInput,
    pub xi_perp: f64,
    pub xi_par: f64,
}

impl Physical {
    /// Validates the lab units and derives the drag coefficients.
    pub fn from_input(p: &PhysicalInput) -> Result<Physical, SpecError> {
        check_positive("physical.length_um", p.length_um)?;
        check_positive(
            "physical.bending_rigidity_pn_um2",
            p.bending_rigidity_pn_um2,
        )?;
        check_positive("physical.frequency_hz", p.frequency_hz)?;
        let (xi_perp, xi_par) = match (
            p.viscosity_mpa_s,
            p.radius_nm,
            p.xi_perp_pn_s_um2,
            p.xi_par_pn_s_um2,
        ) {
            (Some(eta), Some(r), None, None) => {
                let eta = check_positive("physical.viscosity_mpa_s", eta)? * 1e-3; // Pa s = pN s / um^2
                let r = check_positive("physical.radius_nm", r)? * 1e-3; // um
                let log = (p.length_um / r).ln();
                if log <= 1.0 {
                    return Err(SpecError::new(
                        "physical.radius_nm",
                        format!("the filament must be slender (length / radius > e); got ln(L / a) = {log:.3}"),
                    ));
                }
                (4.0 * PI * eta / (log + 0.5), 2.0 * PI * eta / (log - 0.5))
            }
            (None, None, Some(perp), Some(par)) => (
                check_positive("physical.xi_perp_pn_s_um2", perp)?,
                check_positive("physical.xi_par_pn_s_um2", par)?,
            ),
            _ => {
                return Err(SpecError::new(
                    "physical",
                    "give viscosity_mpa_s and radius_nm, or xi_perp_pn_s_um2 and xi_par_pn_s_um2",
                ))
            }
        };
        Ok(Physical {
            input: p.clone(),
            xi_perp,
            xi_par,
        })
    }

    pub fn omega(&self) -> f64 {
        2.0 * PI * self.input.frequency_hz
    }

    /// The filament's radius over its length, a / L, when the radius is
    /// given (with the viscosity).
    pub fn radius(&self) -> Option<f64> {
        let (a, _) = (self.input.radius_nm?, self.input.viscosity_mpa_s?);
        Some(a * 1e-3 / self.input.length_um)
    }

    /// Sp = L (omega xi_perp / k)^(1/4).
    pub fn sp(&self) -> f64 {
        self.input.length_um
            * (self.omega() * self.xi_perp / self.input.bending_rigidity_pn_um2).powf(0.25)
    }

    pub fn drag_ratio(&self) -> f64 {
        self.xi_perp / self.xi_par
    }

    /// Dimensional values of a result's cycle averages.
    /// `velocity` is the swimming velocity, `lab` its lab-frame (x, y)
    /// components, all in lengths per cycle.
    pub fn report(&self, velocity: f64, lab: [f64; 2], power: f64) -> PhysicalReport {
        PhysicalReport {
            sp: self.sp(),
            drag_ratio: self.drag_ratio(),
            xi_perp_pn_s_um2: self.xi_perp,
            xi_par_pn_s_um2: self.xi_par,
            omega_rad_s: self.omega(),
            velocity_um_s: self.um_per_s(velocity),
            velocity_x_um_s: self.um_per_s(lab[0]),
            velocity_y_um_s: self.um_per_s(lab[1]),
            power_pw: self.pw(power),
            velocity_error_um_s: None,
            power_error_pw: None,
        }
    }

    /// A velocity (or its error) in lengths per cycle, in um/s.
    pub fn um_per_s(&self, v: f64) -> f64 {
        v * self.input.length_um * self.input.frequency_hz
    }

    /// A power (or its error) in k^2 / (xi_perp L^5), in pW.
    pub fn pw(&self, p: f64) -> f64 {
        let (l, k) = (self.input.length_um, self.input.bending_rigidity_pn_um2);
        p * k * k / (self.xi_perp * l.powi(5)) * 1e-6
    }
}

/// A result's dimensional values, for a spec given in physical units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicalReport {
    /// The Sperm number derived from the physical values.
    pub sp: f64,
    pub drag_ratio: f64,
    pub xi_perp_pn_s_um2: f64,
    pub xi_par_pn_s_um2: f64,
    pub omega_rad_s: f64,
    /// Swimming velocity along the mean axis, um/s (negative towards the
    /// driven end).
    pub velocity_um_s: f64,
    /// Lab-frame components of the centroid velocity, um/s.
    pub velocity_x_um_s: f64,
    pub velocity_y_um_s: f64,
    /// Mean drive power, pW.
    pub power_pw: f64,
    /// The estimated errors of the reported velocity (um/s) and power (pW),
    /// when the error estimate ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_error_um_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_error_pw: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn actin() -> PhysicalInput {
        PhysicalInput {
            length_um: 50.0,
            bending_rigidity_pn_um2: 0.066,
            frequency_hz: 1.0,
            viscosity_mpa_s: Some(1.0),
            radius_nm: Some(4.0),
            xi_perp_pn_s_um2: None,
            xi_par_pn_s_um2: None,
        }
    }

    #[test]
    fn slender_body_coefficients_and_sperm_number() {
        let p = Physical::from_input(&actin()).expect("valid");
        let log = (50.0f64 / 0.004).ln();
        assert!((p.xi_perp - 4.0 * PI * 1e-3 / (log + 0.5)).abs() < 1e-15);
        assert!((p.drag_ratio() - 2.0 * (log - 0.5) / (log + 0.5)).abs() < 1e-12);
        let sp = 50.0 * (2.0 * PI * p.xi_perp / 0.066f64).powf(0.25);
        assert!(
            (p.sp() - sp).abs() < 1e-12 && (29.0..30.0).contains(&p.sp()),
            "Sp {}",
            p.sp()
        );
    }

    #[test]
    fn dimensional_values_scale_as_documented() {
        let p = Physical::from_input(&actin()).expect("valid");
        let r = p.report(-0.01, [-0.01, 0.0], 2.0);
        assert!((r.velocity_um_s + 0.01 * 50.0).abs() < 1e-12);
        let unit = 0.066f64.powi(2) / (p.xi_perp * 50f64.powi(5)) * 1e-6;
        assert!((r.power_pw - 2.0 * unit).abs() < 1e-18 * unit.max(1.0));
    }

    #[test]
    fn bad_inputs_name_the_field() {
        let mut a = actin();
        a.radius_nm = None;
        assert_eq!(Physical::from_input(&a).unwrap_err().field, "physical");
        let mut a = actin();
        a.frequency_hz = -1.0;
        assert_eq!(
            Physical::from_input(&a).unwrap_err().field,
            "physical.frequency_hz"
        );
        let mut a = actin();
        a.radius_nm = Some(1e5);
        assert_eq!(
            Physical::from_input(&a).unwrap_err().field,
            "physical.radius_nm"
        );
    }
}
