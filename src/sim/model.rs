//! Scene parameters, units and validation.
//!
//! Units follow docs/model.md: filament length L = 1, bending
//! stiffness k = 1 and transverse drag per unit length xi_perp = 1, so the
//! angular frequency is omega = Sp^4 and the period T = 2 pi / Sp^4.
//!
//! A [`SpecInput`] is what a user writes (JSON, every field but `drive` and
//! `sp` optional, unknown fields rejected). [`Scene::from_input`] validates
//! it once and fills in the defaults; a [`Scene`] is valid by construction
//! and nothing downstream re-checks it. A scene serialises back to the spec
//! "as run", with every default written out.

use crate::sim::drag::{DragLaw, LocalDrag, Rpy};
use crate::sim::error::{check_positive, SpecError};
use crate::sim::observe::{unit_efficiency_velocity, STILL_VELOCITY};
use crate::sim::physical::{Physical, PhysicalInput};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Largest number of beads a scene may ask for.
pub const MAX_BEADS: usize = 2000;
/// Largest number of beads of an RPY scene: its step factorises a dense
/// matrix of order 3n.
pub const MAX_RPY_BEADS: usize = 1000;
/// Largest number of cycles a scene may ask for.
pub const MAX_CYCLES: usize = 100_000;
/// Largest number of waveform snapshots.
pub const MAX_SNAPSHOTS: usize = 1000;
/// Largest number of time-series samples per cycle.
pub const MAX_SAMPLES_PER_CYCLE: usize = 10_000;
/// Largest number of bead positions in one waveform (snapshots x beads).
pub const MAX_WAVEFORM_POINTS: usize = 200_000;
/// Largest number of time-series samples in one result.
pub const MAX_TOTAL_SAMPLES: usize = 1_000_000;

/// JSON that did not parse into the expected shape, with the dotted path
/// of the field at fault (empty at the top level) and why.
#[derive(Debug)]
pub struct JsonError {
    pub path: String,
    pub cause: JsonCause,
    pub error: serde_json::Error,
}

/// Why a body did not deserialise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JsonCause {
    /// Not JSON at all (or cut short).
    Syntax,
    /// A field the schema does not have (`deny_unknown_fields`).
    UnknownField,
    /// A field of the wrong type, a missing one or an unknown variant.
    Invalid,
}

/// What serde's derive wrote into the message of a data error. serde_json
/// exposes only the category (syntax, data, EOF, I/O); which data error it
/// was is known only to the derive, which writes it into the text through
/// `de::Error::unknown_field` ("unknown field `x`, expected ..."). This is
/// the one place that reads that text; everything after it matches on
/// [`JsonCause`] and the path.
struct DataError<'a> {
    /// The field an unknown- or missing-field error names.
    named: Option<&'a str>,
    unknown_field: bool,
    unknown_variant: bool,
}

impl<'a> DataError<'a> {
    fn read(text: &'a str) -> Self {
        let unknown_field = text.starts_with("unknown field");
        let named = text
            .split('`')
            .nth(1)
            .filter(|_| unknown_field || text.starts_with("missing field"));
        DataError {
            named,
            unknown_field,
            unknown_variant: text.starts_with("unknown variant"),
        }
    }
}

/// Parses one JSON object (a body, a spec file), naming the path of a
/// field that does not fit: a value of the wrong type, an unknown field or
/// variant, a missing field. A body that is not an object, or has anything
/// but whitespace after its first value, is refused.
pub fn parse_json<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, JsonError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: Object<T> = serde_path_to_error::deserialize(&mut de).map_err(json_error)?;
    // serde_json stops after the first value: `{...}{...}` would be read
    // as its first object.
    de.end().map_err(|error| JsonError {
        path: String::new(),
        cause: JsonCause::Syntax,
        error,
    })?;
    Ok(value.0)
}

fn json_error(e: serde_path_to_error::Error<serde_json::Error>) -> JsonError {
    let path = e.path().to_string();
    let error = e.into_inner();
    let text = error.to_string();
    let data = DataError::read(&text);
    let cause = match error.classify() {
        serde_json::error::Category::Data if data.unknown_field => JsonCause::UnknownField,
        serde_json::error::Category::Data => JsonCause::Invalid,
        _ => JsonCause::Syntax,
    };
    let join = |a: &str, b: &str| {
        if a.is_empty() || a == "." {
            b.to_string()
        } else {
            format!("{a}.{b}")
        }
    };
    // The path of an unknown or missing field stops at the object
    // that holds it; that of an unknown drive kind at `drive`.
    let path = match (data.named, data.unknown_variant) {
        (Some(f), _) if !path.ends_with(f) => join(&path, f),
        (_, true) if path.ends_with("drive") => join(&path, "kind"),
        _ if path == "." => String::new(),
        _ => path,
    };
    JsonError { path, cause, error }
}

/// The words a message uses for the Rust types serde names in "expected
/// ...": a user writes numbers, not `f64` or `usize`.
const TYPE_WORDS: [(&str, &str); 3] = [
    ("expected f64", "expected a number"),
    ("expected usize", "expected a whole number >= 0"),
    ("expected u64", "expected a whole number >= 0"),
];

impl JsonError {
    /// The message for a user: serde_json's, with the place (line and
    /// column) and no Rust type name.
    pub fn message(&self) -> String {
        let mut text = self.error.to_string();
        for (rust, words) in TYPE_WORDS {
            text = text.replace(rust, words);
        }
        text
    }
}

/// A `T` read only from a JSON object. serde's derive reads a struct from
/// an array too, by position (`[{"kind": "heave", "amplitude": 0.1}, 4]`
/// as a spec), so every object of a body (the body itself, a sweep's
/// `base` and `vary`, a drive, the outputs, the lab units) is read through
/// this: [`parse_json`], [`object`] and [`optional_object`].
struct Object<T>(T);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Object<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ObjectVisitor(std::marker::PhantomData))
    }
}

struct ObjectVisitor<T>(std::marker::PhantomData<T>);

/// The error for a value that is not an object, naming what it is.
fn not_object<E: serde::de::Error>(got: &str) -> E {
    E::custom(format!("must be a JSON object; got {got}"))
}

impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for ObjectVisitor<T> {
    type Value = Object<T>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON object")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        T::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(Object)
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
        Err(not_object("an array"))
    }

    fn visit_str<E: serde::de::Error>(self, _: &str) -> Result<Self::Value, E> {
        Err(not_object("a string"))
    }

    fn visit_bool<E: serde::de::Error>(self, _: bool) -> Result<Self::Value, E> {
        Err(not_object("a boolean"))
    }

    fn visit_i64<E: serde::de::Error>(self, _: i64) -> Result<Self::Value, E> {
        Err(not_object("a number"))
    }

    fn visit_u64<E: serde::de::Error>(self, _: u64) -> Result<Self::Value, E> {
        Err(not_object("a number"))
    }

    fn visit_f64<E: serde::de::Error>(self, _: f64) -> Result<Self::Value, E> {
        Err(not_object("a number"))
    }

    fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
        Err(not_object("null"))
    }
}

/// `deserialize_with` for a field that must be a JSON object.
pub fn object<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<T, D::Error> {
    Object::deserialize(d).map(|o| o.0)
}

/// `deserialize_with` for an optional field that must be a JSON object
/// when given (`null` is absent).
pub fn optional_object<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    Option::<Object<T>>::deserialize(d).map(|o| o.map(|o| o.0))
}

/// How the filament is driven at s = 0 (docs/model.md, "The drives").
///
/// Read through [`DriveFields`]: serde buffers an internally tagged enum's
/// content before it picks the variant, and the path of a wrong-typed
/// value inside it would stop at `drive`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", try_from = "DriveFields")]
pub enum DriveInput {
    /// Prescribed transverse position of the first bead, y_1 = h0 sin(omega t).
    Heave {
        /// h0 / L.
        amplitude: f64,
    },
    /// A couple T = B sin(omega t) on the first two beads.
    Torque {
        /// B L / k; give this or `max_angle_deg`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        amplitude: Option<f64>,
        /// Amplitude of the tangent angle at s = 0 in the periodic state, degrees.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_angle_deg: Option<f64>,
    },
}

/// A drive as written, before its kind picks the fields it may have.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a drive: an object with kind `heave` or `torque`"
)]
struct DriveFields {
    kind: crate::sim::theory::DriveKind,
    amplitude: Option<f64>,
    max_angle_deg: Option<f64>,
}

