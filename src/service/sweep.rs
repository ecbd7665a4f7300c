//! Sweeps: the cartesian product of varied spec fields, each point a job.

use crate::sim::model::{object, DriveInput, HydrodynamicsInput, HydrodynamicsModel};
use crate::sim::{Scene, SpecError, SpecInput};
use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
use serde::{Deserialize, Deserializer, Serialize};
use thiserror::Error;

/// Why a sweep could not be expanded: too many points in all, or one
/// field (of the ranges or of a point's spec) that broke a rule.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SweepError {
    #[error("vary: the sweep has {total} points; at most {max} are allowed")]
    TooManyPoints { total: usize, max: usize },
    #[error(transparent)]
    Spec(#[from] SpecError),
}

impl SweepError {
    /// The field at fault: `vary` for the count, else the spec's.
    pub fn field(&self) -> &str {
        match self {
            SweepError::TooManyPoints { .. } => "vary",
            SweepError::Spec(e) => &e.field,
        }
    }

    /// The message without the field, as the API shows it.
    pub fn message(&self) -> String {
        match self {
            SweepError::TooManyPoints { total, max } => {
                format!("the sweep has {total} points; at most {max} are allowed")
            }
            SweepError::Spec(e) => e.message.clone(),
        }
    }
}

/// A sweep as a user writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepInput {
    #[serde(deserialize_with = "object")]
    pub base: SpecInput,
    #[serde(deserialize_with = "object")]
    pub vary: VaryInput,
}

/// The fields a sweep may vary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct VaryInput {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sp: Option<RangeInput>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<RangeInput>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angle_deg: Option<RangeInput>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_ratio: Option<RangeInput>,
    /// The RPY beads' radius a / L, over a base with
    /// `"hydrodynamics": {"model": "rpy"}`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<RangeInput>,
}

/// A list of values, or `steps` values from `from` to `to`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RangeInput {
    List(Vec<f64>),
    Span(Span),
}

/// `steps` values from `from` to `to`, evenly spaced on `scale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Span {
    pub from: f64,
    pub to: f64,
    pub steps: usize,
    #[serde(default)]
    pub scale: Scale,
}

/// Read by the JSON type it is, not as serde's untagged enum, whose every
/// failure reads "did not match any variant of untagged enum RangeInput":
/// a list's or a span's own error names its field (`vary.sp.steps`).
impl<'de> Deserialize<'de> for RangeInput {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(RangeVisitor)
    }
}

struct RangeVisitor;

