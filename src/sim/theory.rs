//! Exact small-amplitude linear theory of the driven elastic filament
//! (Wiggins and Goldstein's "one-armed swimmer"), docs/model.md "The linear theory", in the
//! units and conventions of docs/model.md.
//!
//! # Units and conventions
//!
//! Filament length `L = 1`, bending stiffness `k = 1`, transverse drag per unit
//! length `xi_perp = 1`; hence `omega = Sp^4` and the period is
//! `T = 2 pi / Sp^4`. `drag_ratio` is `gamma = xi_perp / xi_par`, so
//! `xi_par = 1 / gamma`. At rest the filament lies on the x axis, `s` in
//! `[0, 1]`, driven at `s = 0`.
//!
//! # Equations
//!
//! The transverse displacement `h(s, t) = Re[H(s) e^{i omega t}]` obeys
//! `xi_perp h_t = -k h''''`, i.e. `H'''' = -i Sp^4 H`. Drives use the sine
//! convention, `sin(omega t) = Re[-i e^{i omega t}]`:
//!
//! * heave, `y(0, t) = h0 sin(omega t)`: `H(0) = -i h0`, `H''(0) = 0`
//!   (no torque), `H''(1) = H'''(1) = 0` (free end); `amplitude = h0 / L`.
//! * torque, couple `T(t) = B sin(omega t)` at `s = 0`, counterclockwise
//!   positive: `k H''(0) = i B`, `k H'''(0) = 0` (no end force),
//!   `H''(1) = H'''(1) = 0`; `amplitude = B L / k`.
//!
//! (The heave condition is written `H(0) = h0`, the cosine phase, while
//! the simulator drives with a sine; no cycle average depends on the phase.)
//!
//! Cycle averages use `<h g> = Re(H conj(G)) / 2` and `d/dt <-> i omega`:
//!
//! * mean swimming velocity `U = (xi_perp - xi_par) / (xi_par L)
//!   int_0^1 <h' h_t> ds = (gamma - 1) (omega / 2) Im int_0^1 H' conj(H) ds`
//!   (negative: toward the driven end), reported in lengths per cycle
//!   `U T / L = (gamma - 1) pi Im int H' conj(H) ds`;
//! * dissipation `xi_perp int <h_t^2> ds = (omega^2 / 2) int |H|^2 ds`;
//! * drive power: heave `<F h_t(0)>` with the end force `F = k h'''(0)`,
//!   torque `<T psi_t(0)>` with `T = -k h''(0)` and `psi ~ h'`; in the
//!   periodic state each equals the dissipation (the bending energy is
//!   periodic);
//! * efficiency `eta = xi_par L U^2 / <P>`;
//! * Wiggins-Goldstein scaling function (heave), defined by
//!   `U = h0^2 (1 - xi_perp / xi_par) omega / (4 sqrt 2 L) Y(Sp)`, so
//!   `Y = -2 sqrt 2 Im int H' conj(H) ds / h0^2`, independent of gamma;
//!   `Y ~ Sp^4` at small Sp and `Y -> 1` as `Sp -> infinity`;
//! * torque: the tangent-angle amplitude at the driven end is `|H'(0)|`
//!   (radians; reported in degrees). The problem is linear in `B`, so the `B`
//!   for a given angle is `angle / |H'(0)|` at `B = 1` ([`torque_for_angle`]).
//!
//! A useful identity (used as a test): with `h_t = -h''''` and the free end,
//! `int_0^1 h' h_t ds = h'(0) h'''(0) - h''(0)^2 / 2` at every instant. So
//! under heave `int <h' h_t> = Re(H'(0) conj H'''(0)) / 2`, and under torque
//! `int <h' h_t> = -B^2 / 4` exactly, at every Sp: `U = -(gamma - 1) B^2 / 4`
//! and the velocity per cycle is `-(gamma - 1) pi B^2 / (2 Sp^4)`.
//!
//! # Numerics
//!
//! The four roots of `q^4 = -i Sp^4` are `q_j = Sp e^{i theta_j}`,
//! `theta_j` in `{-pi/8, 3pi/8, 7pi/8, -5pi/8}`; two grow along `s` and two
//! decay. For `Sp > 1` the solution is `H = sum_j c_j phi_j(s)` with the
//! rescaled basis `phi_j = e^{q_j s}` (`Re q_j < 0`) and
//! `phi_j = e^{q_j (s - 1)}` (`Re q_j > 0`), so every basis function is at
//! most 1 in modulus on `[0, 1]`; the boundary rows for the m-th derivative
//! are divided by `Sp^m`, and the 4x4 complex system is solved by nalgebra's
//! LU with partial pivoting. Integrals of products are closed form,
//! `int_0^1 phi_j conj(phi_k) ds = int_0^1 e^{alpha + a s} ds`, evaluated as
//! the larger endpoint value of the integrand times `expm1(-|a|..) / a`
//! (`e^{alpha} expm1(a) / a` if `Re a <= 0`, else
//! `e^{alpha + a} expm1(-a) / (-a)`), with the endpoint exponents formed
//! directly: a growing and a decaying factor are never evaluated separately,
//! so no huge-times-tiny product appears (tested to `Sp = 10^6`).
//!
//! For small Sp the four exponentials are nearly degenerate (the coefficients
//! stay moderate but the sums cancel, losing about `Sp^-3` in relative
//! accuracy), so for `Sp <= 1` the solution is represented by its Taylor
//! series about `s = 0`, `H(s) = sum_k a_k s^k / k!` with
//! `a_{k+4} = -i Sp^4 a_k`: the four unknowns are `H(0), H'(0), H''(0),
//! H'''(0)`, and the integrals are the exact double series
//! `sum_{k,l} a_{k+m} conj(a_{l+n}) / (k! l! (k + l + 1))`, truncated below
//! rounding. The two representations agree to about `1e-13` near `Sp = 1`,
//! and both agree with a 900-digit evaluation to better than `1e-13`
//! relative at Sp from `1e-3` to `1000` (checked during development). One
//! evaluation costs a few microseconds.
//!
//! Accepted `Sp` is `[1e-12, 1e6]` (beyond it `omega^2` or `U^2` leave the
//! range of `f64`).