impl TryFrom<DriveFields> for DriveInput {
    /// The message reads as serde's own for an unknown or missing field,
    /// so that [`parse_json`] names the field and the cause from it.
    type Error = String;

    fn try_from(d: DriveFields) -> Result<Self, String> {
        use crate::sim::theory::DriveKind;
        match (d.kind, d.amplitude, d.max_angle_deg) {
            (DriveKind::Heave, _, Some(_)) => {
                Err("unknown field `max_angle_deg`, expected `amplitude`".into())
            }
            (DriveKind::Heave, Some(amplitude), None) => Ok(DriveInput::Heave { amplitude }),
            (DriveKind::Heave, None, None) => Err("missing field `amplitude`".into()),
            (DriveKind::Torque, amplitude, max_angle_deg) => Ok(DriveInput::Torque {
                amplitude,
                max_angle_deg,
            }),
        }
    }
}

/// Which time integrator advances the filament.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Linearly implicit BDF2 with exact constraints: step set by accuracy only.
    #[default]
    Implicit,
    /// The paper's damped Newton dynamics with a small mass (explicit, stiff).
    Paper,
}

impl IntegratorKind {
    /// The name a spec gives it (`"implicit"`, `"paper"`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Implicit => "implicit",
            IntegratorKind::Paper => "paper",
        }
    }
}

/// How the continuous filament is cut into beads (docs/model.md, "The
/// discrete model"). Both have n beads joined by n - 1 rigid links of
/// length dl = L / (n - 1) and the same bending energy form; they differ in
/// the drag each bead carries and in the bending constant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Discretisation {
    /// The trapezoid rule of the drag integral: xi dl on interior beads,
    /// xi dl / 2 on the two end beads, and A = k / dl. Second order in 1 / n.
    Trapezoid,
    /// The paper's model: equal drag xi L / n on every bead, end beads
    /// included, and A = (n - 1/2) k / L. First order in 1 / n.
    Paper,
}

impl Discretisation {
    /// The default for an integrator: the second-order model for the
    /// implicit one; the paper's integrator keeps the paper's model (its
    /// stability bound and mass are derived for equal drags).
    pub fn default_for(integrator: IntegratorKind) -> Self {
        match integrator {
            IntegratorKind::Implicit => Discretisation::Trapezoid,
            IntegratorKind::Paper => Discretisation::Paper,
        }
    }

    /// The name a spec gives it (`"trapezoid"`, `"paper"`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Discretisation::Trapezoid => "trapezoid",
            Discretisation::Paper => "paper",
        }
    }

    /// Order of convergence of the cycle averages in 1 / n
    /// (`tests/sim/convergence_order.rs` measures both).
    pub fn order(self) -> f64 {
        match self {
            Discretisation::Trapezoid => 2.0,
            Discretisation::Paper => 1.0,
        }
    }
}

/// The initial shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Start {
    /// Straight along the x axis, at rest.
    #[default]
    Straight,
    /// The periodic shape of the linear theory at t = 0.
    Linear,
}

/// Stroboscopic snapshots over the last cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveformRequest {
    pub snapshots: usize,
}

/// Sampled time series over the whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSeriesRequest {
    pub samples_per_cycle: usize,
}

/// Optional outputs; each is computed only when asked for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputsRequest {
    #[serde(
        default,
        deserialize_with = "optional_object",
        skip_serializing_if = "Option::is_none"
    )]
    pub waveform: Option<WaveformRequest>,
    #[serde(
        default,
        deserialize_with = "optional_object",
        skip_serializing_if = "Option::is_none"
    )]
    pub time_series: Option<TimeSeriesRequest>,
}

/// The drag law a spec asks for (docs/model.md, "Hydrodynamics").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HydrodynamicsModel {
    /// Local drag, resistive force theory, with `drag_ratio` (the paper's).
    #[default]
    Local,
    /// Rotne-Prager-Yamakawa hydrodynamic interactions between the beads,
    /// spheres of `radius`.
    Rpy,
}

impl HydrodynamicsModel {
    /// The name a spec gives it (`"local"`, `"rpy"`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            HydrodynamicsModel::Local => "local",
            HydrodynamicsModel::Rpy => "rpy",
        }
    }
}

/// `hydrodynamics` as a user writes it: `{"model": "local"}` (the default)
/// or `{"model": "rpy", "radius": a / L}`, read as a JSON object only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydrodynamicsInput {
    pub model: HydrodynamicsModel,
    /// The beads' radius a / L, in (0, 0.1]: `rpy` only, and derived from
    /// `physical` when that is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
}

/// The validated drag law of a scene: local drag (with the scene's
/// `drag_ratio`) or RPY with the beads' radius a / L.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hydrodynamics {
    Local,
    Rpy { radius: f64 },
}

impl Hydrodynamics {
    /// The model's name as a spec gives it.
    #[must_use]
    pub fn model(self) -> HydrodynamicsModel {
        match self {
            Hydrodynamics::Local => HydrodynamicsModel::Local,
            Hydrodynamics::Rpy { .. } => HydrodynamicsModel::Rpy,
        }
    }

    /// The RPY beads' radius a / L; none for local drag.
    #[must_use]
    pub fn radius(self) -> Option<f64> {
        match self {
            Hydrodynamics::Local => None,
            Hydrodynamics::Rpy { radius } => Some(radius),
        }
    }
}

/// Largest bead radius a / L of the RPY model: beyond it the filament is
/// not slender, and its slender-body xi_perp, which sets the units, means
/// little.
pub const MAX_RPY_RADIUS: f64 = 0.1;

/// A job spec as a user writes it: only `drive` and `sp` (or `physical`)
/// are required.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecInput {
    #[serde(deserialize_with = "object")]
    pub drive: DriveInput,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sp: Option<f64>,
    /// Lab units instead of `sp` and `drag_ratio` (`physical`).
    #[serde(
        default,
        deserialize_with = "optional_object",
        skip_serializing_if = "Option::is_none"
    )]
    pub physical: Option<PhysicalInput>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_ratio: Option<f64>,
    /// The drag law: local (the default) or RPY.
    #[serde(
        default,
        deserialize_with = "optional_object",
        skip_serializing_if = "Option::is_none"
    )]
    pub hydrodynamics: Option<HydrodynamicsInput>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beads: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<IntegratorKind>,
    /// How the filament is cut into beads (`trapezoid` or `paper`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discretisation: Option<Discretisation>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_per_cycle: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycles: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<Start>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    #[serde(
        default,
        deserialize_with = "optional_object",
        skip_serializing_if = "Option::is_none"
    )]
    pub outputs: Option<OutputsRequest>,
    /// Whether to estimate the numerical error with companion runs (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_estimate: Option<bool>,
}

impl SpecInput {
    /// The spec of `drive` at Sperm number `sp` with every other field
    /// left to its default: what a user writes as
    /// `{"drive": ..., "sp": ...}`. Set fields with struct update syntax.
    #[must_use]
    pub fn new(drive: DriveInput, sp: f64) -> SpecInput {
        SpecInput {
            drive,
            sp: Some(sp),
            physical: None,
            drag_ratio: None,
            hydrodynamics: None,
            beads: None,
            integrator: None,
            discretisation: None,
            steps_per_cycle: None,
            cycles: None,
            tolerance: None,
            start: None,
            mass: None,
            outputs: None,
            error_estimate: None,
        }
    }
}

/// The drive of a validated scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    Heave {
        amplitude: f64,
    },
    /// Torque amplitude B given directly.
    Torque {
        amplitude: f64,
    },
    /// Torque whose B is found so that the end angle has this amplitude.
    TorqueAngle {
        max_angle_deg: f64,
    },
}

