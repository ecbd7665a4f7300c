//! Behaviour checked: the plots are fit for a lab notebook. A sweep's
//! velocity plot draws one `error-bar` element per succeeded point (from
//! its error estimate), names the scene in its title and labels the axes
//! `Sp (Sperm number)` and `velocity (... L per cycle)`, with every y tick
//! label in one format; a sweep whose points all failed draws the message
//! "no successful point to plot" and no curve; a waveform colours each
//! snapshot differently (by phase) and carries a colour bar. The x axis
//! follows the sweep's own scale (a linear Sp range evenly spaced on a
//! linear axis with 1-2-5 ticks, a log one evenly spaced on a log axis
//! ticked at 1, 2 and 5 of each decade); each error bar is drawn over its
//! marker with caps wider than it, and the key says "error smaller than
//! the marker" exactly when a bar is; a point reported raw is a larger
//! hollow circle, named in the key.

use crate::helpers::*;

/// The texts of the SVG elements with class `class`.
fn texts_of(svg: &str, class: &str) -> Vec<String> {
    let open = format!("class=\"{class}\"");
    svg.match_indices(&open)
        .filter_map(|(i, _)| {
            let rest = &svg[i..];
            let start = rest.find('>')? + 1;
            let end = rest.find("</text>")?;
            Some(rest[start..end].to_string())
        })
        .collect()
}

#[test]
fn sweep_plot_has_error_bars_scene_and_units() {
    let dir = TempDir::new("plots");
    let server = spawn_server(dir.path(), &[]);
    let ok = submit_sweep(
        &server,
        r#"{"base": {"drive": {"kind": "heave", "amplitude": 0.05}, "beads": 30, "steps_per_cycle": 100, "cycles": 30, "sp": 4.0},
            "vary": {"sp": [2.0, 3.0, 4.0]}}"#,
    );
    // A torque of 1e4 k/L at 4 steps per cycle: every point fails in its
    // first steps with no_convergence.
    let failed = submit_sweep(
        &server,
        r#"{"base": {"drive": {"kind": "torque", "amplitude": 10000}, "sp": 4.0, "beads": 100, "steps_per_cycle": 4, "cycles": 3, "error_estimate": false},
            "vary": {"sp": [3.0, 4.0]}}"#,
    );
    let job = submit_job(
        &server,
        r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "steps_per_cycle": 100, "cycles": 20, "outputs": {"waveform": {"snapshots": 6}}}"#,
    );
    let s = wait_for_sweep(&server, &ok, DEADLINE);
    check_eq("sweep status", s["status"].as_str(), Some("succeeded"));
    let f = wait_for_sweep(&server, &failed, DEADLINE);
    check_eq("failing sweep status", f["status"].as_str(), Some("failed"));
    wait_for_job(&server, &job, DEADLINE);

    let r = server.get(&format!("/v1/sweeps/{ok}/plot.svg?y=velocity"));
    check_eq("GET plot.svg", r.status, 200);
    let svg = r.text();
    check_eq(
        "error bars in the velocity plot",
        svg.matches("class=\"error-bar\"").count(),
        3,
    );
    for needle in [
        "heave h0 = 0.05 L",
        "drag ratio 1.5",
        "30 beads, 100 steps/cycle",
    ] {
        check(
            svg.contains(needle),
            "plot title",
            &svg,
            &format!("the scene part {needle:?}"),
        );
    }
    check_eq(
        "x label",
        texts_of(&svg, "label-x"),
        vec!["Sp (Sperm number)".to_string()],
    );
    let y = texts_of(&svg, "label-y");
    check(
        y.len() == 1 && y[0].starts_with("velocity (") && y[0].ends_with("L per cycle)"),
        "y label",
        &y,
        "velocity (... L per cycle)",
    );
    let decimals: Vec<Option<usize>> = texts_of(&svg, "tick-y")
        .iter()
        .map(|t| t.split_once('.').map(|(_, d)| d.len()))
        .collect();
    check(
        decimals.len() >= 3
            && decimals.windows(2).all(|w| w[0] == w[1])
            && texts_of(&svg, "tick-y").iter().all(|t| !t.contains('e')),
        "y tick labels",
        texts_of(&svg, "tick-y"),
        "one format: the same number of decimals, no exponent",
    );

    let r = server.get(&format!("/v1/sweeps/{failed}/plot.svg"));
    check_eq("GET plot.svg of a failed sweep", r.status, 200);
    let svg = r.text();
    check(
        svg.contains("no successful point to plot") && !svg.contains("class=\"series\""),
        "plot of a sweep with no succeeded point",
        &svg,
        "the message and no curve",
    );

    let svg = server.get(&format!("/v1/jobs/{job}/waveform.svg")).text();
    let strokes: std::collections::BTreeSet<&str> = svg
        .match_indices("<polyline")
        .filter_map(|(i, _)| svg[i..].split("stroke=\"").nth(1)?.split('"').next())
        .collect();
    check_eq("distinct snapshot colours", strokes.len(), 6);
    check(
        svg.contains("class=\"colorbar\"") && svg.contains("phase t / T"),
        "waveform colour bar",
        &svg,
        "a colour bar labelled by phase",
    );
}