use nalgebra::{Complex, Matrix4, Vector4};
use std::f64::consts::{FRAC_PI_8, PI, SQRT_2};

type C64 = Complex<f64>;

/// Up to this Sp the Taylor-series representation is used (|lambda| <= 1).
const SERIES_MAX_SP: f64 = 1.0;
/// Number of Taylor terms used in the series integrals (|lambda| <= 1 there,
/// so the neglected terms are below 1 / 26! ~ 2.5e-27 of the leading ones).
const SERIES_TERMS: usize = 26;
/// Accepted range of the sperm number.
const SP_MIN: f64 = 1e-12;
const SP_MAX: f64 = 1e6;

/// Which end condition drives the filament at s = 0.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveKind {
    /// Prescribed transverse displacement `y(0, t) = h0 sin(omega t)`, no torque.
    Heave,
    /// Applied couple `T(t) = B sin(omega t)`, no force.
    Torque,
}

/// Errors of the linear theory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TheoryError {
    /// An input is out of its domain.
    #[error("{field}: {}", self.message())]
    Invalid {
        field: &'static str,
        rule: &'static str,
        value: f64,
    },
    /// The 4x4 boundary system could not be solved.
    #[error("linear theory boundary system is singular at Sp = {sp}")]
    Singular { sp: f64 },
}

impl TheoryError {
    /// The rule broken, without the field's name (an API error carries it
    /// apart).
    pub fn message(&self) -> String {
        match self {
            TheoryError::Invalid { rule, value, .. } => format!("{rule}; got {value}"),
            TheoryError::Singular { .. } => self.to_string(),
        }
    }
}

fn validate_sp(sp: f64) -> Result<(), TheoryError> {
    if sp.is_finite() && (SP_MIN..=SP_MAX).contains(&sp) {
        Ok(())
    } else {
        Err(TheoryError::Invalid {
            field: "sp",
            rule: "must be within [1e-12, 1e6] for the linear theory",
            value: sp,
        })
    }
}

fn validate_positive(field: &'static str, value: f64) -> Result<(), TheoryError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(TheoryError::Invalid {
            field,
            rule: "must be finite and > 0",
            value,
        })
    }
}

/// `expm1(z) / z` for complex `z` with `Re z <= 0`, accurate also for small `|z|`.
fn expm1_over(z: C64) -> C64 {
    if z.norm() < 1e-5 {
        // Taylor series; the next term is below 1e-25.
        return C64::new(1.0, 0.0) + z * (0.5 + z * (1.0 / 6.0 + z / 24.0));
    }
    let (x, y) = (z.re, z.im);
    let half = (0.5 * y).sin();
    let em1 = C64::new(x.exp_m1() * y.cos() - 2.0 * half * half, x.exp() * y.sin());
    em1 / z
}

/// `int_0^1 exp(e0 + (e1 - e0) s) ds`, given the exponents at both ends.
///
/// Written as the larger endpoint value times `expm1(-|..|) / ..`, which never
/// forms a large and a small exponential separately.
fn int_exp(e0: C64, e1: C64, a: C64) -> C64 {
    if a.re <= 0.0 {
        e0.exp() * expm1_over(a)
    } else {
        e1.exp() * expm1_over(-a)
    }
}

/// Normalised roots `p_j = q_j / Sp` of `p^4 = -i`.
fn unit_roots() -> [C64; 4] {
    [
        -FRAC_PI_8,
        3.0 * FRAC_PI_8,
        7.0 * FRAC_PI_8,
        -5.0 * FRAC_PI_8,
    ]
    .map(|theta| C64::from_polar(1.0, theta))
}

/// The representation of H(s).
#[derive(Debug, Clone)]
enum Repr {
    /// `H = sum_j c_j exp(q_j (s - shift_j))`, `shift_j = 1` for growing modes.
    Exponential {
        /// Coefficients in the rescaled basis.
        c: [C64; 4],
        /// Whether mode j grows along s (`Re q_j > 0`, shifted basis).
        growing: [bool; 4],
    },
    /// `H = sum_k a_k s^k / k!`, `a_{k+4} = lambda a_k`, `lambda = -i Sp^4`.
    Series {
        /// `H(0), H'(0), H''(0), H'''(0)`.
        a: [C64; 4],
        lambda: C64,
    },
}

/// The periodic small-amplitude solution H(s).
#[derive(Debug, Clone)]
pub struct LinearShape {
    kind: DriveKind,
    sp: f64,
    amplitude: f64,
    /// Roots `q_j` of `q^4 = -i Sp^4`.
    roots: [C64; 4],
    repr: Repr,
}