/// A validated scene: every field within range, every default filled in.
///
/// Built only by [`Scene::from_input`] (or [`Scene::from_json`]); read
/// through its accessors, and changed only by the `with_*` and
/// `without_*` methods, which return a copy that is still valid.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    drive: Drive,
    /// Sperm number, Sp = L (omega xi_perp / k)^(1/4).
    sp: f64,
    /// xi_perp / xi_par (for RPY, gamma(a) of the same filament).
    drag_ratio: f64,
    hydrodynamics: Hydrodynamics,
    /// Number of beads n (n - 1 links of length L / (n - 1)).
    beads: usize,
    integrator: IntegratorKind,
    discretisation: Discretisation,
    /// Time steps per drive period.
    steps_per_cycle: usize,
    /// Largest number of cycles to run.
    cycles: usize,
    /// Relative change of the cycle averages at which the run stops.
    tolerance: f64,
    start: Start,
    /// Total mass of the filament for the paper's integrator (ignored by the
    /// implicit one); `None` picks the mass that critically damps the
    /// stiffest bending mode (see `integrate::paper`).
    mass: Option<f64>,
    outputs: OutputsRequest,
    /// The lab units Sp and the drag ratio were derived from, if given.
    physical: Option<Physical>,
    /// Estimate the numerical error with companion runs (`estimate`).
    error_estimate: bool,
    /// Resolution left to the solver: `tolerance` was given while `beads`
    /// (or `steps_per_cycle`) was not, so the solver refines it until the
    /// estimated error meets the tolerance (`estimate::solve`).
    adaptive_beads: bool,
    adaptive_steps: bool,
}

/// Default number of beads, n = 120 (1 + 0.3 Sp) within [100, 1000].
///
/// The paper's model (equal drag xi L / n on every bead, end beads
/// included) converges at first order in 1 / n, with an error that grows
/// with Sp as the drive's damping length L / Sp shrinks. Measured against
/// the exact linear theory at h0 = 0.01 (the worst case: larger amplitudes
/// converge faster), n = 100 (1 + 0.3 Sp) leaves velocity and efficiency
/// within 0.9 % for Sp from 1.5 to 16; the factor 120 keeps a margin, so
/// the defaults meet 1 % for Sp <= 20 and amplitudes <= 0.6.
pub fn default_beads(sp: f64) -> usize {
    let n = (120.0 * (1.0 + 0.3 * sp)).ceil();
    (n as usize).clamp(100, 1000)
}

/// Default steps per cycle for the implicit integrator at Sp >= 2.
pub const DEFAULT_STEPS_PER_CYCLE: usize = 200;
/// Below this Sp every bending mode relaxes within a few steps of the
/// default small-Sp count ([`STIFF_STEPS_PER_CYCLE`]).
pub const STIFF_SP: f64 = 0.7;
/// Steps per cycle below [`STIFF_SP`].
pub const STIFF_STEPS_PER_CYCLE: usize = 2000;

/// Default steps per cycle of the implicit integrator. BDF2's error is
/// asymptotic (dt^2) when a step is short against the relaxation time of
/// the slowest bending mode, xi_perp L^4 / (238 k) (a hinged and a free
/// end; docs/model.md), and again when every mode relaxes within a step;
/// between, with the step 0.5 to 3 times that time, it is not (measured,
/// heave h0 0.01: at Sp 1.5 the change from 200 to 400 steps is 200 times
/// that from 400 to 800; Sp 0.8 at 2000 steps), and the error estimate's
/// extrapolation is then not trusted. In units where the period is
/// 2 pi / Sp^4 the ratio is x = 2 pi 238 / (Sp^4 N), so: 200 steps, or
/// N = 3000 / Sp^4 rounded up to a hundred (x <= 0.5) where that is more,
/// down to Sp 0.7 (12500 steps); below it 2000 (x >= 3.1).
pub fn default_steps_per_cycle(sp: f64) -> usize {
    if sp < STIFF_SP {
        return STIFF_STEPS_PER_CYCLE;
    }
    let n = (2.0 * std::f64::consts::PI * 238.0 / (0.5 * sp.powi(4)) / 100.0).ceil() * 100.0;
    (n as usize).max(DEFAULT_STEPS_PER_CYCLE)
}

/// Default maximum number of cycles.
pub const DEFAULT_CYCLES: usize = 400;
/// Default tolerance on the cycle-to-cycle change.
pub const DEFAULT_TOLERANCE: f64 = 1e-4;
/// Default drag ratio, the paper's choice.
pub const DEFAULT_DRAG_RATIO: f64 = 1.5;

fn check_range(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, SpecError> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(v)
    } else {
        Err(SpecError::new(
            field,
            format!("must be > {lo} and <= {hi}{unit}; got {v}"),
        ))
    }
}

fn check_count(field: &str, v: usize, lo: usize, hi: usize) -> Result<usize, SpecError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(SpecError::new(
            field,
            format!("must be between {lo} and {hi}; got {v}"),
        ))
    }
}

/// Sp within (0, 1000].
fn check_sp(field: &str, sp: f64) -> Result<f64, SpecError> {
    check_range(field, sp, 0.0, 1000.0, "")
}

/// Drag ratio within (0, 100].
fn check_drag_ratio(field: &str, ratio: f64) -> Result<f64, SpecError> {
    check_range(field, ratio, 0.0, 100.0, "")
}

/// The linear theory of `drive` at `sp` and `drag_ratio` (default 1.5),
/// its inputs checked by the job spec's own rules: what a job would
/// accept, with the same ranges and messages. An error names the input as
/// the theory's parameters do (`sp`, `amplitude`, `max_angle_deg`,
/// `drag_ratio`).
pub fn spec_theory(
    drive: &DriveInput,
    sp: f64,
    drag_ratio: Option<f64>,
) -> Result<crate::sim::theory::TheoryResult, crate::sim::SimError> {
    use crate::sim::theory::{linear_theory, torque_for_angle, DriveKind};
    let named = |e: SpecError| {
        let field = e.field.trim_start_matches("drive.").to_string();
        SpecError { field, ..e }
    };
    let sp = check_sp("sp", sp).map_err(named)?;
    let drag_ratio =
        check_drag_ratio("drag_ratio", drag_ratio.unwrap_or(DEFAULT_DRAG_RATIO)).map_err(named)?;
    let (kind, amplitude) = match validate_drive(drive).map_err(named)? {
        Drive::Heave { amplitude } => (DriveKind::Heave, amplitude),
        Drive::Torque { amplitude } => (DriveKind::Torque, amplitude),
        Drive::TorqueAngle { max_angle_deg } => {
            (DriveKind::Torque, torque_for_angle(sp, max_angle_deg)?)
        }
    };
    Ok(linear_theory(kind, sp, amplitude, drag_ratio)?)
}

/// Beads within [3, the law's most]: [`MAX_BEADS`], or [`MAX_RPY_BEADS`]
/// for RPY, whose step is dense.
fn check_beads(beads: usize, hydrodynamics: Hydrodynamics) -> Result<usize, SpecError> {
    check_count("beads", beads, 3, most_beads(hydrodynamics))
}

/// The most beads a scene of this drag law may have.
fn most_beads(hydrodynamics: Hydrodynamics) -> usize {
    match hydrodynamics {
        Hydrodynamics::Local => MAX_BEADS,
        Hydrodynamics::Rpy { .. } => MAX_RPY_BEADS,
    }
}

/// Steps per cycle within [4, 10^9].
fn check_steps(steps: usize) -> Result<usize, SpecError> {
    check_count("steps_per_cycle", steps, 4, 1_000_000_000)
}

/// Tolerance within (0, 1].
fn check_tolerance(tolerance: f64) -> Result<f64, SpecError> {
    check_range("tolerance", tolerance, 0.0, 1.0, "")
}

fn validate_drive(d: &DriveInput) -> Result<Drive, SpecError> {
    match d {
        DriveInput::Heave { amplitude } => Ok(Drive::Heave {
            amplitude: check_range(
                "drive.amplitude",
                *amplitude,
                0.0,
                1.0,
                " (lengths of the filament)",
            )?,
        }),
        DriveInput::Torque {
            amplitude: Some(_),
            max_angle_deg: Some(_),
        } => Err(SpecError::new(
            "drive",
            "give either amplitude or max_angle_deg for a torque drive, not both",
        )),
        DriveInput::Torque {
            amplitude: Some(b),
            max_angle_deg: None,
        } => Ok(Drive::Torque {
            amplitude: check_range("drive.amplitude", *b, 0.0, 1e4, " (units of k / L)")?,
        }),
        DriveInput::Torque {
            amplitude: None,
            max_angle_deg: Some(a),
        } => Ok(Drive::TorqueAngle {
            max_angle_deg: check_range("drive.max_angle_deg", *a, 0.0, 120.0, " degrees")?,
        }),
        DriveInput::Torque {
            amplitude: None,
            max_angle_deg: None,
        } => Err(SpecError::new(
            "drive",
            "a torque drive needs amplitude or max_angle_deg",
        )),
    }
}

