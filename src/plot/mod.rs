//! Line and marker plots as self-contained SVG: linear or log axes, x-y
//! curves (waveforms), markers for simulated points, dashed theory lines.
//!
//! No fonts, scripts or styles beyond the generic `sans-serif` family, so a
//! plot renders the same in a browser, on GitHub and in `rsvg-convert`.
//! Every curve is a `<g class="series" data-name="...">` holding its
//! polyline and/or one `<circle>` per point, so a test can count a curve's
//! points ([`points_of`]).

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
    pub color: &'static str,
    pub style: Style,
    pub points: Vec<(f64, f64)>,
    /// Whether the curve has an entry in the legend.
    pub legend: bool,
}

impl Curve {
    pub fn new(name: &str, color: &'static str, style: Style, points: Vec<(f64, f64)>) -> Self {
        Curve {
            name: name.to_string(),
            color,
            style,
            points,
            legend: true,
        }
    }

    pub fn line(name: &str, color: &'static str, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, color, Style::Line, points)
    }

    pub fn dashed(name: &str, color: &'static str, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, color, Style::Dashed, points)
    }

    pub fn markers(name: &str, color: &'static str, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, color, Style::Markers, points)
    }

    pub fn line_markers(name: &str, color: &'static str, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, color, Style::LineMarkers, points)
    }

    /// Leaves the curve out of the legend.
    pub fn unlisted(mut self) -> Self {
        self.legend = false;
        self
    }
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

/// A tick label: plain decimals for ordinary magnitudes, else 1eN.
fn label(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10();
    if !(-3.0..4.0).contains(&mag) {
        let e = mag.round();
        if (v.abs() / 10f64.powf(e) - 1.0).abs() < 1e-9 {
            return format!("{}1e{}", if v < 0.0 { "-" } else { "" }, e as i32);
        }
        return format!("{v:.1e}");
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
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

    /// Tick values and their labels.
    fn ticks(&self) -> Vec<(f64, String, bool)> {
        match self.scale {
            Scale::Linear => {
                let step = nice_step(self.hi - self.lo, 6.0);
                let first = (self.lo / step).ceil() as i64;
                let last = (self.hi / step).floor() as i64;
                (first..=last)
                    .map(|k| {
                        let v = k as f64 * step;
                        let v = if v.abs() < 1e-12 * step { 0.0 } else { v };
                        (v, label(v, step), true)
                    })
                    .collect()
            }
            Scale::Log => {
                let (a, b) = (self.lo.log10(), self.hi.log10());
                let span = b - a;
                let mults: &[f64] = if span <= 1.3 {
                    &[1.0, 2.0, 3.0, 5.0]
                } else if span <= 3.2 {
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
                        let text = if major {
                            label(v, 10f64.powi(d))
                        } else {
                            String::new()
                        };
                        out.push((v, text, major));
                    }
                }
                out
            }
        }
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

/// One marker.
fn circle(s: &mut String, cx: f64, cy: f64, color: &str, open: bool) {
    let fill = if open { "white" } else { color };
    let _ = writeln!(
        s,
        r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="3.5" fill="{fill}" stroke="{color}" stroke-width="1.5"/>"##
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
        }
    }

    /// Adds a curve.
    pub fn curve(mut self, c: Curve) -> Self {
        self.curves.push(c);
        self
    }

    /// Equal units per pixel on both (linear) axes.
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    /// The figure as an SVG document.
    pub fn render(&self) -> String {
        let pw = W - LEFT - RIGHT;
        let ph = H - TOP - BOTTOM;
        let xs: Vec<f64> = self
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .collect();
        let ys: Vec<f64> = self
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.1))
            .collect();
        let (mut x0, mut x1) = fit(&self.x, &xs);
        let (mut y0, mut y1) = fit(&self.y, &ys);
        if self.equal_aspect && self.x.scale == Scale::Linear && self.y.scale == Scale::Linear {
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
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">
<rect width="{W}" height="{H}" fill="white"/>
<defs><clipPath id="plot-area"><rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}"/></clipPath></defs>
<text x="{:.1}" y="24" text-anchor="middle" font-size="15">{}</text>
"##,
            LEFT + pw / 2.0,
            escape(&self.title)
        );
        for (v, text, major) in mx.ticks() {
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
                    r##"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                    TOP + ph + 18.0,
                    escape(&text)
                );
            }
        }
        for (v, text, major) in my.ticks() {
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
                    r##"<text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                    LEFT - 6.0,
                    y + 4.0,
                    escape(&text)
                );
            }
        }
        let _ = writeln!(
            s,
            r##"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>
<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>
<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"##,
            LEFT + pw / 2.0,
            H - 14.0,
            escape(&self.x.label),
            TOP + ph / 2.0,
            TOP + ph / 2.0,
            escape(&self.y.label)
        );
        let mut listed = 0;
        for c in &self.curves {
            let pts: Vec<(f64, f64)> = c
                .points
                .iter()
                .filter(|p| drawable(p))
                .map(|&(x, y)| (px(x), py(y)))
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
                for &(cx, cy) in &pts {
                    circle(&mut s, cx, cy, c.color, c.style == Style::OpenMarkers);
                }
            }
            s.push_str("</g>\n");
            if c.legend {
                let ly = TOP + 14.0 + 20.0 * listed as f64;
                let lx = W - RIGHT + 14.0;
                let _ = write!(s, r##"<g class="legend">"##);
                match c.style {
                    Style::Markers | Style::OpenMarkers => {
                        let fill = if c.style == Style::OpenMarkers {
                            "white"
                        } else {
                            c.color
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
            }
        }
        s.push_str("</svg>\n");
        s
    }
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
}