/// The four coefficients that meet the four boundary conditions
/// `(m, s, value)`, each giving one row of the system through `row`
/// (its entries and right-hand side); a singular or overflowing system is
/// [`TheoryError::Singular`].
fn solve_coefficients(
    conditions: [(usize, f64, C64); 4],
    sp: f64,
    row: impl Fn(usize, f64, C64) -> ([C64; 4], C64),
) -> Result<[C64; 4], TheoryError> {
    let mut mat = Matrix4::<C64>::zeros();
    let mut rhs = Vector4::<C64>::zeros();
    for (i, (m, s, value)) in conditions.into_iter().enumerate() {
        let (entries, b) = row(m, s, value);
        for (j, z) in entries.into_iter().enumerate() {
            mat[(i, j)] = z;
        }
        rhs[i] = b;
    }
    let sol = mat.lu().solve(&rhs).ok_or(TheoryError::Singular { sp })?;
    let c = [sol[0], sol[1], sol[2], sol[3]];
    if c.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(TheoryError::Singular { sp });
    }
    Ok(c)
}

/// Coefficients of `H^(m)(s)` on `(a_0, a_1, a_2, a_3)` in the series
/// representation: `H^(m)(s) = sum_k a_{k+m} s^k / k!` with
/// `a_{4n + r} = lambda^n a_r`. Requires `|lambda| <= 1` for the stopping rule
/// (every `|a_j|, j >= m` is then bounded by the largest of them among the
/// first four), which holds for `Sp <= 1`.
fn series_row(lambda: C64, m: usize, s: f64) -> [C64; 4] {
    let mut row = [C64::new(0.0, 0.0); 4];
    // lambda^((k + m) / 4), updated as k grows.
    let mut lam_pow = lambda.powu((m / 4) as u32);
    let mut weight = 1.0; // s^k / k!
    let mut k = 0usize;
    loop {
        let j = k + m;
        row[j % 4] += lam_pow * weight;
        k += 1;
        if (k + m).is_multiple_of(4) {
            lam_pow *= lambda;
        }
        weight *= s / k as f64;
        // The tail after this point is bounded by |weight| / (1 - |s| / (k + 1)).
        if (weight.abs() < 1e-18 && (k + 1) as f64 > 2.0 * s.abs()) || k > 2000 {
            break;
        }
    }
    row
}

impl LinearShape {
    /// Solve the boundary-value problem for the given drive.
    ///
    /// `sp` must be finite in `[1e-12, 1e6]`, `amplitude` (h0 / L or B L / k)
    /// finite and > 0.
    pub fn new(kind: DriveKind, sp: f64, amplitude: f64) -> Result<Self, TheoryError> {
        validate_sp(sp)?;
        validate_positive("amplitude", amplitude)?;
        if sp <= SERIES_MAX_SP {
            Self::new_series(kind, sp, amplitude)
        } else {
            Self::new_exponential(kind, sp, amplitude)
        }
    }

    /// Boundary conditions as (derivative order, end s, right-hand side).
    fn conditions(kind: DriveKind, amplitude: f64) -> [(usize, f64, C64); 4] {
        let zero = C64::new(0.0, 0.0);
        match kind {
            DriveKind::Heave => [
                (0, 0.0, C64::new(0.0, -amplitude)),
                (2, 0.0, zero),
                (2, 1.0, zero),
                (3, 1.0, zero),
            ],
            DriveKind::Torque => [
                (2, 0.0, C64::new(0.0, amplitude)),
                (3, 0.0, zero),
                (2, 1.0, zero),
                (3, 1.0, zero),
            ],
        }
    }

    fn with_repr(kind: DriveKind, sp: f64, amplitude: f64, repr: Repr) -> Self {
        Self {
            kind,
            sp,
            amplitude,
            roots: unit_roots().map(|p| p * sp),
            repr,
        }
    }

    fn new_exponential(kind: DriveKind, sp: f64, amplitude: f64) -> Result<Self, TheoryError> {
        let p = unit_roots();
        let growing = p.map(|pj| pj.re > 0.0);
        // Row divided by Sp^m: entries p_j^m phi_j(s).
        let c = solve_coefficients(Self::conditions(kind, amplitude), sp, |m, s, value| {
            let entry = |j: usize| {
                let shift = if growing[j] { 1.0 } else { 0.0 };
                p[j].powu(m as u32) * (p[j] * (sp * (s - shift))).exp()
            };
            (std::array::from_fn(entry), value / sp.powi(m as i32))
        })?;
        let repr = Repr::Exponential { c, growing };
        Ok(Self::with_repr(kind, sp, amplitude, repr))
    }

    fn new_series(kind: DriveKind, sp: f64, amplitude: f64) -> Result<Self, TheoryError> {
        let lambda = C64::new(0.0, -sp.powi(4));
        let a = solve_coefficients(Self::conditions(kind, amplitude), sp, |m, s, value| {
            (series_row(lambda, m, s), value)
        })?;
        Ok(Self::with_repr(
            kind,
            sp,
            amplitude,
            Repr::Series { a, lambda },
        ))
    }

    /// The drive.
    pub fn kind(&self) -> DriveKind {
        self.kind
    }

    /// The sperm number.
    pub fn sp(&self) -> f64 {
        self.sp
    }

    /// The drive amplitude (h0 / L or B L / k).
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// The four roots `q_j` of `q^4 = -i Sp^4`.
    pub fn roots(&self) -> [Complex<f64>; 4] {
        self.roots
    }

    /// omega = Sp^4.
    pub fn omega(&self) -> f64 {
        self.sp.powi(4)
    }