/// The paper's integrator runs only below its stability bound
/// (`integrate::paper`), which the spec fixes: a step above it is refused
/// here, with the fewest steps per cycle that run, rather than by the run.
fn check_paper_step(scene: &Scene) -> Result<(), SpecError> {
    if scene.integrator != IntegratorKind::Paper {
        return Ok(());
    }
    let DragLaw::Local(drag) = scene.drag_law() else {
        return Ok(());
    };
    let p = crate::sim::run::params_for(scene);
    let (bound, min_steps) =
        crate::sim::integrate::paper::step_bound(&p, &drag, scene.mass, scene.period());
    if p.dt < bound {
        return Ok(());
    }
    Err(SpecError::new(
        "steps_per_cycle",
        format!(
            "the time step T / steps_per_cycle = {:e} is above the paper integrator's \
             stability bound {bound:e} (Sp {}, {} beads); use at least {min_steps} \
             steps_per_cycle (or leave it out: the default is half the bound); got {}",
            p.dt, scene.sp, scene.beads, scene.steps_per_cycle
        ),
    ))
}

fn validate_outputs(o: &OutputsRequest, spc: usize, beads: usize) -> Result<(), SpecError> {
    if let Some(w) = &o.waveform {
        check_count("outputs.waveform.snapshots", w.snapshots, 1, MAX_SNAPSHOTS)?;
        if w.snapshots * beads > MAX_WAVEFORM_POINTS {
            return Err(SpecError::new(
                "outputs.waveform.snapshots",
                format!(
                    "snapshots x beads must be <= {MAX_WAVEFORM_POINTS}; got {} x {beads}",
                    w.snapshots
                ),
            ));
        }
        if w.snapshots > spc {
            return Err(SpecError::new(
                "outputs.waveform.snapshots",
                format!(
                    "must not exceed steps_per_cycle ({spc}); got {}",
                    w.snapshots
                ),
            ));
        }
    }
    if let Some(ts) = &o.time_series {
        check_count(
            "outputs.time_series.samples_per_cycle",
            ts.samples_per_cycle,
            1,
            MAX_SAMPLES_PER_CYCLE.min(spc),
        )?;
    }
    Ok(())
}

/// The drag law a spec asks for. RPY takes its radius from
/// `hydrodynamics.radius`, or from `physical` (radius_nm over length_um)
/// when that is given; `drag_ratio` is local drag's alone.
fn validate_hydrodynamics(
    input: &SpecInput,
    physical: Option<&Physical>,
) -> Result<Hydrodynamics, SpecError> {
    let h = input.hydrodynamics.as_ref();
    match h.map(|h| (h.model, h.radius)) {
        None | Some((HydrodynamicsModel::Local, None)) => Ok(Hydrodynamics::Local),
        Some((HydrodynamicsModel::Local, Some(_))) => Err(SpecError::new(
            "hydrodynamics.radius",
            "is for \"model\": \"rpy\" only; local drag takes drag_ratio",
        )),
        Some((HydrodynamicsModel::Rpy, _)) if input.drag_ratio.is_some() => Err(SpecError::new(
            "drag_ratio",
            "is local drag's; \"hydrodynamics\": {\"model\": \"rpy\"} derives it from hydrodynamics.radius (local_drag_ratio in the result): leave drag_ratio out",
        )),
        Some((HydrodynamicsModel::Rpy, Some(_))) if physical.is_some() => Err(SpecError::new(
            "hydrodynamics.radius",
            "is derived from physical.radius_nm and physical.length_um; leave it out",
        )),
        Some((HydrodynamicsModel::Rpy, Some(a))) => rpy_radius("hydrodynamics.radius", a),
        Some((HydrodynamicsModel::Rpy, None)) => match physical.and_then(Physical::radius) {
            Some(a) => rpy_radius("physical.radius_nm", a),
            None if physical.is_some() => Err(SpecError::new(
                "physical",
                "\"hydrodynamics\": {\"model\": \"rpy\"} needs physical.radius_nm and physical.viscosity_mpa_s",
            )),
            None => Err(SpecError::new(
                "hydrodynamics.radius",
                "is required for \"model\": \"rpy\" (the beads' radius a / L, > 0 and <= 0.1)",
            )),
        },
    }
}

/// The fewest beads that put the RPY beads no more than a radius apart
/// (dl <= a), where its results converge in n (docs/model.md,
/// "Hydrodynamics"); none for local drag.
pub fn least_rpy_beads(hydrodynamics: Hydrodynamics) -> usize {
    match hydrodynamics {
        Hydrodynamics::Local => 0,
        Hydrodynamics::Rpy { radius } => ((1.0 / radius).ceil() as usize + 1).min(MAX_RPY_BEADS),
    }
}

/// An RPY radius a / L within (0, [`MAX_RPY_RADIUS`]].
fn rpy_radius(field: &str, a: f64) -> Result<Hydrodynamics, SpecError> {
    let radius = check_range(field, a, 0.0, MAX_RPY_RADIUS, " (filament lengths)")?;
    Ok(Hydrodynamics::Rpy { radius })
}

impl Scene {
    /// Validates a user spec and fills in the defaults.
    pub fn from_input(input: &SpecInput) -> Result<Scene, SpecError> {
        let physical = input
            .physical
            .as_ref()
            .map(Physical::from_input)
            .transpose()?;
        let (sp, drag_ratio) = match (&physical, input.sp, input.drag_ratio) {
            (Some(_), Some(_), _) => {
                return Err(SpecError::new("sp", "give sp or physical, not both"))
            }
            (Some(_), None, Some(_)) => {
                return Err(SpecError::new(
                    "drag_ratio",
                    "is derived from physical; leave it out",
                ))
            }
            (Some(p), None, None) => (p.sp(), p.drag_ratio()),
            (None, None, _) => return Err(SpecError::new("sp", "is required (or physical)")),
            (None, Some(sp), ratio) => (sp, ratio.unwrap_or(DEFAULT_DRAG_RATIO)),
        };
        let field = |f: &'static str| if physical.is_some() { "physical" } else { f };
        let sp = check_sp(field("sp"), sp)?;
        let drive = validate_drive(&input.drive)?;
        let hydrodynamics = validate_hydrodynamics(input, physical.as_ref())?;
        let drag_ratio = match hydrodynamics {
            Hydrodynamics::Local => check_drag_ratio(field("drag_ratio"), drag_ratio)?,
            Hydrodynamics::Rpy { radius } => crate::sim::drag::rpy::local_drag_ratio(radius),
        };
        let beads = input
            .beads
            .unwrap_or_else(|| default_beads(sp).max(least_rpy_beads(hydrodynamics)));
        let beads = check_beads(beads, hydrodynamics)?;
        let integrator = input.integrator.unwrap_or_default();
        let discretisation = input
            .discretisation
            .unwrap_or_else(|| Discretisation::default_for(integrator));
        if integrator == IntegratorKind::Paper && discretisation != Discretisation::Paper {
            return Err(SpecError::new(
                "discretisation",
                "the paper's integrator runs the paper's discretisation only; use \"integrator\": \"implicit\" for \"trapezoid\"",
            ));
        }
        if let Hydrodynamics::Rpy { .. } = hydrodynamics {
            if integrator == IntegratorKind::Paper {
                return Err(SpecError::new(
                    "integrator",
                    "the paper's integrator runs local drag only; \"hydrodynamics\": {\"model\": \"rpy\"} needs \"integrator\": \"implicit\"",
                ));
            }
            if discretisation == Discretisation::Paper {
                return Err(SpecError::new(
                    "discretisation",
                    "the paper's discretisation weights local drag; \"hydrodynamics\": {\"model\": \"rpy\"} runs \"trapezoid\"",
                ));
            }
        }
        let mass = input.mass.map(|m| check_positive("mass", m)).transpose()?;
        let steps_per_cycle = match (input.steps_per_cycle, integrator) {
            (Some(s), _) => s,
            (None, IntegratorKind::Implicit) => default_steps_per_cycle(sp),
            (None, IntegratorKind::Paper) => {
                crate::sim::integrate::paper::default_steps_per_cycle(sp, drag_ratio, beads, mass)
            }
        };
        let steps_per_cycle = check_steps(steps_per_cycle)?;
        let cycles = check_count(
            "cycles",
            input.cycles.unwrap_or(DEFAULT_CYCLES),
            1,
            MAX_CYCLES,
        )?;
        let tolerance = check_tolerance(input.tolerance.unwrap_or(DEFAULT_TOLERANCE))?;
        let outputs = input.outputs.clone().unwrap_or_default();
        validate_outputs(&outputs, steps_per_cycle, beads)?;
        if let Some(ts) = &outputs.time_series {
            let total = ts.samples_per_cycle.saturating_mul(cycles);
            if total > MAX_TOTAL_SAMPLES {
                return Err(SpecError::new(
                    "outputs.time_series.samples_per_cycle",
                    format!(
                        "samples_per_cycle x cycles must be <= {MAX_TOTAL_SAMPLES}; got {total}"
                    ),
                ));
            }
        }
        let scene = Scene {
            drive,
            sp,
            drag_ratio,
            hydrodynamics,
            beads,
            integrator,
            discretisation,
            steps_per_cycle,
            cycles,
            tolerance,
            start: input.start.unwrap_or_default(),
            mass,
            outputs,
            physical,
            error_estimate: input.error_estimate.unwrap_or(true),
            adaptive_beads: input.tolerance.is_some() && input.beads.is_none(),
            adaptive_steps: input.tolerance.is_some()
                && input.steps_per_cycle.is_none()
                && integrator == IntegratorKind::Implicit,
        };
        check_paper_step(&scene)?;
        Ok(scene)
    }

