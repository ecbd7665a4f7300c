//! Behaviour checked: the plots are fit for a lab notebook. A sweep's
//! velocity plot draws one `error-bar` element per succeeded point (from
//! its error estimate), names the scene in its title and labels the axes
//! `Sp (Sperm number)` and `velocity (... L per cycle)`, with every y tick
//! label in one format; a sweep whose points all failed draws the message
//! "no successful point to plot" and no curve; a waveform colours each
//! snapshot differently (by phase) and carries a colour bar.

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