    /// H(s), H'(s), H''(s), H'''(s) for the m-th derivative, m in 0..=3.
    ///
    /// Higher m are also valid (`H'''' = -i Sp^4 H`). Meant for `s` in `[0, 1]`.
    pub fn derivative(&self, s: f64, m: usize) -> Complex<f64> {
        match &self.repr {
            Repr::Exponential { c, growing } => {
                let mut sum = C64::new(0.0, 0.0);
                for j in 0..4 {
                    let shift = if growing[j] { 1.0 } else { 0.0 };
                    let q = self.roots[j];
                    sum += c[j] * q.powu(m as u32) * (q * (s - shift)).exp();
                }
                sum
            }
            Repr::Series { a, lambda } => {
                let row = series_row(*lambda, m, s);
                row.iter().zip(a.iter()).map(|(r, x)| r * x).sum()
            }
        }
    }

    /// Real displacement h(s, t) = Re[H(s) e^{i omega t}].
    pub fn displacement(&self, s: f64, t: f64) -> f64 {
        let phase = C64::from_polar(1.0, self.omega() * t);
        (self.derivative(s, 0) * phase).re
    }

    /// Amplitude of the tangent angle at the driven end, `|H'(0)|` (radians).
    pub fn angle_amplitude(&self) -> f64 {
        self.derivative(0.0, 1).norm()
    }

    /// Closed-form `int_0^1 H^(m)(s) conj(H^(n)(s)) ds`.
    pub fn integral(&self, m: usize, n: usize) -> Complex<f64> {
        match &self.repr {
            Repr::Exponential { c, growing } => {
                let q = self.roots;
                // Exponents of phi_j at s = 0 and s = 1.
                let zero = C64::new(0.0, 0.0);
                let e0: [C64; 4] = std::array::from_fn(|j| if growing[j] { -q[j] } else { zero });
                let e1: [C64; 4] = std::array::from_fn(|j| if growing[j] { zero } else { q[j] });
                let mut sum = C64::new(0.0, 0.0);
                for j in 0..4 {
                    let u = c[j] * q[j].powu(m as u32);
                    for k in 0..4 {
                        let v = (c[k] * q[k].powu(n as u32)).conj();
                        let g = int_exp(
                            e0[j] + e0[k].conj(),
                            e1[j] + e1[k].conj(),
                            q[j] + q[k].conj(),
                        );
                        sum += u * v * g;
                    }
                }
                sum
            }
            Repr::Series { a, lambda } => {
                // b_k = a_{k+m} / k!, d_l = a_{l+n} / l!.
                let coeffs = |shift: usize| -> [C64; SERIES_TERMS] {
                    let mut out = [C64::new(0.0, 0.0); SERIES_TERMS];
                    let mut fact = 1.0;
                    for (k, slot) in out.iter_mut().enumerate() {
                        if k > 0 {
                            fact *= k as f64;
                        }
                        let j = k + shift;
                        *slot = lambda.powu((j / 4) as u32) * a[j % 4] / fact;
                    }
                    out
                };
                let b = coeffs(m);
                let d = coeffs(n);
                let mut sum = C64::new(0.0, 0.0);
                // Smallest terms first.
                for k in (0..SERIES_TERMS).rev() {
                    for l in (0..SERIES_TERMS).rev() {
                        sum += b[k] * d[l].conj() / (k + l + 1) as f64;
                    }
                }
                sum
            }
        }
    }

    /// Mean drive power: heave `<k h'''(0) h_t(0)>`, torque `<-k h''(0) psi_t(0)>`.
    pub fn power(&self) -> f64 {
        let w = self.omega();
        match self.kind {
            DriveKind::Heave => {
                0.5 * w * (self.derivative(0.0, 3) * self.derivative(0.0, 0).conj()).im
            }
            DriveKind::Torque => {
                -0.5 * w * (self.derivative(0.0, 2) * self.derivative(0.0, 1).conj()).im
            }
        }
    }

    /// Mean viscous dissipation `xi_perp int <h_t^2> ds`.
    pub fn dissipation(&self) -> f64 {
        let w = self.omega();
        0.5 * w * w * self.integral(0, 0).re
    }

    /// `int_0^1 <h' h_t> ds = (omega / 2) Im int H' conj(H) ds`.
    pub fn mean_slope_rate(&self) -> f64 {
        0.5 * self.omega() * self.integral(1, 0).im
    }
}

/// Output of [`linear_theory`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TheoryResult {
    pub drive: DriveKind,
    pub sp: f64,
    pub drag_ratio: f64,
    /// Drive amplitude: h0/L (heave) or B L / k (torque).
    pub amplitude: f64,
    /// Mean swimming velocity along x, filament lengths per cycle.
    pub velocity: f64,
    /// Mean drive power (units k = L = xi_perp = 1).
    pub power: f64,
    /// Mean viscous dissipation; equals power.
    pub dissipation: f64,
    /// `xi_par L U^2 / <P>`, U the mean velocity in absolute units.
    pub efficiency: f64,
    /// Wiggins-Goldstein scaling function Y(Sp) (heave only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// Tangent-angle amplitude at s = 0, degrees (torque only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_amplitude_deg: Option<f64>,
}