    /// Parses and validates a spec from JSON text; unknown fields and
    /// malformed JSON are errors naming the place.
    pub fn from_json(text: &str) -> Result<Scene, SpecError> {
        let input: SpecInput = parse_json(text.as_bytes()).map_err(|e| {
            // A syntax error is the document's fault, not a field's.
            let data = e.error.classify() == serde_json::error::Category::Data;
            let field = if e.path.is_empty() || !data {
                "spec"
            } else {
                e.path.as_str()
            };
            SpecError::new(field, e.message())
        })?;
        Scene::from_input(&input)
    }

    /// The spec as run, every default written out.
    pub fn to_input(&self) -> SpecInput {
        let drive = match self.drive {
            Drive::Heave { amplitude } => DriveInput::Heave { amplitude },
            Drive::Torque { amplitude } => DriveInput::Torque {
                amplitude: Some(amplitude),
                max_angle_deg: None,
            },
            Drive::TorqueAngle { max_angle_deg } => DriveInput::Torque {
                amplitude: None,
                max_angle_deg: Some(max_angle_deg),
            },
        };
        // A spec in lab units is echoed in them: sp and drag_ratio are
        // derived (the result's `physical` block gives them).
        let lab = self.physical.as_ref().map(|p| p.input.clone());
        let local = self.hydrodynamics == Hydrodynamics::Local;
        let hydrodynamics = HydrodynamicsInput {
            model: match self.hydrodynamics {
                Hydrodynamics::Local => HydrodynamicsModel::Local,
                Hydrodynamics::Rpy { .. } => HydrodynamicsModel::Rpy,
            },
            radius: match self.hydrodynamics {
                Hydrodynamics::Rpy { radius } if lab.is_none() => Some(radius),
                _ => None,
            },
        };
        SpecInput {
            drive,
            sp: lab.is_none().then_some(self.sp),
            physical: lab.clone(),
            drag_ratio: (lab.is_none() && local).then_some(self.drag_ratio),
            hydrodynamics: Some(hydrodynamics),
            beads: Some(self.beads),
            integrator: Some(self.integrator),
            discretisation: Some(self.discretisation),
            steps_per_cycle: Some(self.steps_per_cycle),
            cycles: Some(self.cycles),
            tolerance: Some(self.tolerance),
            start: Some(self.start),
            mass: self.mass,
            outputs: Some(self.outputs.clone()),
            error_estimate: Some(self.error_estimate),
        }
    }

    /// The same scene at another resolution: `beads`, `steps_per_cycle`
    /// and the outputs at that resolution are checked as
    /// [`Scene::from_input`] checks them (same fields, same rules).
    pub fn with_resolution(
        &self,
        beads: usize,
        steps_per_cycle: usize,
    ) -> Result<Scene, SpecError> {
        let beads = check_beads(beads, self.hydrodynamics)?;
        let steps_per_cycle = check_steps(steps_per_cycle)?;
        validate_outputs(&self.outputs, steps_per_cycle, beads)?;
        let scene = Scene {
            beads,
            steps_per_cycle,
            ..self.clone()
        };
        check_paper_step(&scene)?;
        Ok(scene)
    }

    /// The fewest steps per cycle and the most beads its outputs allow: a
    /// snapshot or sample takes a step of its own, and a waveform holds at
    /// most [`MAX_WAVEFORM_POINTS`] bead positions.
    pub fn output_limits(&self) -> (usize, usize) {
        let snapshots = self.outputs.waveform.as_ref().map_or(0, |w| w.snapshots);
        let samples = (self.outputs.time_series.as_ref()).map_or(0, |t| t.samples_per_cycle);
        let max_beads = MAX_WAVEFORM_POINTS
            .checked_div(snapshots)
            .unwrap_or(MAX_BEADS)
            .min(self.max_beads());
        (snapshots.max(samples).max(1), max_beads)
    }

    /// The same scene stopping at another cycle-to-cycle `tolerance`,
    /// checked as [`Scene::from_input`] checks it. The resolution stays
    /// as it is (`adaptive_*` are not recomputed).
    pub fn with_tolerance(&self, tolerance: f64) -> Result<Scene, SpecError> {
        Ok(Scene {
            tolerance: check_tolerance(tolerance)?,
            ..self.clone()
        })
    }

    /// The same scene with the error estimate on or off.
    #[must_use]
    pub fn with_error_estimate(&self, error_estimate: bool) -> Scene {
        Scene {
            error_estimate,
            ..self.clone()
        }
    }

    /// The same scene with no optional outputs (no waveform, no time series).
    #[must_use]
    pub fn without_outputs(&self) -> Scene {
        Scene {
            outputs: OutputsRequest::default(),
            ..self.clone()
        }
    }

    /// The drive as validated.
    #[must_use]
    pub fn drive(&self) -> Drive {
        self.drive
    }

    /// Sperm number, Sp = L (omega xi_perp / k)^(1/4).
    #[must_use]
    pub fn sp(&self) -> f64 {
        self.sp
    }

    /// Drag ratio xi_perp / xi_par: given, or for RPY that of the local
    /// law of the same filament, gamma(a) (the efficiency's xi_par).
    #[must_use]
    pub fn drag_ratio(&self) -> f64 {
        self.drag_ratio
    }

    /// The drag law as validated.
    #[must_use]
    pub fn hydrodynamics(&self) -> Hydrodynamics {
        self.hydrodynamics
    }

    /// What one bead-step of this scene costs in local drag's bead-steps:
    /// 1 for local drag; for RPY 8 + n / 5 + (n / 40)^2, the dense step's
    /// O(n^2) build and O(n^3) factorisation against the banded step's
    /// O(n), an upper bound of the ratios `filament bench` measures
    /// (docs/numerics.md, "Hydrodynamics").
    #[must_use]
    pub fn step_cost_factor(&self) -> f64 {
        match self.hydrodynamics {
            Hydrodynamics::Local => 1.0,
            Hydrodynamics::Rpy { .. } => {
                let n = self.beads() as f64;
                8.0 + n / 5.0 + (n / 40.0).powi(2)
            }
        }
    }

    /// The most beads this scene may have (its law's).
    #[must_use]
    pub fn max_beads(&self) -> usize {
        most_beads(self.hydrodynamics)
    }

    /// The drag law the integrators run.
    #[must_use]
    pub fn drag_law(&self) -> DragLaw {
        match self.hydrodynamics {
            Hydrodynamics::Local => {
                let (zeta_par, zeta_perp) = self.bead_drag();
                DragLaw::Local(LocalDrag {
                    zeta_par,
                    zeta_perp,
                    end_drag: self.end_drag_factor(),
                })
            }
            Hydrodynamics::Rpy { radius } => DragLaw::Rpy(Rpy::of_radius(radius)),
        }
    }

    /// Number of beads n (n - 1 links of length L / (n - 1)), at least 3.
    #[must_use]
    pub fn beads(&self) -> usize {
        self.beads
    }

