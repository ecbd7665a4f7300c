//! Line and marker plots as self-contained SVG: linear or log axes, x-y
//! curves (waveforms), markers for simulated points, dashed theory lines.
//!
//! No fonts, scripts or styles beyond the generic `sans-serif` family, so a
//! plot renders the same in a browser, on GitHub and in `rsvg-convert`.
//! Every curve is a `<g class="series" data-name="...">` holding its
//! polyline and/or one `<circle>` per point, so a test can count a curve's
//! points ([`points_of`]); each error bar is one `<path class="error-bar">`.
//!
//! Invariants: every tick label of an axis has one format (plain decimals
//! with one count of decimals, or, for very small or large values, a
//! common power of ten moved into the axis label); an equal-aspect figure
//! takes the height its data need, so a flat shape does not float in empty
//! space; a figure with a message instead of data draws no axes.

use std::fmt::Write;

/// How an axis maps values to pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// Base 10; values <= 0 are left out.
    Log,
}

/// One axis: its label, scale and, optionally, a fixed range.
#[derive(Debug, Clone)]
pub struct Axis {
    pub label: String,
    pub scale: Scale,
    /// (low, high); `None` fits the data.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    pub fn linear(label: &str) -> Self {
        Axis {
            label: label.to_string(),
            scale: Scale::Linear,
            range: None,
        }
    }

    pub fn log(label: &str) -> Self {
        Axis {
            label: label.to_string(),
            scale: Scale::Log,
            range: None,
        }
    }

    /// Fixes the range.
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid line through the points.
    Line,
    /// A dashed line (theory).
    Dashed,
    /// Filled circles, no line (simulated points).
    Markers,
    /// Open circles, no line (points set apart, e.g. failed runs).
    OpenMarkers,
    /// A line with a filled circle at each point.
    LineMarkers,
}

/// One curve of a figure.
#[derive(Debug, Clone)]
pub struct Curve {
    pub name: String,
    /// An SVG colour (`#1f77b4`, `black`).
    pub color: String,
    pub style: Style,
    pub points: Vec<(f64, f64)>,
    /// Whether the curve has an entry in the legend.
    pub legend: bool,
    /// Half-widths of vertical error bars, one per point (y +- e); empty
    /// for none. A non-finite or non-positive one draws no bar.
    pub errors: Vec<f64>,
    /// Points drawn as larger hollow markers (set apart, e.g. a value
    /// reported raw), one flag per point; empty for none.
    pub hollow: Vec<bool>,
    /// The legend's words for the hollow markers.
    pub hollow_key: String,
}

impl Curve {
    pub fn new(
        name: &str,
        color: impl Into<String>,
        style: Style,
        points: Vec<(f64, f64)>,
    ) -> Self {
        Curve {
            name: name.to_string(),
            color: color.into(),
            style,
            points,
            legend: true,
            errors: Vec::new(),
            hollow: Vec::new(),
            hollow_key: String::new(),
        }
    }

    pub fn line(name: &str, color: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, color, Style::Line, points)
    }

    pub fn dashed(name: &str, color: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, color, Style::Dashed, points)
    }

    pub fn markers(name: &str, color: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, color, Style::Markers, points)
    }

    pub fn line_markers(name: &str, color: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, color, Style::LineMarkers, points)
    }

    /// Leaves the curve out of the legend.
    pub fn unlisted(mut self) -> Self {
        self.legend = false;
        self
    }

    /// Vertical error bars, one half-width per point.
    pub fn with_errors(mut self, errors: Vec<f64>) -> Self {
        self.errors = errors;
        self
    }

    /// The points flagged drawn as larger hollow markers, named `key` in
    /// the legend (when one is).
    pub fn with_hollow(mut self, hollow: Vec<bool>, key: &str) -> Self {
        self.hollow = hollow;
        self.hollow_key = key.to_string();
        self
    }

    fn is_hollow(&self, i: usize) -> bool {
        self.style == Style::OpenMarkers || self.hollow.get(i).copied().unwrap_or(false)
    }

    /// Pixel radius of point `i`'s marker.
    fn radius(&self, i: usize) -> f64 {
        if self.hollow.get(i).copied().unwrap_or(false) {
            HOLLOW_R
        } else {
            MARKER_R
        }
    }
}