/// Linear theory for a drive with given amplitude.
///
/// `sp` finite in `[1e-12, 1e6]`; `amplitude` and `drag_ratio` finite and > 0.
pub fn linear_theory(
    kind: DriveKind,
    sp: f64,
    amplitude: f64,
    drag_ratio: f64,
) -> Result<TheoryResult, TheoryError> {
    validate_sp(sp)?;
    validate_positive("amplitude", amplitude)?;
    validate_positive("drag_ratio", drag_ratio)?;
    let shape = LinearShape::new(kind, sp, amplitude)?;
    let omega = shape.omega();
    let im_i10 = shape.integral(1, 0).im;
    // U = (gamma - 1) (omega / 2) Im I10; per cycle U 2 pi / omega.
    let u_abs = (drag_ratio - 1.0) * 0.5 * omega * im_i10;
    let velocity = (drag_ratio - 1.0) * PI * im_i10;
    let power = shape.power();
    let dissipation = shape.dissipation();
    let efficiency = if u_abs == 0.0 {
        0.0
    } else {
        u_abs * u_abs / (drag_ratio * power)
    };
    let (y, angle_amplitude_deg) = match kind {
        DriveKind::Heave => (Some(-2.0 * SQRT_2 * im_i10 / (amplitude * amplitude)), None),
        DriveKind::Torque => (None, Some(shape.angle_amplitude().to_degrees())),
    };
    let finite = [velocity, power, dissipation, efficiency]
        .iter()
        .chain(y.iter())
        .chain(angle_amplitude_deg.iter())
        .all(|v| v.is_finite());
    if !finite {
        return Err(TheoryError::Invalid {
            field: "amplitude",
            rule: "must give finite results (too large or too small to compute)",
            value: amplitude,
        });
    }
    Ok(TheoryResult {
        drive: kind,
        sp,
        drag_ratio,
        amplitude,
        velocity,
        power,
        dissipation,
        efficiency,
        y,
        angle_amplitude_deg,
    })
}