    /// Which integrator advances the filament.
    #[must_use]
    pub fn integrator(&self) -> IntegratorKind {
        self.integrator
    }

    /// How the filament is cut into beads; `paper` with the paper's integrator.
    #[must_use]
    pub fn discretisation(&self) -> Discretisation {
        self.discretisation
    }

    /// Time steps per drive period, at least 4.
    #[must_use]
    pub fn steps_per_cycle(&self) -> usize {
        self.steps_per_cycle
    }

    /// Largest number of cycles to run, at least 1.
    #[must_use]
    pub fn cycles(&self) -> usize {
        self.cycles
    }

    /// Relative change of the cycle averages at which the run stops, in (0, 1].
    #[must_use]
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// The initial shape.
    #[must_use]
    pub fn start(&self) -> Start {
        self.start
    }

    /// Total mass for the paper's integrator; `None` picks the critically
    /// damping one (see `integrate::paper`).
    #[must_use]
    pub fn mass(&self) -> Option<f64> {
        self.mass
    }

    /// The optional outputs asked for.
    #[must_use]
    pub fn outputs(&self) -> &OutputsRequest {
        &self.outputs
    }

    /// The lab units Sp and the drag ratio were derived from, if given.
    #[must_use]
    pub fn physical(&self) -> Option<&Physical> {
        self.physical.as_ref()
    }

    /// Whether to estimate the numerical error with companion runs.
    #[must_use]
    pub fn error_estimate(&self) -> bool {
        self.error_estimate
    }

    /// The solver chooses the bead count (a tolerance without `beads`).
    #[must_use]
    pub fn adaptive_beads(&self) -> bool {
        self.adaptive_beads
    }

    /// The solver chooses the steps per cycle (a tolerance without
    /// `steps_per_cycle`, implicit integrator).
    #[must_use]
    pub fn adaptive_steps(&self) -> bool {
        self.adaptive_steps
    }

    /// Angular frequency omega = Sp^4 (units of docs/model.md).
    pub fn omega(&self) -> f64 {
        self.sp.powi(4)
    }

    /// Drive period T = 2 pi / omega.
    pub fn period(&self) -> f64 {
        2.0 * PI / self.omega()
    }

    /// The velocity below which, at drive power `power`, this filament
    /// counts as not swimming: [`STILL_VELOCITY`] of
    /// [`unit_efficiency_velocity`] (an efficiency of 1e-12).
    pub fn still_velocity(&self, power: f64) -> f64 {
        STILL_VELOCITY * unit_efficiency_velocity(power, self.drag_ratio, self.period())
    }

    /// Time step.
    pub fn dt(&self) -> f64 {
        self.period() / self.steps_per_cycle as f64
    }

    /// Link length dl = L / (n - 1).
    pub fn link_length(&self) -> f64 {
        1.0 / (self.beads - 1) as f64
    }

    /// Bending constant A of the energy A sum (1 - cos theta_i):
    /// (n - 1/2) k / L in the paper's model, k / dl in the trapezoid one.
    pub fn bending_constant(&self) -> f64 {
        match self.discretisation {
            Discretisation::Paper => self.beads as f64 - 0.5,
            Discretisation::Trapezoid => 1.0 / self.link_length(),
        }
    }

    /// Drag coefficients (parallel, perpendicular) of an interior bead:
    /// xi L / n (paper) or xi dl (trapezoid).
    pub fn bead_drag(&self) -> (f64, f64) {
        let w = match self.discretisation {
            Discretisation::Paper => 1.0 / self.beads as f64,
            Discretisation::Trapezoid => self.link_length(),
        };
        (w / self.drag_ratio, w)
    }

    /// Drag of an end bead over that of an interior one: 1 in the paper's
    /// model, 1/2 in the trapezoid rule.
    pub fn end_drag_factor(&self) -> f64 {
        match self.discretisation {
            Discretisation::Paper => 1.0,
            Discretisation::Trapezoid => 0.5,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::{json, Value};

    fn heave() -> Value {
        json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0})
    }

    /// `base` with the fields of `extra` set (a null removes the field).
    fn with(mut base: Value, extra: Value) -> Value {
        for (k, v) in extra.as_object().expect("object") {
            if v.is_null() {
                base.as_object_mut().expect("object").remove(k);
            } else {
                base[k] = v.clone();
            }
        }
        base
    }

    fn scene(spec: Value) -> Result<Scene, SpecError> {
        Scene::from_json(&spec.to_string())
    }

    #[test]
    fn validation_refuses_out_of_range_fields_by_name() {
        let torque = |d: Value| with(heave(), json!({ "drive": d }));
        let cases = [
            (with(heave(), json!({"sp": 0.0})), "sp"),
            (with(heave(), json!({"sp": 1000.5})), "sp"),
            (with(heave(), json!({"sp": null})), "sp"),
            (with(heave(), json!({"drag_ratio": 0.0})), "drag_ratio"),
            (with(heave(), json!({"drag_ratio": 101.0})), "drag_ratio"),
            (with(heave(), json!({"beads": 2})), "beads"),
            (with(heave(), json!({"beads": MAX_BEADS + 1})), "beads"),
            (
                with(heave(), json!({"steps_per_cycle": 3})),
                "steps_per_cycle",
            ),
            (with(heave(), json!({"cycles": 0})), "cycles"),
            (with(heave(), json!({"cycles": MAX_CYCLES + 1})), "cycles"),
            (with(heave(), json!({"tolerance": 0.0})), "tolerance"),
            (with(heave(), json!({"tolerance": 1.5})), "tolerance"),
            (with(heave(), json!({"mass": -1.0})), "mass"),
            (
                torque(json!({"kind": "heave", "amplitude": 0.0})),
                "drive.amplitude",
            ),
            (
                torque(json!({"kind": "heave", "amplitude": 1.5})),
                "drive.amplitude",
            ),
            (
                torque(json!({"kind": "torque", "amplitude": 2.0, "max_angle_deg": 30.0})),
                "drive",
            ),
            (torque(json!({"kind": "torque"})), "drive"),
            (
                torque(json!({"kind": "torque", "max_angle_deg": 121.0})),
                "drive.max_angle_deg",
            ),
            (
                with(
                    heave(),
                    json!({"steps_per_cycle": 50, "outputs": {"waveform": {"snapshots": 51}}}),
                ),
                "outputs.waveform.snapshots",
            ),
            (
                with(
                    heave(),
                    json!({"outputs": {"time_series": {"samples_per_cycle": 0}}}),
                ),
                "outputs.time_series.samples_per_cycle",
            ),
            (
                with(
                    heave(),
                    json!({"steps_per_cycle": 50,
                           "outputs": {"time_series": {"samples_per_cycle": 51}}}),
                ),
                "outputs.time_series.samples_per_cycle",
            ),
            (
                with(
                    heave(),
                    json!({"steps_per_cycle": 10_000, "cycles": 1001,
                           "outputs": {"time_series": {"samples_per_cycle": 1000}}}),
                ),
                "outputs.time_series.samples_per_cycle",
            ),
        ];
        for (spec, field) in cases {
            let e = scene(spec.clone()).expect_err(&spec.to_string());
            assert_eq!(e.field, field, "{spec}: {e}");
        }
        // A NaN cannot be written in JSON, but a typed caller can pass one.
        let mut input: SpecInput = serde_json::from_value(heave()).expect("spec");
        input.sp = Some(f64::NAN);
        assert_eq!(Scene::from_input(&input).expect_err("NaN").field, "sp");
        // The ends of the ranges are inside them.
        for edge in [
            json!({"beads": 3}),
            json!({"beads": MAX_BEADS}),
            json!({"steps_per_cycle": 4}),
            json!({"tolerance": 1.0}),
            json!({"sp": 1000.0}),
            json!({"cycles": MAX_CYCLES}),
            json!({"drive": {"kind": "heave", "amplitude": 1.0}}),
        ] {
            let spec = with(heave(), edge);
            assert!(scene(spec.clone()).is_ok(), "{spec}");
        }
    }