impl<'de> serde::de::Visitor<'de> for RangeVisitor {
    type Value = RangeInput;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(
            "a range: a list of numbers, or an object {\"from\", \"to\", \"steps\", \"scale\"}",
        )
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<RangeInput, A::Error> {
        Vec::deserialize(SeqAccessDeserializer::new(seq)).map(RangeInput::List)
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<RangeInput, A::Error> {
        Span::deserialize(MapAccessDeserializer::new(map)).map(RangeInput::Span)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    #[default]
    Linear,
    Log,
}

impl RangeInput {
    fn values(&self, field: &str, max: usize) -> Result<Vec<f64>, SpecError> {
        let v = match self {
            RangeInput::List(v) => v.clone(),
            RangeInput::Span(Span {
                from,
                to,
                steps,
                scale,
            }) => {
                if *steps == 0 || *steps > max {
                    return Err(SpecError::new(
                        &format!("{field}.steps"),
                        format!("must be between 1 and {max}; got {steps}"),
                    ));
                }
                if *scale == Scale::Log && (*from <= 0.0 || *to <= 0.0) {
                    return Err(SpecError::new(
                        field,
                        "a log range needs from > 0 and to > 0",
                    ));
                }
                (0..*steps)
                    .map(|k| {
                        let f = if *steps == 1 {
                            0.0
                        } else {
                            k as f64 / (*steps - 1) as f64
                        };
                        let v = match scale {
                            Scale::Linear => from + f * (to - from),
                            Scale::Log => (from.ln() + f * (to.ln() - from.ln())).exp(),
                        };
                        round_significant(v)
                    })
                    .collect()
            }
        };
        if v.is_empty() || v.len() > max {
            return Err(SpecError::new(
                field,
                format!("must have between 1 and {max} values; got {}", v.len()),
            ));
        }
        Ok(v)
    }
}

/// Rounds to 12 significant digits, so that a log range from 1 to 16 gives
/// 4 and not 3.999999999999999.
fn round_significant(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// One expanded point: its spec and the values it varies.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub spec: SpecInput,
    pub scene: Scene,
}

/// Sets a point's drive amplitude or end angle. A torque's range replaces
/// the base's value of the same field only: varying `amplitude` over a base
/// that sets `max_angle_deg` (or the reverse) is refused, naming both, as
/// the points would otherwise silently drop the base's way of setting it.
fn set_drive(
    spec: &mut SpecInput,
    amplitude: Option<f64>,
    angle: Option<f64>,
) -> Result<(), SpecError> {
    match (&mut spec.drive, amplitude, angle) {
        (_, None, None) => {}
        (DriveInput::Heave { amplitude: a }, Some(v), None) => *a = v,
        (DriveInput::Heave { .. }, _, Some(_)) => {
            return Err(SpecError::new(
                "vary.max_angle_deg",
                "only for a torque drive",
            ))
        }
        (DriveInput::Torque { .. }, Some(_), Some(_)) => {
            return Err(SpecError::new(
                "vary",
                "vary either amplitude or max_angle_deg of a torque, not both",
            ))
        }
        (
            DriveInput::Torque {
                max_angle_deg: Some(_),
                ..
            },
            Some(_),
            None,
        ) => return Err(mixed_torque("amplitude", "max_angle_deg")),
        (
            DriveInput::Torque {
                amplitude: Some(_), ..
            },
            None,
            Some(_),
        ) => return Err(mixed_torque("max_angle_deg", "amplitude")),
        (
            DriveInput::Torque {
                amplitude: a,
                max_angle_deg: m,
            },
            amp,
            ang,
        ) => {
            *a = amp;
            *m = ang;
        }
    }
    Ok(())
}

/// A torque sweep that varies one way of setting the torque (`varied`)
/// over a base that gives the other (`given`).
fn mixed_torque(varied: &str, given: &str) -> SpecError {
    SpecError::new(
        &format!("vary.{varied}"),
        format!(
            "cannot vary the torque's {varied} over a base that sets the torque by \
             base.drive.{given}: give base.drive.{varied} instead of base.drive.{given}, \
             or vary {given}"
        ),
    )
}

/// Sets an RPY point's radius. The base must ask for RPY by itself: a
/// radius says nothing of local drag, whose thickness is its drag ratio.
fn set_radius(spec: &mut SpecInput, radius: Option<f64>) -> Result<(), SpecError> {
    let Some(a) = radius else {
        return Ok(());
    };
    match &mut spec.hydrodynamics {
        Some(HydrodynamicsInput {
            model: HydrodynamicsModel::Rpy,
            radius,
        }) if spec.physical.is_none() => {
            *radius = Some(a);
            Ok(())
        }
        Some(HydrodynamicsInput {
            model: HydrodynamicsModel::Rpy,
            ..
        }) => Err(SpecError::new(
            "vary.radius",
            "a sweep cannot vary a base in physical units (physical.radius_nm sets the radius): give sp and hydrodynamics.radius in place of physical",
        )),
        _ => Err(SpecError::new(
            "vary.radius",
            "only for the RPY model: give base.hydrodynamics {\"model\": \"rpy\"}",
        )),
    }
}

/// Renames a point's validation error so it names the sweep's field.
fn locate(e: SpecError, vary: &VaryInput) -> SpecError {
    let varied = match e.field.as_str() {
        "sp" => vary.sp.is_some(),
        "drag_ratio" => vary.drag_ratio.is_some(),
        "drive.amplitude" => vary.amplitude.is_some(),
        "drive.max_angle_deg" => vary.max_angle_deg.is_some(),
        "hydrodynamics.radius" => vary.radius.is_some(),
        _ => false,
    };
    let field = if varied {
        let name = e.field.rsplit('.').next().unwrap_or(&e.field);
        format!("vary.{name}")
    } else {
        format!("base.{}", e.field)
    };
    SpecError::new(&field, e.message)
}

/// Expands a sweep into validated points (at most `max_points`), in the
/// order sp, amplitude, max_angle_deg, drag_ratio, radius (the last varies
/// fastest).
pub fn expand(input: &SweepInput, max_points: usize) -> Result<Vec<Point>, SweepError> {
    let v = &input.vary;
    let list = |r: &Option<RangeInput>, f: &str| -> Result<Vec<Option<f64>>, SpecError> {
        match r {
            Some(r) => Ok(r.values(f, max_points)?.into_iter().map(Some).collect()),
            None => Ok(vec![None]),
        }
    };
    let sps = list(&v.sp, "vary.sp")?;
    let amps = list(&v.amplitude, "vary.amplitude")?;
    let angles = list(&v.max_angle_deg, "vary.max_angle_deg")?;
    let ratios = list(&v.drag_ratio, "vary.drag_ratio")?;
    let radii = list(&v.radius, "vary.radius")?;
    if v == &VaryInput::default() {
        return Err(SpecError::new("vary", "must vary at least one field").into());
    }
    let total = sps.len() * amps.len() * angles.len() * ratios.len() * radii.len();
    if total > max_points {
        return Err(SweepError::TooManyPoints {
            total,
            max: max_points,
        });
    }
    let mut points = Vec::with_capacity(total);
    for sp in &sps {
        for amp in &amps {
            for angle in &angles {
                for ratio in &ratios {
                    for radius in &radii {
                        points.push(point(input, [*sp, *amp, *angle, *ratio, *radius])?);
                    }
                }
            }
        }
    }
    Ok(points)
}

/// One point of a sweep: the base with the values of `sp`, `amplitude`,
/// `max_angle_deg`, `drag_ratio` and `radius` that it varies, validated.
fn point(input: &SweepInput, values: [Option<f64>; 5]) -> Result<Point, SweepError> {
    let [sp, amp, angle, ratio, radius] = values;
    let mut spec = input.base.clone();
    if let Some(s) = sp {
        if spec.physical.is_some() {
            return Err(SpecError::new(
                "vary.sp",
                "a sweep cannot vary a base in physical units (physical sets Sp): give sp (and drag_ratio) in place of physical",
            )
            .into());
        }
        spec.sp = Some(s);
    }
    if let Some(r) = ratio {
        spec.drag_ratio = Some(r);
    }
    set_drive(&mut spec, amp, angle)?;
    set_radius(&mut spec, radius)?;
    let scene = Scene::from_input(&spec).map_err(|e| locate(e, &input.vary))?;
    Ok(Point { spec, scene })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(v: serde_json::Value) -> SweepInput {
        serde_json::from_value(v).expect("sweep json")
    }

    #[test]
    fn cartesian_product_in_order() {
        let s = sweep(serde_json::json!({
            "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0},
            "vary": {"sp": [2.0, 4.0], "drag_ratio": {"from": 1.0, "to": 2.0, "steps": 3}}
        }));
        let p = expand(&s, 100).expect("valid");
        assert_eq!(p.len(), 6);
        assert_eq!(p[0].scene.sp(), 2.0);
        assert_eq!(p[1].scene.drag_ratio(), 1.5);
        assert_eq!(p[5].scene.sp(), 4.0);
        assert_eq!(p[5].scene.drag_ratio(), 2.0);
    }

    #[test]
    fn log_span_hits_both_ends() {
        let r = RangeInput::Span(Span {
            from: 1.0,
            to: 16.0,
            steps: 5,
            scale: Scale::Log,
        });
        let v = r.values("vary.sp", 10).expect("valid");
        assert!(
            (v[0] - 1.0).abs() < 1e-12 && (v[2] - 4.0).abs() < 1e-12 && (v[4] - 16.0).abs() < 1e-12,
            "{v:?}"
        );
    }

    #[test]
    fn errors_name_the_sweep_field() {
        let s = sweep(serde_json::json!({
            "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0},
            "vary": {"amplitude": [0.1, -0.2]}
        }));
        assert_eq!(expand(&s, 100).unwrap_err().field(), "vary.amplitude");
        let s = sweep(serde_json::json!({
            "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 1},
            "vary": {"sp": [1.0]}
        }));
        assert_eq!(expand(&s, 100).unwrap_err().field(), "base.beads");
        let s = sweep(serde_json::json!({
            "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0},
            "vary": {"sp": {"from": 1, "to": 2, "steps": 50}}
        }));
        assert_eq!(expand(&s, 10).unwrap_err().field(), "vary.sp.steps");
        let s = sweep(serde_json::json!({
            "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0}, "vary": {}
        }));
        assert_eq!(expand(&s, 10).unwrap_err().field(), "vary");
    }

    #[test]
    fn too_many_points_is_its_own_error() {
        let s = sweep(serde_json::json!({
            "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0},
            "vary": {"sp": [1.0, 2.0, 3.0], "drag_ratio": [1.0, 2.0]}
        }));
        assert_eq!(
            expand(&s, 5).unwrap_err(),
            SweepError::TooManyPoints { total: 6, max: 5 }
        );
        assert_eq!(expand(&s, 6).map(|p| p.len()), Ok(6));
    }

    /// A torque range replaces only the base's own way of giving the
    /// torque: the other is refused, naming both fields.
    #[test]
    fn a_torque_varies_the_field_its_base_gives() {
        let torque = |drive: serde_json::Value, vary: serde_json::Value| {
            sweep(serde_json::json!({"base": {"drive": drive, "sp": 4.0}, "vary": vary}))
        };
        let cases = [
            (
                serde_json::json!({"kind": "torque", "max_angle_deg": 60.0}),
                serde_json::json!({"amplitude": [1.0, 2.0]}),
                "vary.amplitude",
                "base.drive.max_angle_deg",
            ),
            (
                serde_json::json!({"kind": "torque", "amplitude": 1.0}),
                serde_json::json!({"max_angle_deg": [30.0]}),
                "vary.max_angle_deg",
                "base.drive.amplitude",
            ),
        ];
        for (drive, vary, field, given) in cases {
            let e = expand(&torque(drive, vary), 10).unwrap_err();
            assert_eq!(e.field(), field);
            assert!(e.message().contains(given), "{}", e.message());
        }
        let b = expand(
            &torque(
                serde_json::json!({"kind": "torque", "amplitude": 1.0}),
                serde_json::json!({"amplitude": [2.0]}),
            ),
            10,
        )
        .expect("valid");
        assert_eq!(
            b[0].scene.drive(),
            crate::sim::model::Drive::Torque { amplitude: 2.0 }
        );
    }

    /// What a sweep is, said in its errors: no internal type name, the
    /// range's own field named, and no object read from an array.
    #[test]
    fn a_malformed_sweep_is_said_in_its_own_terms() {
        let base = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4}"#;
        let cases = [
            (
                format!(
                    r#"{{"base": {base}, "vary": {{"sp": {{"from": 1, "to": 2, "steps": 2.5}}}}}}"#
                ),
                "vary.sp.steps",
                "expected a whole number >= 0",
            ),
            (
                format!(r#"{{"base": {base}, "vary": {{"sp": "1 to 2"}}}}"#),
                "vary.sp",
                "expected a range: a list of numbers, or an object",
            ),
            (
                format!(r#"{{"base": {base}, "vary": {{"sp": [1, "two"]}}}}"#),
                "vary.sp[1]",
                "expected a number",
            ),
            (
                format!(
                    r#"{{"base": {base}, "vary": {{"sp": {{"from": 1, "to": 2, "steps": 2, "scales": "log"}}}}}}"#
                ),
                "vary.sp.scales",
                "unknown field",
            ),
            (
                format!(r#"{{"base": [{base}], "vary": {{"sp": [1]}}}}"#),
                "base",
                "must be a JSON object; got an array",
            ),
            (
                format!(r#"{{"base": {base}, "vary": [[1]]}}"#),
                "vary",
                "must be a JSON object; got an array",
            ),
            (
                format!(r#"[{base}, {{"sp": [1]}}]"#),
                "",
                "must be a JSON object; got an array",
            ),
        ];
        for (text, path, words) in cases {
            let e = crate::sim::model::parse_json::<SweepInput>(text.as_bytes()).expect_err(&text);
            assert_eq!(e.path, path, "{text}");
            let message = e.message();
            assert!(message.contains(words), "{text}: {message}");
            for internal in ["RangeInput", "untagged", "usize", "f64", "struct"] {
                assert!(!message.contains(internal), "{text}: {message}");
            }
        }
        let ok = format!(
            r#"{{"base": {base}, "vary": {{"sp": {{"from": 1, "to": 2, "steps": 2, "scale": "log"}}, "drag_ratio": [1, 2]}}}}"#
        );
        let s = crate::sim::model::parse_json::<SweepInput>(ok.as_bytes()).expect("valid");
        assert_eq!(expand(&s, 10).map(|p| p.len()), Ok(4));
    }

    /// `vary.radius` sets an RPY base's radius, point by point; over a
    /// local base, or against `drag_ratio`, it is refused naming the field.
    #[test]
    fn a_radius_sweep_is_rpy_only() {
        let rpy = serde_json::json!({"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0,
            "hydrodynamics": {"model": "rpy", "radius": 0.03}});
        let s = sweep(serde_json::json!({"base": rpy, "vary": {"radius": [0.01, 0.05]}}));
        let p = expand(&s, 10).expect("valid");
        assert_eq!(
            p[1].scene.hydrodynamics(),
            crate::sim::model::Hydrodynamics::Rpy { radius: 0.05 }
        );
        let s = sweep(serde_json::json!({"base": rpy, "vary": {"radius": [0.01, 0.5]}}));
        assert_eq!(expand(&s, 10).unwrap_err().field(), "vary.radius");
        let s = sweep(serde_json::json!({"base": rpy, "vary": {"drag_ratio": [1.5]}}));
        assert_eq!(expand(&s, 10).unwrap_err().field(), "vary.drag_ratio");
        let s = sweep(serde_json::json!({
            "base": {"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0},
            "vary": {"radius": [0.01]}
        }));
        let e = expand(&s, 10).unwrap_err();
        assert_eq!(e.field(), "vary.radius");
        assert!(e.message().contains("rpy"), "{}", e.message());
    }

    #[test]
    fn torque_angle_sweep_sets_the_angle() {
        let s = sweep(serde_json::json!({
            "base": {"drive": {"kind": "torque", "max_angle_deg": 60.0}, "sp": 4.0},
            "vary": {"max_angle_deg": [30.0, 45.0]}
        }));
        let p = expand(&s, 10).expect("valid");
        assert_eq!(
            p[1].scene.drive(),
            crate::sim::model::Drive::TorqueAngle {
                max_angle_deg: 45.0
            }
        );
    }
}
