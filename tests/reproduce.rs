//! `filament reproduce --quick`, run once through the library into a temp
//! directory: its CSVs hold the physics (small-amplitude velocities on the
//! exact theory, no swimming with equal drags, reversal with swapped drags),
//! every SVG is a whole document with its data points, and `index.md` has a
//! row for each of the eleven experiments (ten of the paper, one past it).
//! No speed is asserted.

use filament::plot::points_of;
use filament::reproduce::{run, Options, Summary};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn quick() -> &'static (PathBuf, Summary) {
    static RUN: OnceLock<(PathBuf, Summary)> = OnceLock::new();
    RUN.get_or_init(|| {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("reproduce-quick-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let summary = run(
            &Options {
                out: out.clone(),
                quick: true,
            },
            &|m| eprintln!("{m}"),
        )
        .unwrap_or_else(|e| panic!("reproduce --quick failed: {e}"));
        (out, summary)
    })
}

/// A CSV as rows of named fields.
fn csv(name: &str) -> Vec<BTreeMap<String, String>> {
    let path = quick().0.join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{name}: {l}");
            header
                .iter()
                .zip(cells)
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &BTreeMap<String, String>, field: &str) -> f64 {
    let v = &row[field];
    v.parse()
        .unwrap_or_else(|_| panic!("{field}: not a number: {v:?} in {row:?}"))
}