    #[test]
    fn malformed_specs_name_the_place() {
        let cases = [
            (with(heave(), json!({"bedas": 30})).to_string(), "bedas"),
            (
                with(heave(), json!({"drive": {"kind": "wiggle"}})).to_string(),
                "drive.kind",
            ),
            // Inside the drive, read through DriveFields: the field itself.
            (
                with(
                    heave(),
                    json!({"drive": {"kind": "heave", "amplitude": "big"}}),
                )
                .to_string(),
                "drive.amplitude",
            ),
            (
                with(
                    heave(),
                    json!({"drive": {"kind": "torque", "max_angle_deg": [60]}}),
                )
                .to_string(),
                "drive.max_angle_deg",
            ),
            (
                with(
                    heave(),
                    json!({"drive": {"kind": "heave", "max_angle_deg": 60}}),
                )
                .to_string(),
                "drive.max_angle_deg",
            ),
            (
                with(heave(), json!({"drive": {"kind": "heave"}})).to_string(),
                "drive.amplitude",
            ),
            (with(heave(), json!({"drive": 3})).to_string(), "drive"),
            (
                with(heave(), json!({"outputs": {"waveform": {"frames": 3}}})).to_string(),
                "outputs.waveform.frames",
            ),
            (
                r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": "#.to_string(),
                "spec",
            ),
        ];
        for (text, field) in cases {
            let e = Scene::from_json(&text).expect_err(&text);
            assert_eq!(e.field, field, "{text}: {e}");
        }
    }