/// A colour bar beside the plot: what a curve's colour means.
#[derive(Debug, Clone)]
pub struct ColorBar {
    pub label: String,
    /// Values at the bottom and top of the bar.
    pub range: (f64, f64),
    /// The colour at [0, 1] along the bar.
    pub color: fn(f64) -> String,
}

/// The viridis colour map (perceptually uniform, sequential, legible in
/// grey and to most colour-blind readers) at t in [0, 1].
pub fn viridis(t: f64) -> String {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 45, 123),
        (59, 82, 139),
        (44, 114, 142),
        (33, 145, 140),
        (40, 174, 128),
        (94, 201, 98),
        (173, 220, 48),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    format!(
        "#{:02x}{:02x}{:02x}",
        mix(a.0, b.0),
        mix(a.1, b.1),
        mix(a.2, b.2)
    )
}

/// A line of the old log-log plot: a line with markers.
pub struct Series {
    pub name: String,
    pub color: &'static str,
    pub points: Vec<(f64, f64)>,
}

/// A plot: title, two axes, curves, and optionally equal units on both axes
/// (for shapes; linear axes only).
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub curves: Vec<Curve>,
    pub equal_aspect: bool,
    pub colorbar: Option<ColorBar>,
    /// Drawn instead of the axes when set (nothing to plot).
    pub message: Option<String>,
}

const W: f64 = 800.0;
const H: f64 = 480.0;
const LEFT: f64 = 84.0;
const RIGHT: f64 = 250.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;

/// Escapes text for an SVG text node or attribute.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Decimals that show multiples of `step` exactly (0.5 -> 1, 2 -> 0).
fn decimals_for(step: f64) -> usize {
    // The small offset keeps 0.1 (stored as 0.09999...) at one decimal.
    (-(step.log10() + 1e-9).floor()).max(0.0) as usize
}

/// Tick labels of a linear axis in one format: plain decimals with one
/// count of decimals for the whole axis, the values divided by 10^e when
/// they are very small or large; returns the labels and e (0 if none).
fn linear_labels(values: &[f64], step: f64) -> (Vec<String>, i32) {
    let max = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let e = if max > 0.0 && !(1e-3..1e4).contains(&max) {
        max.log10().floor() as i32
    } else {
        0
    };
    let unit = 10f64.powi(e);
    let d = decimals_for(step / unit);
    let labels = values
        .iter()
        .map(|v| {
            let t = format!("{:.d$}", v / unit);
            // No "-0.0" beside "0.0".
            if t.trim_start_matches('-')
                .chars()
                .all(|c| c == '0' || c == '.')
            {
                t.trim_start_matches('-').to_string()
            } else {
                t
            }
        })
        .collect();
    (labels, e)
}

/// Tick labels of a log axis (values m 10^d) in one format: plain
/// decimals when every value is ordinary, else `me d` for all (`2e-5`, `1e0`).
fn log_labels(values: &[f64]) -> Vec<String> {
    let plain = values.iter().all(|v| (1e-3..1e4).contains(&v.abs()));
    values
        .iter()
        .map(|&v| {
            let d = v.log10().floor() as i32;
            if plain {
                format!("{v:.0$}", d.min(0).unsigned_abs() as usize)
            } else {
                format!("{}e{d}", (v / 10f64.powi(d)).round())
            }
        })
        .collect()
}

/// An axis label with the power of ten its tick labels were divided by:
/// `velocity (L per cycle)` becomes `velocity (1e-5 L per cycle)`.
fn scaled_label(label: &str, e: i32) -> String {
    if e == 0 {
        return label.to_string();
    }
    match label.rfind('(') {
        Some(i) if label.ends_with(')') => {
            let unit = &label[i + 1..label.len() - 1];
            let sep = if unit == "dimensionless" { ", " } else { " " };
            format!("{}(1e{e}{sep}{unit})", &label[..i])
        }
        _ => format!("{label} (1e{e})"),
    }
}

/// A "nice" linear step (1, 2 or 5 times a power of ten) giving about
/// `target` intervals over `span`.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = span / target;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let k = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    k * p
}

/// Maps one axis from data to [0, 1].
struct Mapping {
    scale: Scale,
    lo: f64,
    hi: f64,
}

impl Mapping {
    fn t(&self, v: f64) -> f64 {
        let f = |x: f64| match self.scale {
            Scale::Linear => x,
            Scale::Log => x.log10(),
        };
        (f(v) - f(self.lo)) / (f(self.hi) - f(self.lo))
    }