fn svg(name: &str) -> String {
    let path = quick().0.join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn small_amplitude_velocities_agree_with_the_linear_theory_within_2_percent() {
    let rows = csv("velocity_sp.csv");
    assert!(rows.len() >= 5, "{} Sp values", rows.len());
    for r in &rows {
        let (v, th) = (num(r, "velocity"), num(r, "theory_velocity"));
        let dev = (v / th - 1.0).abs();
        println!(
            "Sp {}: v {v:e}, theory {th:e}, deviation {dev:.2e}",
            r["sp"]
        );
        assert!(dev < 0.02, "Sp {}: {v:e} against {th:e}", r["sp"]);
        assert_eq!(r["converged"], "true", "{r:?}");
    }
    // The same scenes in the large-amplitude and the amplitude studies.
    for r in csv("large_amplitude.csv")
        .iter()
        .filter(|r| r["h0"] == "0.01")
    {
        let dev = (num(r, "scaled_speed") / num(r, "theory_scaled_speed") - 1.0).abs();
        assert!(dev < 0.02, "{r:?}");
    }
    let amp = csv("amplitude.csv");
    let first = amp.first().expect("rows");
    assert_eq!(first["h0"], "0.01");
    assert!(
        (num(first, "ratio_to_theory") - 1.0).abs() < 0.02,
        "{first:?}"
    );
}

#[test]
fn equal_drags_do_not_swim_and_swapped_drags_reverse() {
    let rows = csv("drag_ratio.csv");
    let mut by_sp: BTreeMap<String, Vec<&BTreeMap<String, String>>> = BTreeMap::new();
    for r in &rows {
        by_sp.entry(r["sp"].clone()).or_default().push(r);
    }
    assert!(!by_sp.is_empty());
    for (sp, rs) in by_sp {
        let at = |g: f64| {
            rs.iter()
                .find(|r| (num(r, "drag_ratio") - g).abs() < 1e-9)
                .unwrap_or_else(|| panic!("Sp {sp}: no run at drag ratio {g}"))
        };
        let base = num(at(1.5), "velocity");
        assert!(base < 0.0, "Sp {sp}: {base}");
        for field in ["velocity", "raw_velocity"] {
            let equal = num(at(1.0), field);
            println!("Sp {sp}: drag ratio 1 {field} {equal:e} against {base:e}");
            assert!(
                equal.abs() < 1e-6 * base.abs(),
                "Sp {sp}: {field} {equal:e}"
            );
        }
        let swapped = num(at(1.0 / 1.5), "velocity");
        assert!(swapped > 0.0, "Sp {sp}: swapped drags give {swapped:e}");
        let ratio = swapped / base;
        assert!((ratio + 2.0 / 3.0).abs() < 0.02, "Sp {sp}: ratio {ratio}");
    }
}

#[test]
fn every_svg_is_a_document_with_its_data_points() {
    let dir = &quick().0;
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("output dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    names.sort();
    assert!(names.len() >= 12, "{names:?}");
    let index = std::fs::read_to_string(dir.join("index.md")).expect("index.md");
    for n in &names {
        let s = svg(n);
        assert!(
            s.starts_with("<svg") && s.trim_end().ends_with("</svg>"),
            "{n}"
        );
        assert_eq!(s.matches("<svg").count(), 1, "{n}");
        assert_eq!(s.matches("<g ").count(), s.matches("</g>").count(), "{n}");
        assert!(s.contains(r#"font-family="sans-serif""#), "{n}");
        assert!(index.contains(&format!("]({n})")), "index.md shows {n}");
    }
    let count = |file: &str, curve: &str| {
        points_of(&svg(file), curve).unwrap_or_else(|| panic!("{file}: no curve {curve}"))
    };
    let rows = |file: &str| csv(file).len();
    assert_eq!(
        count("velocity_sp.svg", "simulation"),
        rows("velocity_sp.csv")
    );
    assert_eq!(count("y_sp.svg", "Y(Sp), linear theory"), rows("y_sp.csv"));
    assert_eq!(count("amplitude.svg", "simulation"), rows("amplitude.csv"));
    assert_eq!(
        count("torque_velocity.svg", "simulation"),
        rows("torque.csv")
    );
    assert_eq!(
        count("torque_efficiency.svg", "simulation"),
        rows("torque.csv")
    );
    assert_eq!(count("actin.svg", "actin, Sp from lab values"), 1);
    let large = csv("large_amplitude.csv");
    let h0s: BTreeSet<&str> = large.iter().map(|r| r["h0"].as_str()).collect();
    let drawn: usize = h0s
        .iter()
        .map(|h| count("large_amplitude.svg", &format!("h0 = {h} L")))
        .sum();
    assert_eq!(drawn, large.len());
    let drag = csv("drag_ratio.csv");
    let sps: BTreeSet<&str> = drag.iter().map(|r| r["sp"].as_str()).collect();
    let drawn: usize = sps
        .iter()
        .map(|sp| {
            let sp: f64 = sp.parse().expect("sp");
            count(
                "drag_ratio.svg",
                &format!("simulation, Sp = {}", filament::reproduce::g(sp)),
            )
        })
        .sum();
    assert_eq!(drawn, drag.len());
    let beyond = csv("efficiency_beyond.csv");
    let settings: BTreeSet<&str> = beyond.iter().map(|r| r["setting"].as_str()).collect();
    let drawn: usize = settings
        .iter()
        .map(|s| count("efficiency_beyond.svg", s))
        .sum::<usize>()
        + points_of(&svg("efficiency_beyond.svg"), "unstable or unresolved").unwrap_or(0);
    let measured = beyond
        .iter()
        .filter(|r| !r["efficiency"].is_empty())
        .count();
    assert_eq!(drawn, measured);
    // Waveforms: one line per snapshot, each with the beads (at most 400 drawn).
    for (file, data) in [
        ("waveform_sp2.46.svg", "waveform_sp2.46.csv"),
        ("waveform_sp4.29.svg", "waveform_sp4.29.csv"),
        ("waveform_sp22.61.svg", "waveform_sp22.61.csv"),
        ("largewave.svg", "largewave.csv"),
    ] {
        let rs = csv(data);
        let snaps: BTreeSet<&str> = rs.iter().map(|r| r["snapshot"].as_str()).collect();
        let beads = rs.len() / snaps.len();
        for k in &snaps {
            let n = count(file, &format!("snapshot {k}"));
            assert!(
                n <= beads && n >= beads.min(200),
                "{file} snapshot {k}: {n} of {beads}"
            );
        }
        assert!(points_of(&svg(file), &format!("snapshot {}", snaps.len())).is_none());
    }
}

#[test]
fn index_has_a_row_per_experiment() {
    let (dir, summary) = quick();
    let index = std::fs::read_to_string(dir.join("index.md")).expect("index.md");
    let exps: BTreeSet<u32> = index
        .lines()
        .filter(|l| l.starts_with("| "))
        .filter_map(|l| l[2..].split(" |").next()?.trim().parse().ok())
        .collect();
    assert_eq!(exps, (1..=11).collect::<BTreeSet<u32>>(), "{index}");
    for l in index
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| #"))
    {
        assert!(
            ["| agrees |", "| differs |", "| (no claim) |"]
                .iter()
                .any(|v| l.contains(v)),
            "{l}"
        );
    }
    assert_eq!(summary.index, dir.join("index.md"));
    assert!(summary.table.lines().count() >= 12);
}

#[test]
fn the_command_names_a_bad_argument() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_filament"))
        .args(["reproduce", "--fast"])
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--fast"), "{err}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_filament"))
        .args(["reproduce", "--out"])
        .output()
        .expect("runs");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
}