/// The `(cx, r, hollow)` of each marker of the series `name`.
fn markers(svg: &str, name: &str) -> Vec<(f64, f64, bool)> {
    let start = format!(r#"<g class="series" data-name="{name}""#);
    let Some(i) = svg.find(&start) else {
        return Vec::new();
    };
    let body = &svg[i..];
    let body = &body[..body.find("</g>").unwrap_or(body.len())];
    body.split("<circle")
        .skip(1)
        .map(|c| {
            let attr = |a: &str| {
                c.split(&format!(" {a}=\""))
                    .nth(1)
                    .and_then(|v| v.split('"').next())
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(f64::NAN)
            };
            (attr("cx"), attr("r"), c.contains(r#"class="hollow""#))
        })
        .collect()
}

/// Each error bar's half-height and cap half-width, px, in point order.
fn bars(svg: &str) -> Vec<(f64, f64)> {
    svg.split(r#"<path class="error-bar" d=""#)
        .skip(1)
        .filter_map(|b| {
            // M x,lo V hi M x0,lo H x1 ...
            let d = b.split('"').next()?;
            let n: Vec<f64> = d
                .split(|c: char| c.is_ascii_alphabetic() || c == ',')
                .filter_map(|t| t.parse().ok())
                .collect();
            Some(((n[1] - n[2]).abs() / 2.0, n[0] - n[3]))
        })
        .collect()
}

/// Whether consecutive values are equally apart (to 1.5 px).
fn evenly(x: &[f64]) -> bool {
    x.len() >= 3
        && x.windows(3)
            .all(|w| ((w[2] - w[1]) - (w[1] - w[0])).abs() < 1.5)
}

#[test]
fn the_x_axis_follows_the_sweep_and_bars_show_over_their_markers() {
    let dir = TempDir::new("plot-axes");
    let server = spawn_server(dir.path(), &[]);
    let base = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 1, "beads": 40, "steps_per_cycle": 100, "cycles": 20}"#;
    // Coarse enough that the extrapolation is not trusted at the higher Sp
    // (8, 10 and 12), whose points are reported raw.
    let coarse = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 1, "beads": 8, "steps_per_cycle": 24, "cycles": 20}"#;
    let linear = submit_sweep(
        &server,
        &format!(r#"{{"base": {coarse}, "vary": {{"sp": {{"from": 1, "to": 12, "steps": 12}}}}}}"#),
    );
    let log = submit_sweep(
        &server,
        &format!(
            r#"{{"base": {base}, "vary": {{"sp": {{"from": 1, "to": 16, "steps": 5, "scale": "log"}}}}}}"#
        ),
    );
    let view = wait_for_sweep(&server, &linear, DEADLINE);
    wait_for_sweep(&server, &log, DEADLINE);

    let svg = server.get(&format!("/v1/sweeps/{linear}/plot.svg")).text();
    let m = markers(&svg, "simulation");
    let x: Vec<f64> = m.iter().map(|p| p.0).collect();
    check(
        m.len() == 12 && evenly(&x),
        "markers of the linear Sp sweep 1 to 12",
        &x,
        "12, equally apart: a linear x axis",
    );
    check_eq(
        "x ticks of the linear sweep",
        texts_of(&svg, "tick-x"),
        ["2", "4", "6", "8", "10", "12"].map(String::from).to_vec(),
    );
    let raw: Vec<bool> = view["rows"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|r| r["reported"] == "raw")
        .collect();
    let hollow: Vec<bool> = m.iter().map(|p| p.2).collect();
    check_eq("hollow markers: the points reported raw", &hollow, &raw);
    check(
        raw.contains(&true) && svg.contains(">reported raw (not extrapolated)</text>"),
        "the key of the raw points",
        raw.iter().filter(|r| **r).count(),
        "at least one raw point (Sp 8, 10 and 12 here), named in the key",
    );
    let b = bars(&svg);
    check(
        b.len() == m.len() && b.iter().zip(&m).all(|(bar, marker)| bar.1 > marker.1),
        "error bars' caps",
        (&b, &m),
        "one per point, each wider than its marker",
    );
    let last_marker_group = svg
        .find(r#"<g class="series""#)
        .and_then(|i| svg[i..].find("</g>").map(|e| i + e));
    check(
        svg.find(r#"class="error-bar""#) > last_marker_group,
        "error bars drawn after the markers",
        last_marker_group,
        "over them",
    );
    let within = b
        .iter()
        .zip(&m)
        .filter(|(bar, marker)| bar.0 <= marker.1)
        .count();
    check_eq(
        "the key says the error is smaller than the marker where it is",
        svg.contains(">error smaller than the marker</text>"),
        within > 0,
    );

    let svg = server.get(&format!("/v1/sweeps/{log}/plot.svg")).text();
    let x: Vec<f64> = markers(&svg, "simulation").iter().map(|p| p.0).collect();
    check(
        x.len() == 5 && evenly(&x),
        "markers of the log Sp sweep 1 to 16",
        &x,
        "5, equally apart: a log x axis",
    );
    check_eq(
        "x ticks of the log sweep",
        texts_of(&svg, "tick-x"),
        ["1", "2", "5", "10"].map(String::from).to_vec(),
    );
}