    /// Tick values (major ones labelled), their labels in one format,
    /// and the power of ten the labels were divided by.
    fn ticks(&self) -> (Vec<(f64, String, bool)>, i32) {
        match self.scale {
            Scale::Linear => self.linear_ticks(),
            Scale::Log => {
                let (a, b) = (self.lo.log10(), self.hi.log10());
                let span = b - a;
                // 1, 2 and 5 of each decade: equal steps of the log (0.3,
                // 0.4, 0.3), between which a reader can interpolate.
                let mults: &[f64] = if span <= 3.2 {
                    &[1.0, 2.0, 5.0]
                } else {
                    &[1.0]
                };
                let every = if span > 8.0 { 2 } else { 1 };
                let mut out = Vec::new();
                for d in (a.floor() as i32)..=(b.ceil() as i32) {
                    for m in 1..10 {
                        let v = m as f64 * 10f64.powi(d);
                        if v < self.lo * (1.0 - 1e-9) || v > self.hi * (1.0 + 1e-9) {
                            continue;
                        }
                        let major = mults.contains(&(m as f64)) && (m != 1 || d % every == 0);
                        out.push((v, major));
                    }
                }
                let majors: Vec<f64> = out.iter().filter(|t| t.1).map(|t| t.0).collect();
                // Less than a decade may hold one of 1, 2 and 5 or none:
                // the linear axis's 1-2-5 steps then, placed on the log.
                if majors.len() < 3 {
                    return self.linear_ticks();
                }
                let mut labels = log_labels(&majors).into_iter();
                (
                    out.into_iter()
                        .map(|(v, major)| {
                            let text = if major {
                                labels.next().unwrap_or_default()
                            } else {
                                String::new()
                            };
                            (v, text, major)
                        })
                        .collect(),
                    0,
                )
            }
        }
    }

    /// Ticks every 1, 2 or 5 times a power of ten (about six intervals),
    /// all labelled in one format, and the power of ten of the labels.
    fn linear_ticks(&self) -> (Vec<(f64, String, bool)>, i32) {
        let step = nice_step(self.hi - self.lo, 6.0);
        let first = (self.lo / step).ceil() as i64;
        let last = (self.hi / step).floor() as i64;
        let values: Vec<f64> = (first..=last)
            .map(|k| {
                let v = k as f64 * step;
                if v.abs() < 1e-12 * step {
                    0.0
                } else {
                    v
                }
            })
            .collect();
        let (labels, e) = linear_labels(&values, step);
        (
            values
                .into_iter()
                .zip(labels)
                .map(|(v, l)| (v, l, true))
                .collect(),
            e,
        )
    }
}

/// The range of an axis from the data, padded a little.
fn fit(axis: &Axis, values: &[f64]) -> (f64, f64) {
    if let Some(r) = axis.range {
        return r;
    }
    let vals: Vec<f64> = values
        .iter()
        .copied()
        .filter(|v| v.is_finite() && (axis.scale == Scale::Linear || *v > 0.0))
        .collect();
    let (mut lo, mut hi) = vals
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    if lo > hi {
        return match axis.scale {
            Scale::Linear => (0.0, 1.0),
            Scale::Log => (1.0, 10.0),
        };
    }
    match axis.scale {
        Scale::Linear => {
            if hi - lo <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
                let d = lo.abs().max(1.0) * 0.5;
                lo -= d;
                hi += d;
            }
            let pad = 0.04 * (hi - lo);
            (lo - pad, hi + pad)
        }
        Scale::Log => {
            if hi / lo < 1.0 + 1e-9 {
                lo /= 2.0;
                hi *= 2.0;
            }
            let pad = ((hi / lo).log10() * 0.04).max(0.02);
            (lo / 10f64.powf(pad), hi * 10f64.powf(pad))
        }
    }
}

/// Radius, px, of a marker.
const MARKER_R: f64 = 3.5;
/// Radius, px, of a point set apart ([`Curve::with_hollow`]): larger, with
/// a thick ring, so that it reads as hollow over a line.
const HOLLOW_R: f64 = 6.0;
/// How far, px, an error bar's cap reaches beyond its marker on each side,
/// so that a bar shorter than the marker still shows its caps.
const CAP_BEYOND: f64 = 3.0;