/// Torque amplitude B that gives a tangent-angle amplitude of max_angle_deg at s = 0 (linear theory). Validate 0 < deg < 180.
pub fn torque_for_angle(sp: f64, max_angle_deg: f64) -> Result<f64, TheoryError> {
    validate_sp(sp)?;
    if !(max_angle_deg.is_finite() && max_angle_deg > 0.0 && max_angle_deg < 180.0) {
        return Err(TheoryError::Invalid {
            field: "max_angle_deg",
            rule: "must be finite, > 0 and < 180",
            value: max_angle_deg,
        });
    }
    let unit = LinearShape::new(DriveKind::Torque, sp, 1.0)?.angle_amplitude();
    let b = max_angle_deg.to_radians() / unit;
    if unit > 0.0 && b.is_finite() {
        Ok(b)
    } else {
        Err(TheoryError::Singular { sp })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [DriveKind; 2] = [DriveKind::Heave, DriveKind::Torque];

    /// Calls `f` for both drives at each Sp.
    fn each_scene(sps: &[f64], mut f: impl FnMut(DriveKind, f64)) {
        for kind in KINDS {
            for &sp in sps {
                f(kind, sp);
            }
        }
    }

    /// Calls `f` with the linear shape of amplitude `amp` for both drives
    /// at each Sp.
    fn each_shape(sps: &[f64], amp: f64, mut f: impl FnMut(DriveKind, f64, &LinearShape)) {
        each_scene(sps, |kind, sp| f(kind, sp, &shape(kind, sp, amp)));
    }

    /// Sp over the decades the tests of the shape cover.
    const DECADES: [f64; 8] = [1e-3, 0.05, 0.5, 1.0, 4.0, 20.0, 100.0, 1000.0];

    /// The largest relative error a test met under its bound, printed at
    /// the end so that a run shows the margin.
    struct Worst(f64);

    impl Worst {
        /// Asserts `err < bound`, the panic naming the case.
        fn check(&mut self, err: f64, bound: f64, case: impl FnOnce() -> String) {
            self.0 = self.0.max(err);
            assert!(err < bound, "{} (rel err {err:e})", case());
        }

        fn print(&self, what: &str) {
            println!("{what}: worst relative error {:.2e}", self.0);
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }

    fn shape(kind: DriveKind, sp: f64, amp: f64) -> LinearShape {
        match LinearShape::new(kind, sp, amp) {
            Ok(s) => s,
            Err(e) => panic!("LinearShape::new({kind:?}, {sp}, {amp}) failed: {e}"),
        }
    }

    fn theory(kind: DriveKind, sp: f64, amp: f64, gamma: f64) -> TheoryResult {
        match linear_theory(kind, sp, amp, gamma) {
            Ok(r) => r,
            Err(e) => panic!("linear_theory({kind:?}, {sp}, {amp}, {gamma}) failed: {e}"),
        }
    }

    /// Scale of the m-th derivative: max over s of |H^(m)(s)|, sampled on a
    /// uniform grid and in the boundary layer of width 1 / Sp at s = 0.
    fn scale(h: &LinearShape, m: usize) -> f64 {
        let sp = h.sp();
        (0..=200)
            .map(|i| f64::from(i) / 200.0)
            .chain((0..=100).map(|i| (f64::from(i) * 0.05 / sp).min(1.0)))
            .map(|s| h.derivative(s, m).norm())
            .fold(0.0, f64::max)
    }

    #[test]
    fn boundary_conditions_hold() {
        let mut worst = Worst(0.0);
        let amp = 0.3;
        each_shape(&DECADES, amp, |kind, sp, h| {
            for (m, s, want) in LinearShape::conditions(kind, amp) {
                let got = h.derivative(s, m);
                let err = (got - want).norm() / scale(h, m);
                worst.check(err, 1e-10, || {
                    format!("{kind:?} Sp={sp}: H^({m})({s}) = {got}, expected {want}")
                });
            }
        });
        worst.print("boundary conditions");
    }

    #[test]
    fn ode_holds_by_finite_differences() {
        // 4th-order central differences of H^(m) against H^(m+1), and of
        // H''' against H'''' = -i Sp^4 H; all relative to the scale of H^(m+1).
        // The truncation error is about (Sp d)^4 / 30 <= 3e-10.
        let mut worst = Worst(0.0);
        each_shape(&DECADES, 1.0, |kind, sp, h| {
            // Step well inside the boundary layer (width 1 / Sp); at small
            // Sp the derivatives are small compared with the functions, so
            // a longer step keeps the rounding error of the difference down.
            let d = (0.01 / sp).min(0.1);
            let lambda = C64::new(0.0, -sp.powi(4));
            let pts = [0.5 / sp, 2.0 / sp, 5.0 / sp, 0.3, 0.7]
                .map(|s: f64| s.clamp(2.0 * d, 1.0 - 2.0 * d));
            for s in pts {
                for m in 0..=3 {
                    let f = |x: f64| h.derivative(x, m);
                    let fd = (f(s - 2.0 * d) - f(s + 2.0 * d) + (f(s + d) - f(s - d)) * 8.0)
                        / (12.0 * d);
                    let exact = if m == 3 {
                        lambda * h.derivative(s, 0)
                    } else {
                        h.derivative(s, m + 1)
                    };
                    let err = (fd - exact).norm() / scale(h, m + 1);
                    worst.check(err, 2e-8, || {
                        format!(
                            "{kind:?} Sp={sp} s={s}: d/ds H^({m}) = {fd} by FD, expected {exact}"
                        )
                    });
                }
            }
        });
        worst.print("ODE by finite differences");
    }

    #[test]
    fn power_equals_dissipation() {
        let mut worst = Worst(0.0);
        each_scene(
            &[
                1e-12, 0.05, 0.5, 0.99, 1.0, 2.0, 4.0, 10.0, 50.0, 300.0, 1e4, 1e6,
            ],
            |kind, sp| {
                let r = theory(kind, sp, 0.01, 1.5);
                let e = rel(r.power, r.dissipation);
                worst.check(e, 1e-9, || {
                    format!(
                        "{kind:?} Sp={sp}: power {} vs dissipation {}",
                        r.power, r.dissipation
                    )
                });
                assert!(
                    r.power > 0.0,
                    "{kind:?} Sp={sp}: power {} should be > 0",
                    r.power
                );
            },
        );
        worst.print("power vs dissipation");
    }

    #[test]
    fn heave_velocity_peaks_near_sp_4() {
        let (mut best_sp, mut best_v) = (0.0, 0.0);
        let mut sp = 1.0;
        while sp <= 20.0 + 1e-9 {
            let v = theory(DriveKind::Heave, sp, 0.01, 1.5).velocity;
            if v.abs() > best_v {
                best_v = v.abs();
                best_sp = sp;
            }
            sp += 0.01;
        }
        println!("heave |velocity per cycle| maximal at Sp = {best_sp:.2}, |v| = {best_v:.6e}");
        assert!(
            (3.0..=5.5).contains(&best_sp),
            "argmax of |v(Sp)| at Sp = {best_sp}, expected in [3, 5.5]"
        );
    }

    #[test]
    fn scaling_function_limits() {
        let y = |sp: f64| {
            theory(DriveKind::Heave, sp, 0.01, 1.5)
                .y
                .unwrap_or(f64::NAN)
        };
        let y1000 = y(1000.0);
        assert!(
            (y1000 - 1.0).abs() < 1e-3,
            "Y(1000) = {y1000}, expected 1 within 1e-3"
        );
        let y_big = y(1e6);
        assert!(
            (y_big - 1.0).abs() < 1e-5,
            "Y(1e6) = {y_big}, expected 1 within 1e-5"
        );
        let slope = (y(0.1) / y(0.05)).ln() / 2f64.ln();
        assert!(
            (slope - 4.0).abs() < 0.01,
            "log-log slope of Y at small Sp = {slope}, expected 4"
        );
        let slope = (y(2e-12) / y(1e-12)).ln() / 2f64.ln();
        assert!(
            (slope - 4.0).abs() < 1e-6,
            "log-log slope of Y near Sp = 1e-12 = {slope}, expected 4"
        );
        // Independent of gamma.
        let y2 = theory(DriveKind::Heave, 3.0, 0.01, 3.0)
            .y
            .unwrap_or(f64::NAN);
        assert!(
            rel(y2, y(3.0)) < 1e-14,
            "Y depends on gamma: {y2} vs {}",
            y(3.0)
        );
        assert!(y(3.0) > 0.0, "Y(3) = {} should be positive", y(3.0));
    }

    #[test]
    fn drag_ratio_controls_sign() {
        each_scene(&[0.5, 4.0, 30.0], |kind, sp| {
            let v1 = theory(kind, sp, 0.1, 1.0).velocity;
            assert!(
                v1.abs() < 1e-15,
                "{kind:?} Sp={sp}: gamma=1 velocity {v1}, expected 0"
            );
            let vp = theory(kind, sp, 0.1, 1.5).velocity;
            let vm = theory(kind, sp, 0.1, 1.0 / 1.5).velocity;
            let want = (1.5 - 1.0) / (1.0 / 1.5 - 1.0);
            assert!(
                vp * vm < 0.0 && rel(vp / vm, want) < 1e-12,
                "{kind:?} Sp={sp}: v(1.5)/v(1/1.5) = {}, expected {want}",
                vp / vm
            );
            assert!(
                vp < 0.0,
                "{kind:?} Sp={sp}: v(gamma=1.5) = {vp}, expected < 0"
            );
        });
    }

    #[test]
    fn quadratic_in_amplitude() {
        each_scene(&[0.7, 4.0, 40.0], |kind, sp| {
            let a = theory(kind, sp, 0.01, 1.5);
            let b = theory(kind, sp, 0.03, 1.5);
            for (name, x, y) in [
                ("velocity", a.velocity, b.velocity),
                ("power", a.power, b.power),
                ("dissipation", a.dissipation, b.dissipation),
            ] {
                assert!(
                    rel(y / x, 9.0) < 1e-12,
                    "{kind:?} Sp={sp}: {name} ratio at 3x amplitude = {}, expected 9",
                    y / x
                );
            }
            let e = rel(b.efficiency / a.efficiency, 9.0);
            assert!(
                e < 1e-12,
                "{kind:?} Sp={sp}: efficiency ratio {}, expected 9",
                b.efficiency / a.efficiency
            );
        });
    }

    #[test]
    fn torque_for_angle_round_trips() {
        for sp in [1e-3, 0.5, 1.0, 4.0, 20.0, 1000.0] {
            for deg in [1.0, 60.0, 120.0] {
                let b = match torque_for_angle(sp, deg) {
                    Ok(b) => b,
                    Err(e) => panic!("torque_for_angle({sp}, {deg}) failed: {e}"),
                };
                let got = theory(DriveKind::Torque, sp, b, 1.5)
                    .angle_amplitude_deg
                    .unwrap_or(f64::NAN);
                assert!(
                    rel(got, deg) < 1e-12,
                    "Sp={sp}: angle at B={b} is {got} deg, expected {deg}"
                );
            }
        }
    }

    #[test]
    fn invalid_inputs_are_named() {
        let field_of = |r: Result<TheoryResult, TheoryError>| match r {
            Err(TheoryError::Invalid { field, .. }) => field,
            other => panic!("expected Invalid, got {other:?}"),
        };
        let cases: [(&str, Result<TheoryResult, TheoryError>); 12] = [
            ("sp", linear_theory(DriveKind::Heave, 0.0, 0.01, 1.5)),
            ("sp", linear_theory(DriveKind::Heave, 1e-13, 0.01, 1.5)),
            ("sp", linear_theory(DriveKind::Heave, 2e6, 0.01, 1.5)),
            (
                "amplitude",
                linear_theory(DriveKind::Heave, 4.0, 1e300, 1.5),
            ),
            ("sp", linear_theory(DriveKind::Heave, f64::NAN, 0.01, 1.5)),
            ("sp", linear_theory(DriveKind::Torque, -1.0, 0.01, 1.5)),
            (
                "sp",
                linear_theory(DriveKind::Heave, f64::INFINITY, 0.01, 1.5),
            ),
            (
                "amplitude",
                linear_theory(DriveKind::Heave, 4.0, -0.01, 1.5),
            ),
            ("amplitude", linear_theory(DriveKind::Torque, 4.0, 0.0, 1.5)),
            (
                "amplitude",
                linear_theory(DriveKind::Heave, 4.0, f64::NAN, 1.5),
            ),
            (
                "drag_ratio",
                linear_theory(DriveKind::Heave, 4.0, 0.01, 0.0),
            ),
            (
                "drag_ratio",
                linear_theory(DriveKind::Heave, 4.0, 0.01, f64::INFINITY),
            ),
        ];
        for (want, r) in cases {
            let got = field_of(r);
            assert_eq!(
                got, want,
                "invalid input named field {got:?}, expected {want:?}"
            );
        }
        for deg in [0.0, -5.0, 180.0, f64::NAN] {
            match torque_for_angle(4.0, deg) {
                Err(TheoryError::Invalid { field, .. }) => {
                    assert_eq!(
                        field, "max_angle_deg",
                        "torque_for_angle(4, {deg}) named {field}"
                    )
                }
                other => panic!("torque_for_angle(4, {deg}): expected Invalid, got {other:?}"),
            }
        }
        match torque_for_angle(0.0, 60.0) {
            Err(TheoryError::Invalid { field, .. }) => assert_eq!(field, "sp", "named {field}"),
            other => panic!("torque_for_angle(0, 60): expected Invalid, got {other:?}"),
        }
        match LinearShape::new(DriveKind::Heave, 4.0, -1.0) {
            Err(TheoryError::Invalid { field, .. }) => {
                assert_eq!(field, "amplitude", "named {field}")
            }
            other => panic!("LinearShape::new amplitude -1: expected Invalid, got {other:?}"),
        }
        let msg = format!(
            "{}",
            TheoryError::Invalid {
                field: "sp",
                rule: "must be > 0",
                value: 0.0
            }
        );
        assert_eq!(msg, "sp: must be > 0; got 0", "message was {msg:?}");
    }

    /// Composite Simpson on [0, 1] with n (even) intervals, of f complex.
    fn simpson(f: impl Fn(f64) -> C64, n: usize) -> C64 {
        let h = 1.0 / n as f64;
        let mut sum = f(0.0) + f(1.0);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            sum += f(i as f64 * h) * w;
        }
        sum * (h / 3.0)
    }

    #[test]
    fn closed_form_integrals_match_simpson() {
        let mut worst = Worst(0.0);
        each_shape(&[4.0, 0.5], 1.0, |kind, sp, h| {
            for (m, n) in [(0, 0), (1, 0), (1, 1), (2, 2), (3, 0), (2, 1)] {
                let exact = h.integral(m, n);
                let brute = simpson(|s| h.derivative(s, m) * h.derivative(s, n).conj(), 20000);
                let err = (exact - brute).norm() / brute.norm();
                worst.check(err, 1e-8, || format!("{kind:?} Sp={sp}: int H^({m}) conj H^({n}) = {exact} closed form vs {brute} Simpson"));
            }
        });
        worst.print("closed form vs Simpson (20000 intervals)");
    }

    #[test]
    fn real_part_identity() {
        // Re int H' conj(H) ds = (|H(1)|^2 - |H(0)|^2) / 2.
        each_shape(&[0.3, 1.0, 4.0, 100.0, 1e4], 1.0, |kind, sp, h| {
            let want = 0.5 * (h.derivative(1.0, 0).norm_sqr() - h.derivative(0.0, 0).norm_sqr());
            let got = h.integral(1, 0).re;
            let sc = h.integral(0, 0).re * sp.max(1.0);
            assert!(
                (got - want).abs() < 1e-12 * sc,
                "{kind:?} Sp={sp}: Re int H' conj H = {got}, expected {want}"
            );
        });
    }

    #[test]
    fn velocity_matches_boundary_identity() {
        // With h_t = -h'''' and the free end, int_0^1 h' h_t ds =
        // h'(0) h'''(0) - h''(0)^2 / 2 at every instant. Averaged: heave
        // (h''(0) = 0) gives Re(H'(0) conj H'''(0)) / 2; torque
        // (h'''(0) = 0, |H''(0)| = B) gives exactly -B^2 / 4 at every Sp.
        let mut worst = Worst(0.0);
        let amp = 0.2;
        let sps = [
            1e-4, 0.01, 0.3, 0.7, 1.0, 1.5, 3.0, 4.0, 10.0, 77.0, 1e3, 1e5,
        ];
        each_shape(&sps, amp, |kind, sp, h| {
            let from_integral = h.mean_slope_rate();
            let from_ends = match kind {
                DriveKind::Heave => 0.5 * (h.derivative(0.0, 1) * h.derivative(0.0, 3).conj()).re,
                DriveKind::Torque => -0.25 * amp * amp,
            };
            let e = rel(from_integral, from_ends);
            worst.check(e, 1e-10, || format!("{kind:?} Sp={sp}: int <h' h_t> = {from_integral} from the closed-form integral, {from_ends} from the end values"));
        });
        worst.print("velocity integral vs end-value identity");
    }

    #[test]
    fn series_and_exponential_agree() {
        each_scene(&[0.8, 0.9, 1.0, 1.2, 1.5], |kind, sp| {
            let a = match LinearShape::new_series(kind, sp, 1.0) {
                Ok(x) => x,
                Err(e) => panic!("series {kind:?} {sp}: {e}"),
            };
            let b = match LinearShape::new_exponential(kind, sp, 1.0) {
                Ok(x) => x,
                Err(e) => panic!("exponential {kind:?} {sp}: {e}"),
            };
            for s in [0.0, 0.25, 0.6, 1.0] {
                for m in 0..=3 {
                    let (x, y) = (a.derivative(s, m), b.derivative(s, m));
                    let err = (x - y).norm() / scale(&a, m);
                    assert!(
                    err < 1e-12,
                    "{kind:?} Sp={sp} H^({m})({s}): series {x} vs exponential {y} (rel {err:e})"
                );
                }
            }
            for (m, n) in [(0, 0), (1, 0)] {
                let (x, y) = (a.integral(m, n), b.integral(m, n));
                assert!(
                    (x - y).norm() < 1e-12 * x.norm(),
                    "{kind:?} Sp={sp} I{m}{n}: series {x} vs exponential {y}"
                );
            }
            let (x, y) = (a.integral(1, 0).im, b.integral(1, 0).im);
            assert!(
                rel(y, x) < 1e-10,
                "{kind:?} Sp={sp} Im I10: series {x} vs exponential {y}"
            );
        });
    }

    #[test]
    fn displacement_matches_drive() {
        // Heave: h(0, t) = h0 sin(omega t).
        let h = shape(DriveKind::Heave, 3.0, 0.02);
        let w = h.omega();
        for t in [0.0, 0.1, 0.37, 1.0] {
            let got = h.displacement(0.0, t);
            let want = 0.02 * (w * t).sin();
            assert!(
                (got - want).abs() < 1e-14,
                "h(0,{t}) = {got}, expected {want}"
            );
        }
        // Torque: the couple T = -k h''(0, t) = B sin(omega t).
        let h = shape(DriveKind::Torque, 3.0, 0.5);
        for t in [0.0, 0.1, 0.37] {
            let hpp = (h.derivative(0.0, 2) * C64::from_polar(1.0, w * t)).re;
            let want = -0.5 * (w * t).sin();
            assert!(
                (hpp - want).abs() < 1e-12,
                "h''(0,{t}) = {hpp}, expected {want}"
            );
        }
    }

    #[test]
    fn print_table() {
        println!("heave, h0 = 0.01, gamma = 1.5");
        println!(
            "{:>6} {:>14} {:>14} {:>14}",
            "Sp", "Y", "v (L/cycle)", "efficiency"
        );
        let sps = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0];
        for sp in sps {
            let r = theory(DriveKind::Heave, sp, 0.01, 1.5);
            println!(
                "{:>6} {:>14.8} {:>14.6e} {:>14.6e}",
                sp,
                r.y.unwrap_or(f64::NAN),
                r.velocity,
                r.efficiency
            );
        }
        println!("torque, 60 degrees, gamma = 1.5");
        println!(
            "{:>6} {:>14} {:>14} {:>14}",
            "Sp", "B", "v (L/cycle)", "efficiency"
        );
        for sp in sps {
            let b = torque_for_angle(sp, 60.0).unwrap_or(f64::NAN);
            let r = theory(DriveKind::Torque, sp, b, 1.5);
            println!(
                "{:>6} {:>14.8} {:>14.6e} {:>14.6e}",
                sp, b, r.velocity, r.efficiency
            );
        }
    }
}