    /// A spec is exactly one JSON object: nothing after it, and no object
    /// of it read from an array by position.
    #[test]
    fn a_spec_is_one_json_object() {
        let ok = heave().to_string();
        let trailing = [
            (format!("{ok} xyz"), "trailing characters at line 1 column"),
            (
                format!("{ok}{{\"sp\": 8}}"),
                "trailing characters at line 1 column",
            ),
            (
                format!("{ok}\n\n 4"),
                "trailing characters at line 3 column 2",
            ),
        ];
        for (text, message) in trailing {
            let e = parse_json::<SpecInput>(text.as_bytes()).expect_err(&text);
            assert_eq!(e.cause, JsonCause::Syntax, "{text}");
            assert!(e.message().starts_with(message), "{text}: {}", e.message());
        }
        assert!(parse_json::<SpecInput>(format!("{ok} \n\t").as_bytes()).is_ok());
        let not_objects = [
            (
                r#"[{"kind": "heave", "amplitude": 0.1}, 4]"#.to_string(),
                "",
                "an array",
            ),
            ("[1, 2]".into(), "", "an array"),
            ("4".into(), "", "a number"),
            ("null".into(), "", "null"),
            (
                with(heave(), json!({"drive": ["heave", 0.1]})).to_string(),
                "drive",
                "an array",
            ),
            (
                with(heave(), json!({"outputs": [{"snapshots": 3}]})).to_string(),
                "outputs",
                "an array",
            ),
            (
                with(heave(), json!({"outputs": {"waveform": [3]}})).to_string(),
                "outputs.waveform",
                "an array",
            ),
            (
                with(heave(), json!({"physical": "lab"})).to_string(),
                "physical",
                "a string",
            ),
        ];
        for (text, path, got) in not_objects {
            let e = parse_json::<SpecInput>(text.as_bytes()).expect_err(&text);
            assert_eq!(
                (e.cause, e.path.as_str()),
                (JsonCause::Invalid, path),
                "{text}"
            );
            let expected = format!("must be a JSON object; got {got}");
            assert!(
                e.message().starts_with(&expected),
                "{text}: {}",
                e.message()
            );
        }
        // An absent optional object may be written as null.
        let null_outputs =
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4, "outputs": null}"#;
        assert!(Scene::from_json(null_outputs).is_ok());
    }

    /// No Rust type name reaches a user: serde's `f64` and `usize` are
    /// said in words, and a struct is never named.
    #[test]
    fn messages_name_no_rust_type() {
        let cases = [
            (json!({"sp": "x"}), "sp", "expected a number"),
            (
                json!({"beads": 2.5}),
                "beads",
                "expected a whole number >= 0",
            ),
            (
                json!({"cycles": -3}),
                "cycles",
                "expected a whole number >= 0",
            ),
            (
                json!({"outputs": 3}),
                "outputs",
                "must be a JSON object; got a number",
            ),
            (
                json!({"physical": []}),
                "physical",
                "must be a JSON object; got an array",
            ),
        ];
        for (extra, field, words) in cases {
            let text = with(heave(), extra).to_string();
            let e = Scene::from_json(&text).expect_err(&text);
            assert_eq!(e.field, field, "{text}");
            assert!(e.message.contains(words), "{text}: {}", e.message);
            for rust in ["f64", "usize", "u64", "struct", "Input", "Request"] {
                assert!(!e.message.contains(rust), "{text}: {}", e.message);
            }
        }
    }

    /// The paper integrator's step above its stability bound is refused
    /// by validation, naming steps_per_cycle and the bound; its default
    /// and the fewest steps the message gives run.
    #[test]
    fn a_paper_step_above_its_bound_is_refused_with_the_steps_that_run() {
        let paper = |steps: Option<usize>| {
            let mut spec = with(
                heave(),
                json!({"integrator": "paper", "beads": 40, "sp": 4.0}),
            );
            if let Some(n) = steps {
                spec["steps_per_cycle"] = json!(n);
            }
            scene(spec)
        };
        let e = paper(Some(100)).expect_err("100 steps at 40 beads");
        assert_eq!(e.field, "steps_per_cycle");
        assert!(e.message.contains("stability bound"), "{e}");
        let fewest: usize = e
            .message
            .split("use at least ")
            .nth(1)
            .and_then(|t| t.split(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no step count in {e}"));
        let runs = paper(Some(fewest)).expect("the fewest steps the message gives");
        let p = crate::sim::run::params_for(&runs);
        let DragLaw::Local(drag) = runs.drag_law() else {
            panic!("a local scene")
        };
        let (bound, _) = crate::sim::integrate::paper::step_bound(&p, &drag, None, runs.period());
        assert!(runs.dt() < bound);
        assert!(paper(Some(fewest - 2)).is_err());
        assert!(paper(None).is_ok(), "the default, half the bound");
        let small =
            scene(with(heave(), json!({"integrator": "paper", "beads": 40}))).expect("valid");
        assert_eq!(
            small.with_resolution(40, 100).map_err(|e| e.field),
            Err("steps_per_cycle".to_string())
        );
    }

    #[test]
    fn a_minimal_spec_gets_the_documented_defaults() {
        let s = scene(heave()).expect("valid");
        assert_eq!(s.drag_ratio(), DEFAULT_DRAG_RATIO);
        assert_eq!(s.beads(), default_beads(4.0));
        assert_eq!(s.integrator(), IntegratorKind::Implicit);
        assert_eq!(s.discretisation(), Discretisation::Trapezoid);
        assert_eq!(s.steps_per_cycle(), default_steps_per_cycle(4.0));
        assert_eq!(s.cycles(), DEFAULT_CYCLES);
        assert_eq!(s.tolerance(), DEFAULT_TOLERANCE);
        assert_eq!(s.start(), Start::Straight);
        assert_eq!(s.mass(), None);
        assert_eq!(s.outputs(), &OutputsRequest::default());
        assert!(s.physical().is_none());
        assert!(s.error_estimate());
        assert!(!s.adaptive_beads() && !s.adaptive_steps());
        // The paper's integrator takes its own default step count.
        let p = scene(with(heave(), json!({"integrator": "paper", "beads": 20}))).expect("valid");
        assert_eq!(
            p.steps_per_cycle(),
            crate::sim::integrate::paper::default_steps_per_cycle(4.0, 1.5, 20, None)
        );
        // A tolerance without a resolution leaves it to the solver; the
        // paper's step count stays its default (its stability bound).
        let t = scene(with(heave(), json!({"tolerance": 1e-3}))).expect("valid");
        assert!(t.adaptive_beads() && t.adaptive_steps());
        let t = scene(with(heave(), json!({"tolerance": 1e-3, "beads": 30}))).expect("valid");
        assert!(!t.adaptive_beads() && t.adaptive_steps());
        let t = scene(with(
            heave(),
            json!({"tolerance": 1e-3, "integrator": "paper"}),
        ))
        .expect("valid");
        assert!(t.adaptive_beads() && !t.adaptive_steps());
    }

    #[test]
    fn integrators_and_discretisations_name_themselves_as_a_spec_does() {
        for k in [IntegratorKind::Implicit, IntegratorKind::Paper] {
            assert_eq!(serde_json::to_value(k).ok(), Some(json!(k.name())));
        }
        for d in [Discretisation::Trapezoid, Discretisation::Paper] {
            assert_eq!(serde_json::to_value(d).ok(), Some(json!(d.name())));
        }
    }

    #[test]
    fn a_spec_from_new_is_the_minimal_spec() {
        let drive = DriveInput::Heave { amplitude: 0.1 };
        let parsed: SpecInput = serde_json::from_value(heave()).expect("the minimal spec");
        assert_eq!(parsed.drive, drive, "heave() is the spec below");
        assert_eq!(SpecInput::new(drive, parsed.sp.unwrap_or(f64::NAN)), parsed);
    }

    #[test]
    fn default_beads_is_120_times_1_plus_0_3_sp_within_100_and_1000() {
        for sp in [0.5f64, 1.0, 2.5, 7.0, 16.0, 20.0] {
            let want = (120.0 * (1.0 + 0.3 * sp)).ceil() as usize;
            assert_eq!(default_beads(sp), want.clamp(100, 1000), "Sp {sp}");
        }
        assert_eq!(default_beads(16.0), 696);
        assert_eq!(default_beads(25.0), 1000);
        assert_eq!(default_beads(500.0), 1000);
    }

    #[test]
    fn default_steps_keep_bdf2_out_of_its_non_asymptotic_range() {
        // 2000 below Sp 0.7; 3000 / Sp^4 rounded up to a hundred down to
        // Sp 0.7 (12500); never fewer than 200.
        assert_eq!(default_steps_per_cycle(0.69), STIFF_STEPS_PER_CYCLE);
        assert_eq!(default_steps_per_cycle(0.7), 12_500);
        assert_eq!(default_steps_per_cycle(1.0), 3000);
        assert_eq!(default_steps_per_cycle(2.0), DEFAULT_STEPS_PER_CYCLE);
        assert_eq!(default_steps_per_cycle(50.0), DEFAULT_STEPS_PER_CYCLE);
        // The step over the slowest mode's relaxation time, x, is at most
        // 0.5 from Sp 0.7 on, and at least 3.1 below it.
        let x = |sp: f64| 2.0 * PI * 238.0 / (sp.powi(4) * default_steps_per_cycle(sp) as f64);
        for k in 0..=40 {
            let sp = 0.7 + 0.05 * k as f64;
            assert!(x(sp) <= 0.5, "Sp {sp}: x = {}", x(sp));
        }
        for sp in [0.3, 0.5, 0.69] {
            assert!(x(sp) >= 3.1, "Sp {sp}: x = {}", x(sp));
        }
    }

    #[test]
    fn the_spec_as_run_reads_back_to_the_same_scene() {
        let specs = [
            heave(),
            with(
                heave(),
                json!({"drag_ratio": 2.0, "beads": 31, "steps_per_cycle": 123, "cycles": 7,
                       "tolerance": 1e-3, "start": "linear", "error_estimate": false,
                       "outputs": {"waveform": {"snapshots": 5},
                                   "time_series": {"samples_per_cycle": 3}}}),
            ),
            with(
                heave(),
                json!({"drive": {"kind": "torque", "amplitude": 2.5}}),
            ),
            with(
                heave(),
                json!({"drive": {"kind": "torque", "max_angle_deg": 40.0}}),
            ),
            with(
                heave(),
                json!({"integrator": "paper", "beads": 12, "mass": 1e-3}),
            ),
            with(heave(), json!({"discretisation": "paper"})),
            json!({"drive": {"kind": "heave", "amplitude": 0.1},
                   "physical": {"length_um": 50.0, "bending_rigidity_pn_um2": 0.066,
                                "frequency_hz": 1.0, "viscosity_mpa_s": 1.0,
                                "radius_nm": 4.0}}),
        ];
        for spec in specs {
            let s = scene(spec.clone()).expect("valid");
            let input = s.to_input();
            assert_eq!(Scene::from_input(&input).as_ref(), Ok(&s), "{spec}");
            // Through JSON too: the spec as run is what a user could send.
            let text = serde_json::to_string(&input).expect("json");
            assert_eq!(Scene::from_json(&text).as_ref(), Ok(&s), "{text}");
            // Every default written out.
            assert!(
                input.beads.is_some() && input.steps_per_cycle.is_some(),
                "{text}"
            );
            assert!(
                input.cycles.is_some() && input.tolerance.is_some(),
                "{text}"
            );
            assert!(input.integrator.is_some() && input.discretisation.is_some());
            assert_eq!(input.sp.is_some(), input.physical.is_none(), "{text}");
        }
    }

    #[test]
    fn derived_quantities_follow_the_units_and_the_discretisation() {
        let s = scene(with(
            heave(),
            json!({"sp": 2.0, "drag_ratio": 2.0, "beads": 11, "steps_per_cycle": 40}),
        ))
        .expect("valid");
        assert_eq!(s.omega(), 16.0);
        assert!((s.period() - 2.0 * PI / 16.0).abs() < 1e-15);
        assert!((s.dt() - s.period() / 40.0).abs() < 1e-16);
        assert!((s.link_length() - 0.1).abs() < 1e-15);
        // Trapezoid: A = k / dl, drag xi dl on interior beads, half at the ends.
        assert!((s.bending_constant() - 10.0).abs() < 1e-12);
        let (par, perp) = s.bead_drag();
        assert!((perp - 0.1).abs() < 1e-15 && (par - 0.05).abs() < 1e-15);
        assert_eq!(s.end_drag_factor(), 0.5);
        // Paper: A = (n - 1/2) k / L, drag xi L / n on every bead.
        let p = scene(with(
            heave(),
            json!({"sp": 2.0, "drag_ratio": 2.0, "beads": 11, "discretisation": "paper"}),
        ))
        .expect("valid");
        assert_eq!(p.bending_constant(), 10.5);
        let (par, perp) = p.bead_drag();
        assert!((perp - 1.0 / 11.0).abs() < 1e-15 && (par - 0.5 / 11.0).abs() < 1e-15);
        assert_eq!(p.end_drag_factor(), 1.0);
    }

    #[test]
    fn changed_copies_are_checked_and_change_only_their_fields() {
        let s = scene(with(
            heave(),
            json!({"beads": 30, "steps_per_cycle": 100,
                   "outputs": {"waveform": {"snapshots": 4}}}),
        ))
        .expect("valid");
        let r = s.with_resolution(41, 300).expect("in range");
        assert_eq!((r.beads(), r.steps_per_cycle()), (41, 300));
        let mut want = s.to_input();
        (want.beads, want.steps_per_cycle) = (Some(41), Some(300));
        assert_eq!(r.to_input(), want);
        for (beads, steps, field) in [
            (2, 100, "beads"),
            (MAX_BEADS + 1, 100, "beads"),
            (30, 3, "steps_per_cycle"),
        ] {
            let e = s.with_resolution(beads, steps).expect_err("out of range");
            assert_eq!(e.field, field, "{e}");
        }
        // The outputs are checked at the new resolution: 500 snapshots need
        // 500 steps, and allow at most 400 beads.
        let w = scene(with(
            heave(),
            json!({"beads": 100, "steps_per_cycle": 1000,
                   "outputs": {"waveform": {"snapshots": 500}}}),
        ))
        .expect("valid");
        assert_eq!(w.output_limits(), (500, MAX_WAVEFORM_POINTS / 500));
        for (beads, steps) in [(30, 200), (MAX_WAVEFORM_POINTS / 500 + 1, 1000)] {
            let e = w.with_resolution(beads, steps).expect_err("outputs");
            assert_eq!(e.field, "outputs.waveform.snapshots", "{e}");
        }
        assert_eq!(s.without_outputs().output_limits(), (1, MAX_BEADS));
        let t = s.with_tolerance(1e-6).expect("in range");
        assert_eq!(t.tolerance(), 1e-6);
        assert_eq!(t.with_tolerance(s.tolerance()), Ok(s.clone()));
        for bad in [0.0, -1.0, 1.5, f64::NAN] {
            assert_eq!(s.with_tolerance(bad).expect_err("bad").field, "tolerance");
        }
        let quiet = s.without_outputs().with_error_estimate(false);
        assert_eq!(quiet.outputs(), &OutputsRequest::default());
        assert!(!quiet.error_estimate() && s.error_estimate());
        let mut want = s.to_input();
        (want.outputs, want.error_estimate) = (Some(OutputsRequest::default()), Some(false));
        assert_eq!(quiet.to_input(), want);
    }
}