/// One marker; a set-apart one ([`HOLLOW_R`]) has the class `hollow`.
fn circle(s: &mut String, cx: f64, cy: f64, color: &str, open: bool, r: f64) {
    let fill = if open { "white" } else { color };
    let (class, width) = if r > MARKER_R {
        (r#" class="hollow""#, 2.5)
    } else {
        ("", 1.5)
    };
    let _ = writeln!(
        s,
        r##"<circle{class} cx="{cx:.1}" cy="{cy:.1}" r="{r}" fill="{fill}" stroke="{color}" stroke-width="{width}"/>"##
    );
}

impl Figure {
    pub fn new(title: &str, x: Axis, y: Axis) -> Self {
        Figure {
            title: title.to_string(),
            x,
            y,
            curves: Vec::new(),
            equal_aspect: false,
            colorbar: None,
            message: None,
        }
    }

    /// Adds a curve.
    pub fn curve(mut self, c: Curve) -> Self {
        self.curves.push(c);
        self
    }

    /// Equal units per pixel on both (linear) axes; the plot's height
    /// follows the data's aspect (within limits).
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    /// A colour bar in the right margin.
    pub fn colorbar(mut self, bar: ColorBar) -> Self {
        self.colorbar = Some(bar);
        self
    }

    /// Draws `text` instead of axes and curves.
    pub fn message(mut self, text: &str) -> Self {
        self.message = Some(text.to_string());
        self
    }

    /// The figure as an SVG document.
    pub fn render(&self) -> String {
        let pw = W - LEFT - RIGHT;
        if let Some(m) = &self.message {
            return format!(
                r##"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">
<rect width="{W}" height="{H}" fill="white"/>
<text x="{:.1}" y="24" text-anchor="middle" font-size="15">{}</text>
<text class="message" x="{:.1}" y="{:.1}" text-anchor="middle" font-size="16" fill="#555555">{}</text>
</svg>
"##,
                W / 2.0,
                escape(&self.title),
                W / 2.0,
                H / 2.0,
                escape(m)
            );
        }
        let xs: Vec<f64> = self
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .collect();
        // Error bars count towards the y range.
        let ys: Vec<f64> = self
            .curves
            .iter()
            .flat_map(|c| {
                c.points.iter().enumerate().flat_map(|(i, p)| {
                    let e = c
                        .errors
                        .get(i)
                        .copied()
                        .filter(|e| e.is_finite() && *e > 0.0);
                    [Some(p.1), e.map(|e| p.1 - e), e.map(|e| p.1 + e)]
                        .into_iter()
                        .flatten()
                })
            })
            .collect();
        let (mut x0, mut x1) = fit(&self.x, &xs);
        let (mut y0, mut y1) = fit(&self.y, &ys);
        let mut ph = H - TOP - BOTTOM;
        if self.equal_aspect && self.x.scale == Scale::Linear && self.y.scale == Scale::Linear {
            // The height the data ask for at the full width, within limits;
            // the range of whichever axis is then short of data grows.
            ph = (pw * (y1 - y0) / (x1 - x0)).clamp(110.0, 560.0);
            let ux = (x1 - x0) / pw;
            let uy = (y1 - y0) / ph;
            if ux > uy {
                let c = 0.5 * (y0 + y1);
                (y0, y1) = (c - 0.5 * ux * ph, c + 0.5 * ux * ph);
            } else {
                let c = 0.5 * (x0 + x1);
                (x0, x1) = (c - 0.5 * uy * pw, c + 0.5 * uy * pw);
            }
        }
        let h = TOP + ph + BOTTOM;
        let mx = Mapping {
            scale: self.x.scale,
            lo: x0,
            hi: x1,
        };
        let my = Mapping {
            scale: self.y.scale,
            lo: y0,
            hi: y1,
        };
        let px = |x: f64| LEFT + mx.t(x) * pw;
        let py = |y: f64| TOP + (1.0 - my.t(y)) * ph;
        let drawable = |p: &(f64, f64)| {
            p.0.is_finite()
                && p.1.is_finite()
                && (self.x.scale == Scale::Linear || p.0 > 0.0)
                && (self.y.scale == Scale::Linear || p.1 > 0.0)
        };
        let mut s = String::new();
        let _ = write!(
            s,
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{h}" viewBox="0 0 {W} {h}" font-family="sans-serif" font-size="12">
<rect width="{W}" height="{h}" fill="white"/>
<defs><clipPath id="plot-area"><rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}"/></clipPath></defs>
<text x="{:.1}" y="24" text-anchor="middle" font-size="15">{}</text>
"##,
            W / 2.0,
            escape(&self.title)
        );
        let (xticks, xe) = mx.ticks();
        for (v, text, major) in xticks {
            let x = px(v);
            let grid = if major { "#d8d8d8" } else { "#efefef" };
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="{grid}"/>"##,
                TOP + ph
            );
            if !text.is_empty() {
                let _ = writeln!(
                    s,
                    r##"<text class="tick-x" x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                    TOP + ph + 18.0,
                    escape(&text)
                );
            }
        }
        let (yticks, ye) = my.ticks();
        for (v, text, major) in yticks {
            let y = py(v);
            let grid = if major { "#d8d8d8" } else { "#efefef" };
            let _ = writeln!(
                s,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="{grid}"/>"##,
                LEFT + pw
            );
            if !text.is_empty() {
                let _ = writeln!(
                    s,
                    r##"<text class="tick-y" x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                    LEFT - 6.0,
                    y + 4.0,
                    escape(&text)
                );
            }
        }
        let _ = writeln!(
            s,
            r##"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>
<text class="label-x" x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>
<text class="label-y" x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"##,
            LEFT + pw / 2.0,
            h - 14.0,
            escape(&scaled_label(&self.x.label, xe)),
            TOP + ph / 2.0,
            TOP + ph / 2.0,
            escape(&scaled_label(&self.y.label, ye))
        );
        let mut listed = 0;
        for c in &self.curves {
            let shown: Vec<usize> = (0..c.points.len())
                .filter(|&i| drawable(&c.points[i]))
                .collect();
            let pts: Vec<(f64, f64)> = shown
                .iter()
                .map(|&i| (px(c.points[i].0), py(c.points[i].1)))
                .collect();
            let _ = writeln!(
                s,
                r##"<g class="series" data-name="{}" clip-path="url(#plot-area)">"##,
                escape(&c.name)
            );
            let line = matches!(c.style, Style::Line | Style::Dashed | Style::LineMarkers);
            if line && !pts.is_empty() {
                let path: Vec<String> = pts
                    .iter()
                    .map(|p| format!("{:.1},{:.1}", p.0, p.1))
                    .collect();
                let dash = if c.style == Style::Dashed {
                    r#" stroke-dasharray="7 4""#
                } else {
                    ""
                };
                let _ = writeln!(
                    s,
                    r##"<polyline points="{}" fill="none" stroke="{}" stroke-width="{}"{dash}/>"##,
                    path.join(" "),
                    c.color,
                    if c.style == Style::Line { 1.5 } else { 2.0 }
                );
            }
            if matches!(
                c.style,
                Style::Markers | Style::OpenMarkers | Style::LineMarkers
            ) {
                for (&i, &(cx, cy)) in shown.iter().zip(&pts) {
                    circle(&mut s, cx, cy, &c.color, c.is_hollow(i), c.radius(i));
                }
            }
            s.push_str("</g>\n");
            // Over the markers, caps wider than them: a bar shorter than
            // its marker still shows.
            let mut bars = 0;
            let mut within = 0;
            for (i, (p, e)) in c.points.iter().zip(&c.errors).enumerate() {
                if !(drawable(p) && e.is_finite() && *e > 0.0) {
                    continue;
                }
                let x = px(p.0);
                // On a log axis a bar reaching below zero stops at the edge.
                let lo = if self.y.scale == Scale::Log && p.1 - e <= 0.0 {
                    TOP + ph
                } else {
                    py(p.1 - e).min(TOP + ph)
                };
                let hi = py(p.1 + e).max(TOP);
                let r = c.radius(i);
                bars += 1;
                within += usize::from((lo - hi) / 2.0 <= r);
                let cap = r + CAP_BEYOND;
                let _ = writeln!(
                    s,
                    r##"<path class="error-bar" d="M{x:.1},{lo:.1}V{hi:.1}M{:.1},{lo:.1}H{:.1}M{:.1},{hi:.1}H{:.1}" stroke="{}" stroke-width="1.2" fill="none"/>"##,
                    x - cap,
                    x + cap,
                    x - cap,
                    x + cap,
                    c.color
                );
            }
            if c.legend {
                let ly = TOP + 14.0 + 20.0 * listed as f64;
                let lx = W - RIGHT + 14.0;
                let _ = write!(s, r##"<g class="legend">"##);
                match c.style {
                    Style::Markers | Style::OpenMarkers => {
                        let fill = if c.style == Style::OpenMarkers {
                            "white"
                        } else {
                            &c.color
                        };
                        let _ = write!(
                            s,
                            r##"<rect x="{:.1}" y="{:.1}" width="7" height="7" fill="{fill}" stroke="{}" stroke-width="1.5"/>"##,
                            lx + 7.5,
                            ly - 3.5,
                            c.color
                        );
                    }
                    _ => {
                        let dash = if c.style == Style::Dashed {
                            r#" stroke-dasharray="7 4""#
                        } else {
                            ""
                        };
                        let _ = write!(
                            s,
                            r##"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{}" stroke-width="2"{dash}/>"##,
                            lx + 22.0,
                            c.color
                        );
                    }
                }
                let _ = writeln!(
                    s,
                    r##"<text x="{}" y="{}">{}</text></g>"##,
                    lx + 28.0,
                    ly + 4.0,
                    escape(&c.name)
                );
                listed += 1;
                let mut note = |s: &mut String, text: &str| {
                    let _ = writeln!(
                        s,
                        r##"<text class="key-note" x="{}" y="{}" fill="#555555">{}</text>"##,
                        lx + 28.0,
                        TOP + 14.0 + 20.0 * listed as f64 + 4.0,
                        escape(text)
                    );
                    listed += 1;
                };
                if bars > 0 {
                    note(&mut s, "bars: estimated error");
                }
                if within > 0 && within < bars {
                    note(&mut s, &format!("{within} of {bars} points:"));
                }
                if within > 0 {
                    note(&mut s, "error smaller than the marker");
                }
                let hollow = (0..c.points.len())
                    .filter(|&i| c.radius(i) > MARKER_R)
                    .count();
                if hollow > 0 && !c.hollow_key.is_empty() {
                    let ly = TOP + 14.0 + 20.0 * listed as f64;
                    let _ = writeln!(
                        s,
                        r##"<g class="legend hollow-key"><circle cx="{:.1}" cy="{ly:.1}" r="{HOLLOW_R}" fill="white" stroke="{}" stroke-width="2.5"/><text x="{}" y="{}">{}</text></g>"##,
                        lx + 11.0,
                        c.color,
                        lx + 28.0,
                        ly + 4.0,
                        escape(&c.hollow_key)
                    );
                    listed += 1;
                }
            }
        }
        if let Some(bar) = &self.colorbar {
            colorbar(
                &mut s,
                bar,
                TOP + 20.0 * listed as f64,
                ph - 20.0 * listed as f64,
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

/// A vertical colour bar in the right margin, from `top` over `height`
/// (at least 100 px), labelled at both ends and the middle.
fn colorbar(s: &mut String, bar: &ColorBar, top: f64, height: f64) {
    let height = height.max(100.0);
    let x = W - RIGHT + 24.0;
    let _ = writeln!(
        s,
        r##"<g class="colorbar"><defs><linearGradient id="colorbar-gradient" x1="0" y1="1" x2="0" y2="0">"##
    );
    for k in 0..=10 {
        let t = k as f64 / 10.0;
        let _ = writeln!(
            s,
            r##"<stop offset="{t:.1}" stop-color="{}"/>"##,
            (bar.color)(t)
        );
    }
    let _ = writeln!(
        s,
        r##"</linearGradient></defs><rect x="{x}" y="{top:.1}" width="16" height="{height:.1}" fill="url(#colorbar-gradient)" stroke="black" stroke-width="0.5"/>"##
    );
    let (lo, hi) = bar.range;
    let vals = [lo, 0.5 * (lo + hi), hi];
    let (labels, e) = linear_labels(&vals, (hi - lo).abs() / 2.0);
    for (k, text) in labels.iter().enumerate() {
        let y = top + height * (1.0 - k as f64 / 2.0);
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="black"/><text x="{:.1}" y="{:.1}">{}</text>"##,
            x + 16.0,
            x + 20.0,
            x + 23.0,
            y + 4.0,
            escape(text)
        );
    }
    let ly = top + height / 2.0;
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="{ly:.1}" text-anchor="middle" transform="rotate(-90 {:.1} {ly:.1})">{}</text></g>"##,
        x + 62.0,
        x + 62.0,
        escape(&scaled_label(&bar.label, e))
    );
}

/// Renders the series on log-log axes with a legend (lines with markers).
pub fn loglog(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    series
        .iter()
        .fold(
            Figure::new(title, Axis::log(x_label), Axis::log(y_label)),
            |f, s| f.curve(Curve::line_markers(&s.name, s.color, s.points.clone())),
        )
        .render()
}

/// Number of points drawn for the curve `name` of an SVG made here: the
/// circles of a marker curve, else the vertices of its polyline.
pub fn points_of(svg: &str, name: &str) -> Option<usize> {
    let start = format!(r#"<g class="series" data-name="{}""#, escape(name));
    let body = &svg[svg.find(&start)?..];
    let body = &body[..body.find("</g>")?];
    let circles = body.matches("<circle").count();
    if circles > 0 {
        return Some(circles);
    }
    let p = body.find(r#"points=""#)? + 8;
    let rest = &body[p..];
    Some(rest[..rest.find('"')?].split_whitespace().count())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_has_every_series_and_point() {
        let s = loglog(
            "t",
            "x",
            "y",
            &[Series {
                name: "a".into(),
                color: "red",
                points: vec![(0.01, 1e-3), (0.1, 1e-4), (1.0, 1e-5)],
            }],
        );
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert_eq!(s.matches("<circle").count(), 3);
        assert!(s.contains(">a</text>") && s.contains("1e-5"));
        assert_eq!(points_of(&s, "a"), Some(3));
    }

    #[test]
    fn linear_axes_have_nice_ticks_and_escape_text() {
        let f = Figure::new("x < y & z", Axis::linear("s"), Axis::linear("y"))
            .curve(Curve::line(
                "shape",
                "black",
                vec![(0.0, -0.01), (0.5, 0.0), (1.0, 0.01)],
            ))
            .curve(Curve::markers("pts", "red", vec![(0.2, 0.005)]))
            .curve(Curve::dashed("theory", "blue", vec![(0.0, 0.0), (1.0, 0.0)]).unlisted());
        let s = f.render();
        assert!(s.contains("x &lt; y &amp; z"));
        assert!(
            s.contains(">0.4</text>") && s.contains(">0.005</text>"),
            "{s}"
        );
        assert_eq!(points_of(&s, "shape"), Some(3));
        assert_eq!(points_of(&s, "pts"), Some(1));
        assert!(s.contains("stroke-dasharray"));
        assert!(!s.contains(">theory</text>"));
    }

    #[test]
    fn log_axis_skips_non_positive_points_and_equal_aspect_keeps_units() {
        let s = Figure::new("t", Axis::log("x"), Axis::log("y"))
            .curve(Curve::markers("m", "red", vec![(1.0, -1.0), (2.0, 3.0)]))
            .render();
        assert_eq!(points_of(&s, "m"), Some(1));
        let f = Figure::new("t", Axis::linear("x"), Axis::linear("y"))
            .curve(Curve::line("l", "k", vec![(0.0, 0.0), (1.0, 0.1)]))
            .equal_aspect();
        let svg = f.render();
        // The y range grows to match x's units per pixel: ticks reach +-0.2.
        assert!(svg.contains(">0.2</text>"), "{svg}");
    }

    /// The labels of the x ticks of a figure, in order.
    fn x_labels(svg: &str) -> Vec<String> {
        svg.split(r#"<text class="tick-x""#)
            .skip(1)
            .filter_map(|t| Some(t.split_once('>')?.1.split_once('<')?.0.to_string()))
            .collect()
    }

    /// Log ticks at 1, 2 and 5 of each decade (never 3, which breaks the
    /// steps); less than a decade gets the linear 1-2-5 steps; a linear
    /// axis steps by 1, 2 or 5 times a power of ten.
    #[test]
    fn ticks_step_by_one_two_five() {
        let fig = |axis: Axis, lo: f64, hi: f64| {
            Figure::new("t", axis, Axis::linear("y"))
                .curve(Curve::markers("m", "red", vec![(lo, 1.0), (hi, 2.0)]))
                .render()
        };
        assert_eq!(
            x_labels(&fig(Axis::log("x"), 1.0, 12.0)),
            ["1", "2", "5", "10"]
        );
        assert_eq!(
            x_labels(&fig(Axis::log("x"), 0.01, 3.0)),
            ["0.01", "0.02", "0.05", "0.1", "0.2", "0.5", "1", "2"]
        );
        assert_eq!(
            x_labels(&fig(Axis::log("x"), 20.0, 80.0)),
            ["20", "30", "40", "50", "60", "70", "80"]
        );
        assert_eq!(
            x_labels(&fig(Axis::linear("x"), 1.0, 12.0)),
            ["2", "4", "6", "8", "10", "12"]
        );
        for labels in [
            x_labels(&fig(Axis::linear("x"), 2.0, 5.0)),
            x_labels(&fig(Axis::linear("x"), 0.0, 0.7)),
        ] {
            let v: Vec<f64> = labels.iter().filter_map(|l| l.parse().ok()).collect();
            let step = v[1] - v[0];
            let m = step / 10f64.powf(step.log10().floor());
            assert!(
                [1.0, 2.0, 5.0].iter().any(|k| (m - k).abs() < 1e-9),
                "{labels:?}"
            );
            assert!(v.windows(2).all(|w| ((w[1] - w[0]) - step).abs() < 1e-9));
        }
    }

    /// Error bars are drawn over the markers, caps wider than the marker;
    /// the key says where the error is smaller than the marker; a point
    /// set apart is a larger hollow circle, with its key.
    #[test]
    fn error_bars_show_over_their_markers() {
        let points = vec![(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)];
        let render = |errors: Vec<f64>, hollow: Vec<bool>| {
            Figure::new("t", Axis::linear("x"), Axis::linear("y"))
                .curve(
                    Curve::line_markers("sim", "red", points.clone())
                        .with_errors(errors)
                        .with_hollow(hollow, "raw"),
                )
                .render()
        };
        let tiny = render(vec![1e-4; 3], vec![false, true, false]);
        let bars: Vec<&str> = tiny.split(r#"<path class="error-bar""#).skip(1).collect();
        assert_eq!(bars.len(), 3);
        let series = tiny.find(r#"<g class="series""#).unwrap_or(0);
        let markers_end = tiny[series..].find("</g>").map(|e| series + e);
        assert!(markers_end.is_some() && tiny.find(r#"class="error-bar""#) > markers_end);
        for (bar, r) in bars.iter().zip([MARKER_R, HOLLOW_R, MARKER_R]) {
            // d="Mx,loVhiMx0,loHx1...": the cap's half-width.
            let d = bar.split('"').nth(1).unwrap_or_default();
            let nums: Vec<f64> = d
                .split(|c: char| c.is_ascii_alphabetic() || c == ',')
                .filter_map(|t| t.parse().ok())
                .collect();
            assert!(
                (nums[0] - nums[3]) > r,
                "{d}: caps beyond the marker of radius {r}"
            );
        }
        assert!(
            tiny.contains(">error smaller than the marker</text>"),
            "{tiny}"
        );
        assert!(!tiny.contains("of 3 points"));
        assert_eq!(tiny.matches(r#"<circle class="hollow""#).count(), 1);
        assert!(tiny.contains("hollow-key") && tiny.contains(">raw</text>"));
        let some = render(vec![1e-4, 0.5, 1e-4], vec![]);
        assert!(some.contains(">2 of 3 points:</text>"), "{some}");
        let large = render(vec![0.5; 3], vec![]);
        assert!(large.contains(">bars: estimated error</text>"));
        assert!(!large.contains("smaller than the marker") && !large.contains("hollow"));
    }

    #[test]
    fn tick_labels_of_an_axis_share_one_format() {
        let (labels, e) = linear_labels(&[-2e-5, -1.5e-5, -1e-5, -5e-6, 0.0], 5e-6);
        assert_eq!(e, -5);
        assert_eq!(labels, ["-2.0", "-1.5", "-1.0", "-0.5", "0.0"]);
        assert_eq!(
            scaled_label("velocity (L per cycle)", e),
            "velocity (1e-5 L per cycle)"
        );
        assert_eq!(log_labels(&[1e-5, 1e-4, 1e-3]), ["1e-5", "1e-4", "1e-3"]);
        assert_eq!(log_labels(&[0.5, 1.0, 20.0]), ["0.5", "1", "20"]);
        let m = Figure::new("t", Axis::linear("x"), Axis::linear("y"))
            .message("nothing")
            .render();
        assert!(m.contains(">nothing</text>") && !m.contains("class=\"series\""));
    }
}
