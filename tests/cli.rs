//! The command-line contract of the `filament` binary.
//!
//! Expectation checked: `filament run SPEC` (a file or `-` for stdin) exits 0
//! and prints one JSON result with the spec as run (defaults filled in), the
//! drive as run, the cycle averages and the numerics, no JSON null anywhere
//! and optional outputs only when asked for; the same spec read from stdin
//! gives bit-identical cycle averages; waveform and time-series outputs have
//! the requested sizes; a torque given by `max_angle_deg` reaches that angle
//! to the spec's tolerance; `filament theory` prints the linear theory as
//! JSON. Every bad input (invalid field, malformed JSON, missing file, bad
//! flag, a paper-integrator step above its stability bound) exits non-zero
//! with nothing on stdout and exactly one stderr line naming the field or
//! the cause.

use serde_json::Value;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

const BIN: &str = env!("CARGO_BIN_EXE_filament");

/// The heave scene most tests use: small and quick (converges in a few cycles).
const HEAVE_SPEC: &str = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "steps_per_cycle": 100, "cycles": 20}"#;

static FILE_COUNTER: AtomicUsize = AtomicUsize::new(0);

/// Writes `text` to a fresh, uniquely named file in the temp directory
/// (the caller removes it).
fn spec_file(tag: &str, text: &str) -> PathBuf {
    let n = FILE_COUNTER.fetch_add(1, Ordering::SeqCst);
    let path = std::env::temp_dir().join(format!(
        "filament-cli-test-{}-{tag}-{n}.json",
        std::process::id()
    ));
    std::fs::write(&path, text).expect("write spec file");
    path
}

fn run_args(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("spawn filament")
}

fn run_file(tag: &str, spec: &str) -> Output {
    let path = spec_file(tag, spec);
    let out = run_args(&["run", path.to_str().expect("utf-8 temp path")]);
    let _ = std::fs::remove_file(&path);
    out
}

fn run_stdin(spec: &str) -> Output {
    let mut child = Command::new(BIN)
        .args(["run", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn filament");
    child
        .stdin
        .take()
        .expect("child stdin")
        .write_all(spec.as_bytes())
        .expect("write spec to stdin");
    child.wait_with_output().expect("wait for filament")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Asserts success and parses stdout as JSON.
fn success_json(what: &str, out: &Output) -> Value {
    assert!(
        out.status.success(),
        "{what}: expected exit 0, got {:?}; stderr: {}",
        out.status.code(),
        text(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{what}: stdout is not JSON ({e}); stdout was: {}",
            text(&out.stdout)
        )
    })
}

/// Asserts a failure: non-zero exit, empty stdout, exactly one stderr line;
/// returns that line.
fn failure_line(what: &str, out: &Output) -> String {
    assert!(
        !out.status.success(),
        "{what}: expected a non-zero exit, got {:?}; stdout: {}",
        out.status.code(),
        text(&out.stdout)
    );
    assert!(
        out.stdout.is_empty(),
        "{what}: expected empty stdout, got {} bytes: {}",
        out.stdout.len(),
        text(&out.stdout)
    );
    let err = text(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "{what}: expected exactly one stderr line, got {}: {err:?}",
        lines.len()
    );
    assert!(
        !lines[0].trim().is_empty(),
        "{what}: the stderr line is blank"
    );
    lines[0].to_string()
}

/// Whether `msg` contains `field` as a whole word (identifier characters,
/// dots inside a dotted path kept), so that "sp" is not matched by "spec".
fn names_field(msg: &str, field: &str) -> bool {
    msg.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.' || c == '-'))
        .map(|tok| tok.trim_matches(|c| c == '.' || c == '-'))
        .any(|tok| tok == field)
}

/// Paths of every JSON null in a tree.
fn nulls(v: &Value, path: &str, found: &mut Vec<String>) {
    match v {
        Value::Null => found.push(path.to_string()),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                nulls(x, &format!("{path}[{i}]"), found);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                nulls(x, &format!("{path}.{k}"), found);
            }
        }
        _ => {}
    }
}

fn field<'a>(v: &'a Value, path: &str) -> &'a Value {
    path.split('.').fold(v, |cur, key| {
        cur.get(key)
            .unwrap_or_else(|| panic!("missing field {path} (at {key}) in {cur}"))
    })
}

fn num(v: &Value, path: &str) -> f64 {
    let x = field(v, path);
    x.as_f64()
        .unwrap_or_else(|| panic!("field {path} is not a number: {x}"))
}

#[test]
fn run_spec_file_gives_the_full_result() {
    let out = run_file("heave", HEAVE_SPEC);
    let v = success_json("run heave spec", &out);

    // The spec as run, with the defaults written out.
    assert_eq!(
        num(&v, "spec.drag_ratio"),
        1.5,
        "spec.drag_ratio default: measured vs expected 1.5"
    );
    assert_eq!(
        field(&v, "spec.integrator"),
        "implicit",
        "spec.integrator default: measured vs expected \"implicit\""
    );
    assert_eq!(
        field(&v, "spec.start"),
        "straight",
        "spec.start default: measured vs expected \"straight\""
    );
    let tol = num(&v, "spec.tolerance");
    assert!(
        tol > 0.0 && tol < 1.0,
        "spec.tolerance: measured {tol}, expected a default in (0, 1)"
    );
    assert_eq!(num(&v, "spec.sp"), 4.0, "spec.sp echoed");
    assert_eq!(field(&v, "spec.beads"), 30, "spec.beads echoed");
    assert_eq!(field(&v, "drive.kind"), "heave", "drive.kind");

    // Cycle averages.
    let velocity = num(&v, "cycle_averages.velocity");
    let power = num(&v, "cycle_averages.power");
    num(&v, "cycle_averages.velocity_x");
    num(&v, "cycle_averages.velocity_y");
    num(&v, "cycle_averages.axis_angle");
    num(&v, "cycle_averages.efficiency");
    let cycles_run = field(&v, "cycle_averages.cycles_run")
        .as_u64()
        .expect("cycles_run is an integer");
    assert!(
        field(&v, "cycle_averages.converged").is_boolean(),
        "cycle_averages.converged should be a boolean: {}",
        field(&v, "cycle_averages.converged")
    );
    assert!(
        velocity < 0.0,
        "velocity: measured {velocity}, expected < 0 (towards the driven end)"
    );
    assert!(power > 0.0, "power: measured {power}, expected > 0");
    assert!(
        (1..=20).contains(&cycles_run),
        "cycles_run: measured {cycles_run}, expected 1..=20"
    );

    // Numerics.
    assert_eq!(
        field(&v, "numerics.integrator"),
        "implicit",
        "numerics.integrator"
    );
    assert_eq!(field(&v, "numerics.beads"), 30, "numerics.beads");
    let dt = num(&v, "numerics.dt");
    let expected_dt = 2.0 * std::f64::consts::PI / 4f64.powi(4) / 100.0;
    assert!(
        (dt - expected_dt).abs() <= 1e-12 * expected_dt,
        "numerics.dt: measured {dt}, expected 2 pi / Sp^4 / 100 = {expected_dt}"
    );
    let steps = field(&v, "numerics.steps")
        .as_u64()
        .expect("numerics.steps is an integer");
    assert_eq!(
        steps,
        cycles_run * 100,
        "numerics.steps: measured {steps}, expected cycles_run x 100"
    );
    let run_time = num(&v, "numerics.run_time_s");
    assert!(
        run_time >= 0.0 && run_time.is_finite(),
        "numerics.run_time_s: measured {run_time}, expected finite >= 0"
    );
    let link = num(&v, "numerics.max_link_error");
    assert!(
        (0.0..1e-9).contains(&link),
        "numerics.max_link_error: measured {link:e}, expected < 1e-9"
    );

    // Optional outputs absent; no nulls anywhere.
    for key in ["waveform", "time_series"] {
        assert!(
            v.get(key).is_none(),
            "{key} present although not asked for: {}",
            v[key]
        );
    }
    let mut found = Vec::new();
    nulls(&v, "$", &mut found);
    assert!(
        found.is_empty(),
        "JSON nulls in the output at: {found:?}, expected none"
    );
}

#[test]
fn stdin_spec_gives_bit_identical_cycle_averages() {
    let from_file = success_json("run FILE", &run_file("same", HEAVE_SPEC));
    let from_stdin = success_json("run -", &run_stdin(HEAVE_SPEC));
    let a = field(&from_file, "cycle_averages")
        .as_object()
        .expect("object");
    let b = field(&from_stdin, "cycle_averages")
        .as_object()
        .expect("object");
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "cycle_averages keys differ between file and stdin"
    );
    for (k, x) in a {
        let y = &b[k];
        match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "cycle_averages.{k}: file {x:e} vs stdin {y:e}, expected bit-identical"
            ),
            _ => assert_eq!(x, y, "cycle_averages.{k}: file {x} vs stdin {y}"),
        }
    }
    assert_eq!(
        from_file["spec"], from_stdin["spec"],
        "spec as run differs between file and stdin"
    );
}

#[test]
fn waveform_and_time_series_have_the_requested_sizes() {
    let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30,
        "steps_per_cycle": 100, "cycles": 20,
        "outputs": {"waveform": {"snapshots": 12}, "time_series": {"samples_per_cycle": 50}}}"#;
    let v = success_json("run with outputs", &run_file("outputs", spec));
    let cycles_run = field(&v, "cycle_averages.cycles_run")
        .as_u64()
        .expect("cycles_run is an integer") as usize;

    let w = field(&v, "waveform");
    for key in ["x", "y"] {
        let snaps = w[key]
            .as_array()
            .unwrap_or_else(|| panic!("waveform.{key} is not an array: {}", w[key]));
        assert_eq!(
            snaps.len(),
            12,
            "waveform.{key}: measured {} snapshots, expected 12",
            snaps.len()
        );
        for (i, s) in snaps.iter().enumerate() {
            let len = s.as_array().map_or(0, Vec::len);
            assert_eq!(
                len, 30,
                "waveform.{key}[{i}]: measured {len} values, expected 30 (one per bead)"
            );
        }
    }
    for key in ["phase", "t"] {
        if let Some(a) = w.get(key) {
            let len = a.as_array().map_or(0, Vec::len);
            assert_eq!(len, 12, "waveform.{key}: measured {len}, expected 12");
        }
    }

    let ts = field(&v, "time_series");
    let expected = 50 * cycles_run;
    for key in [
        "t",
        "centroid_x",
        "centroid_y",
        "driven_x",
        "driven_y",
        "drive",
        "power",
    ] {
        let len = ts
            .get(key)
            .and_then(Value::as_array)
            .unwrap_or_else(|| panic!("time_series.{key} missing or not an array"))
            .len();
        assert_eq!(
            len, expected,
            "time_series.{key}: measured length {len}, expected 50 x cycles_run = {expected}"
        );
    }
    let mut found = Vec::new();
    nulls(&v, "$", &mut found);
    assert!(found.is_empty(), "JSON nulls in the output at: {found:?}");
}

#[test]
fn invalid_specs_fail_with_one_line_naming_the_field() {
    let cases: [(&str, &str, &str); 5] = [
        (
            "unknown top-level field",
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "color": 1}"#,
            "color",
        ),
        (
            "negative sp",
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": -1}"#,
            "sp",
        ),
        (
            "negative amplitude",
            r#"{"drive": {"kind": "heave", "amplitude": -0.2}, "sp": 4.0}"#,
            "drive.amplitude",
        ),
        (
            "too few beads",
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 2}"#,
            "beads",
        ),
        (
            "malformed JSON",
            r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": "#,
            "spec",
        ),
    ];
    for (what, spec, name) in cases {
        let line = failure_line(what, &run_file("invalid", spec));
        assert!(
            names_field(&line, name),
            "{what}: stderr line {line:?} should name {name:?}"
        );
        // Through stdin the contract is the same.
        let line = failure_line(&format!("{what} (stdin)"), &run_stdin(spec));
        assert!(
            names_field(&line, name),
            "{what} (stdin): stderr line {line:?} should name {name:?}"
        );
    }

    let missing = std::env::temp_dir().join(format!(
        "filament-cli-test-{}-no-such-spec.json",
        std::process::id()
    ));
    let missing = missing.to_str().expect("utf-8 temp path");
    let line = failure_line("missing file", &run_args(&["run", missing]));
    assert!(
        line.contains(missing),
        "missing file: stderr line {line:?} should name the path {missing}"
    );

    let line = failure_line("run without SPEC", &run_args(&["run"]));
    assert!(
        !line.is_empty(),
        "run without SPEC: expected a message, got {line:?}"
    );
}

#[test]
fn theory_heave_gives_velocity_power_and_y() {
    let out = run_args(&[
        "theory",
        "--drive",
        "heave",
        "--sp",
        "4",
        "--amplitude",
        "0.01",
    ]);
    let v = success_json("theory heave", &out);
    let velocity = num(&v, "velocity");
    let power = num(&v, "power");
    let efficiency = num(&v, "efficiency");
    let y = num(&v, "y");
    assert!(
        velocity < 0.0,
        "velocity: measured {velocity}, expected < 0"
    );
    assert!(power > 0.0, "power: measured {power}, expected > 0");
    assert!(
        efficiency > 0.0 && efficiency.is_finite(),
        "efficiency: measured {efficiency}, expected finite > 0"
    );
    assert!(
        (y - 1.17).abs() < 0.01,
        "Y(Sp = 4): measured {y}, expected about 1.17"
    );
    assert!(
        v.get("angle_amplitude_deg").is_none(),
        "heave theory should have no angle_amplitude_deg, got {}",
        v["angle_amplitude_deg"]
    );
    let mut found = Vec::new();
    nulls(&v, "$", &mut found);
    assert!(found.is_empty(), "JSON nulls in theory output at {found:?}");
}

#[test]
fn theory_torque_by_angle_and_by_amplitude() {
    let by_angle = success_json(
        "theory torque by angle",
        &run_args(&[
            "theory",
            "--drive",
            "torque",
            "--sp",
            "4",
            "--max-angle-deg",
            "60",
        ]),
    );
    let b60 = num(&by_angle, "amplitude");
    let angle = num(&by_angle, "angle_amplitude_deg");
    assert!(
        b60 > 0.0 && b60.is_finite(),
        "amplitude B for 60 degrees: measured {b60}, expected finite > 0"
    );
    assert!(
        (angle - 60.0).abs() < 1e-9,
        "angle_amplitude_deg: measured {angle}, expected 60 within 1e-9"
    );

    let by_b = success_json(
        "theory torque by amplitude",
        &run_args(&[
            "theory",
            "--drive",
            "torque",
            "--sp",
            "4",
            "--amplitude",
            "2",
        ]),
    );
    let angle2 = by_b
        .get("angle_amplitude_deg")
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("angle_amplitude_deg missing for a torque: {by_b}"));
    // The theory is linear in B: the angle scales with it.
    let expected = 60.0 * 2.0 / b60;
    assert!(
        (angle2 - expected).abs() <= 1e-9 * expected,
        "angle for B = 2: measured {angle2}, expected 60 x 2 / B60 = {expected}"
    );
    assert!(
        by_b.get("y").is_none(),
        "torque theory should have no y, got {}",
        by_b["y"]
    );
}

#[test]
fn theory_bad_input_fails_with_one_line() {
    let cases: [(&str, &[&str], &str); 4] = [
        (
            "--sp 0",
            &["--drive", "heave", "--sp", "0", "--amplitude", "0.01"],
            "sp",
        ),
        (
            "--drive spin",
            &["--drive", "spin", "--sp", "4", "--amplitude", "0.01"],
            "drive",
        ),
        (
            "missing --amplitude",
            &["--drive", "heave", "--sp", "4"],
            "amplitude",
        ),
        (
            "--sp not a number",
            &["--drive", "heave", "--sp", "four", "--amplitude", "0.01"],
            "sp",
        ),
    ];
    for (what, args, name) in cases {
        let mut all = vec!["theory"];
        all.extend_from_slice(args);
        let line = failure_line(what, &run_args(&all));
        assert!(
            names_field(&line, name) || names_field(&line, &format!("--{name}")),
            "{what}: stderr line {line:?} should name {name:?}"
        );
    }
}

#[test]
fn torque_by_angle_run_reaches_the_angle() {
    let spec = r#"{"drive": {"kind": "torque", "max_angle_deg": 30}, "sp": 3.0, "beads": 30, "steps_per_cycle": 100}"#;
    let v = success_json("torque max_angle_deg 30", &run_file("torque", spec));
    let angle = num(&v, "drive.max_angle_deg");
    let b = num(&v, "drive.amplitude");
    let tol = num(&v, "spec.tolerance");
    assert_eq!(field(&v, "drive.kind"), "torque", "drive.kind");
    assert!(
        (angle - 30.0).abs() <= 1e-3 * 30.0,
        "drive.max_angle_deg: measured {angle}, expected 30 within 0.1 %"
    );
    assert!(
        (angle - 30.0).abs() <= tol * 30.0,
        "drive.max_angle_deg: measured {angle}, expected 30 within the spec's tolerance {tol:e} (relative)"
    );
    assert!(
        b > 0.0 && b.is_finite(),
        "drive.amplitude: measured {b}, expected finite > 0"
    );
    assert_eq!(
        field(&v, "spec.drive.max_angle_deg"),
        30.0,
        "spec.drive.max_angle_deg echoed"
    );
    let mut found = Vec::new();
    nulls(&v, "$", &mut found);
    assert!(found.is_empty(), "JSON nulls in the output at: {found:?}");
}

#[test]
fn paper_integrator_refuses_a_step_above_its_bound() {
    let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 30, "integrator": "paper", "steps_per_cycle": 100, "cycles": 2}"#;
    let line = failure_line("paper at 100 steps per cycle", &run_file("paper", spec));
    // Refused as the spec is read, naming the field, not when the run starts.
    assert!(
        line.starts_with("steps_per_cycle: ") && line.contains("stability bound"),
        "stderr line {line:?} should name steps_per_cycle and the stability bound"
    );
    // The bound itself: the number after "stability bound".
    let number_after = |word: &str| {
        line.split_once(word)
            .map(|(_, rest)| rest.trim_start())
            .and_then(|rest| rest.split([' ', ';']).next())
            .and_then(|tok| tok.parse::<f64>().ok())
            .unwrap_or_else(|| panic!("no number after {word:?} in {line:?}"))
    };
    let bound = number_after("stability bound");
    let dt = 2.0 * std::f64::consts::PI / 4f64.powi(4) / 100.0;
    assert!(
        bound > 0.0 && bound < 0.1 * dt,
        "stability bound: measured {bound:e}, expected a positive value far below dt = {dt:e}"
    );
    // The step count it names runs (a cycle, without the companions).
    let fewest = number_after("use at least") as usize;
    let runs = spec.replace(
        "\"steps_per_cycle\": 100, \"cycles\": 2",
        &format!("\"steps_per_cycle\": {fewest}, \"cycles\": 1, \"error_estimate\": false"),
    );
    success_json("paper at the fewest steps named", &run_stdin(&runs));
}

/// A spec is one JSON object, with nothing after it: trailing data is
/// refused saying where, an array (read by serde by position) is refused
/// as not an object, through a file and through stdin alike.
#[test]
fn a_spec_that_is_not_one_json_object_is_refused() {
    let ok = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4}"#;
    let cases = [
        (
            format!("{ok} xyz"),
            "trailing characters at line 1 column 57",
        ),
        (
            format!("{ok}{{\"sp\": 8}}"),
            "trailing characters at line 1 column 56",
        ),
        (
            r#"[{"kind": "heave", "amplitude": 0.1}, 4]"#.to_string(),
            "must be a JSON object; got an array",
        ),
        ("[1, 2]".to_string(), "must be a JSON object; got an array"),
        (
            r#"{"drive": ["heave", 0.1], "sp": 4}"#.to_string(),
            "drive: must be a JSON object; got an array",
        ),
    ];
    for (spec, expected) in cases {
        for (how, out) in [
            ("file", run_file("shape", &spec)),
            ("stdin", run_stdin(&spec)),
        ] {
            let line = failure_line(&format!("{spec} ({how})"), &out);
            assert!(
                line.contains(expected),
                "{spec} ({how}): stderr line {line:?} should say {expected:?}"
            );
        }
    }
}

/// The theory takes the job spec's ranges, named once, with the spec's
/// messages.
#[test]
fn theory_takes_the_job_spec_ranges() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["--drive", "heave", "--sp", "4", "--amplitude", "100"],
            "amplitude: must be > 0 and <= 1 (lengths of the filament); got 100",
        ),
        (
            &["--drive", "torque", "--sp", "4", "--amplitude", "20000"],
            "amplitude: must be > 0 and <= 10000 (units of k / L); got 20000",
        ),
        (
            &["--drive", "torque", "--sp", "4", "--max-angle-deg", "150"],
            "max_angle_deg: must be > 0 and <= 120 degrees; got 150",
        ),
        (
            &["--drive", "heave", "--sp", "2000", "--amplitude", "0.1"],
            "sp: must be > 0 and <= 1000; got 2000",
        ),
        (
            &[
                "--drive",
                "heave",
                "--sp",
                "4",
                "--amplitude",
                "0.1",
                "--drag-ratio",
                "1000",
            ],
            "drag_ratio: must be > 0 and <= 100; got 1000",
        ),
    ];
    for (args, expected) in cases {
        let mut all = vec!["theory"];
        all.extend_from_slice(args);
        let line = failure_line(&all.join(" "), &run_args(&all));
        assert_eq!(line, expected, "{all:?}");
    }
    let below = failure_line(
        "theory below its Sp",
        &run_args(&[
            "theory",
            "--drive",
            "heave",
            "--sp",
            "1e-13",
            "--amplitude",
            "0.1",
        ]),
    );
    assert_eq!(below.matches("sp").count(), 1, "{below:?} names sp once");
}

/// `--help` of every subcommand answers on stdout, exit 0, with its flags
/// and their units or defaults.
#[test]
fn every_subcommand_has_help_with_units_and_defaults() {
    let cases: [(&[&str], &[&str]); 7] = [
        (
            &["--help"],
            &["serve", "run", "theory", "bench", "reproduce", "--version"],
        ),
        (
            &["serve", "--help"],
            &[
                "--addr",
                "[default: 127.0.0.1:8080]",
                "--allow-anonymous",
                "bead-steps",
            ],
        ),
        (&["run", "--help"], &["SPEC", "stdin", "one line"]),
        (
            &["theory", "--help"],
            &[
                "--sp",
                "Sp = L (omega xi_perp / k)^(1/4)",
                "h0 / L",
                "[default: 1.5]",
            ],
        ),
        (&["bench", "--help"], &["--quick", "precision"]),
        (
            &["bench", "precision", "--help"],
            &["--out", "[default: docs]"],
        ),
        (
            &["reproduce", "--help"],
            &["--out", "[default: reproduce-out]", "--quick"],
        ),
    ];
    for (args, needles) in cases {
        let out = run_args(args);
        let help = text(&out.stdout);
        assert!(
            out.status.success(),
            "filament {args:?}: expected exit 0, got {:?}; stderr {}",
            out.status.code(),
            text(&out.stderr)
        );
        for n in needles {
            assert!(
                help.contains(n),
                "filament {args:?}: help should mention {n:?}:\n{help}"
            );
        }
    }
}

/// `--version` names the crate version and, in a git checkout, the commit
/// the binary was built from.
#[test]
fn version_names_the_crate_version_and_commit() {
    let version = env!("CARGO_PKG_VERSION");
    for (args, name) in [
        (&["--version"][..], "filament"),
        (&["run", "--version"][..], "filament-run"),
    ] {
        let out = run_args(args);
        let line = text(&out.stdout);
        assert!(
            out.status.success(),
            "filament {args:?}: exit {:?}",
            out.status.code()
        );
        assert!(
            line.starts_with(&format!("{name} {version}")),
            "filament {args:?}: measured {line:?}, expected \"{name} {version}...\""
        );
    }
    let head = Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| text(&o.stdout).trim().to_string());
    if let Some(head) = head {
        let line = text(&run_args(&["--version"]).stdout);
        assert!(
            line.contains(&format!("(commit {head})")),
            "filament --version: measured {line:?}, expected the commit {head}"
        );
    }
}

/// A misspelled flag is refused, on one line, with the right spelling.
#[test]
fn a_misspelled_flag_is_refused_with_a_suggestion() {
    for (args, wrong, right) in [
        (&["bench", "--quik"][..], "--quik", "--quick"),
        (
            &["serve", "--max-queu", "3"][..],
            "--max-queu",
            "--max-queue",
        ),
        (
            &["theory", "--drag-raito", "2"][..],
            "--drag-raito",
            "--drag-ratio",
        ),
    ] {
        let line = failure_line(&format!("filament {args:?}"), &run_args(args));
        assert!(
            line.contains(wrong) && line.contains(right),
            "filament {args:?}: stderr line {line:?} should name {wrong} and suggest {right}"
        );
    }
}

/// Off loopback without a token the server refuses to start, saying how to
/// give a token or to accept the risk; with either it gets as far as the
/// listening line.
#[test]
fn serve_off_loopback_needs_a_token() {
    let out = Command::new(BIN)
        .args(["serve", "--addr", "0.0.0.0:0", "--data"])
        .arg(std::env::temp_dir().join(format!("filament-cli-test-{}-refused", std::process::id())))
        .env_remove("FILAMENT_TOKEN")
        .stdin(Stdio::null())
        .output()
        .expect("spawn filament serve");
    let line = failure_line("serve on 0.0.0.0 without a token", &out);
    for needle in ["--token", "FILAMENT_TOKEN", "--allow-anonymous", "0.0.0.0"] {
        assert!(
            line.contains(needle),
            "refusal {line:?} should name {needle}"
        );
    }
    for (what, args, env) in [
        ("--allow-anonymous", &["--allow-anonymous"][..], None),
        ("FILAMENT_TOKEN", &[][..], Some("t0ken")),
    ] {
        let dir = std::env::temp_dir().join(format!(
            "filament-cli-test-{}-{}",
            std::process::id(),
            what.trim_start_matches('-')
        ));
        let mut cmd = Command::new(BIN);
        cmd.args(["serve", "--addr", "0.0.0.0:0", "--data"])
            .arg(&dir)
            .args(args)
            .env_remove("FILAMENT_TOKEN")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        if let Some(t) = env {
            cmd.env("FILAMENT_TOKEN", t);
        }
        let mut child = cmd.spawn().expect("spawn filament serve");
        let mut first = String::new();
        let stderr = child.stderr.take().expect("piped stderr");
        std::io::BufRead::read_line(&mut std::io::BufReader::new(stderr), &mut first)
            .expect("read the first stderr line");
        let _ = child.kill();
        let _ = child.wait();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(
            first.starts_with("filament: listening on http://0.0.0.0:"),
            "serve on 0.0.0.0 with {what}: first stderr line {first:?}, expected the listening line"
        );
    }
}

/// On a terminal a run longer than a second draws its progress (cycle,
/// settling change) on stderr; the result JSON is still printed. The
/// terminal is the pseudo-terminal of `script` (util-linux); without it
/// the test says so and checks nothing.
#[test]
fn a_long_run_on_a_terminal_shows_progress() {
    if Command::new("script").arg("--version").output().is_err() {
        eprintln!("script (util-linux) not found: progress bar not checked");
        return;
    }
    // About 3 s: a fine resolution and a tolerance it cannot reach early.
    let spec = r#"{"drive": {"kind": "heave", "amplitude": 0.1}, "sp": 4.0, "beads": 200, "steps_per_cycle": 800, "cycles": 40, "tolerance": 1e-12, "error_estimate": false}"#;
    let path = spec_file("progress", spec);
    let cmdline = format!("{BIN} run {}", path.display());
    let out = Command::new("script")
        .args(["-qfec", &cmdline, "/dev/null"])
        .stdin(Stdio::null())
        .output()
        .expect("spawn script");
    let _ = std::fs::remove_file(&path);
    let tty = text(&out.stdout);
    assert!(
        out.status.success(),
        "run under script: {:?}; {tty}",
        out.status.code()
    );
    assert!(
        tty.contains("/40") && tty.contains("settling change"),
        "the terminal should show cycle N/40 and the settling change; measured {} bytes: {}",
        tty.len(),
        &tty[..tty.len().min(2000)]
    );
    assert!(
        tty.contains("\"cycle_averages\""),
        "the result JSON should follow"
    );
}

#[test]
fn serve_and_worker_help_document_the_store_flags_and_bad_values_fail() {
    for sub in ["serve", "worker"] {
        let out = run_args(&[sub, "--help"]);
        assert!(
            out.status.success(),
            "filament {sub} --help: {:?}",
            out.status
        );
        let help = text(&out.stdout);
        for needle in [
            "--store",
            "FILAMENT_STORE",
            "--lease-seconds",
            "--workers 0",
            "filament worker",
        ] {
            assert!(
                help.contains(needle),
                "filament {sub} --help: measured no {needle:?} in {help:?}"
            );
        }
    }
    for (args, flag) in [
        (&["worker", "--lease-seconds", "0"][..], "--lease-seconds"),
        (&["worker", "--workers", "0"][..], "--workers"),
        (&["worker", "--wokers", "2"][..], "--wokers"),
        (&["serve", "--lease-seconds", "soon"][..], "--lease-seconds"),
        (&["serve", "--workers", "-1"][..], "--workers"),
    ] {
        let line = failure_line(&format!("filament {args:?}"), &run_args(args));
        assert!(
            line.contains(flag),
            "filament {args:?}: measured {line:?}, expected a line naming {flag}"
        );
    }
    // A PostgreSQL that is not there: a one-line failure naming it.
    let line = failure_line(
        "filament worker --store postgres://nobody@127.0.0.1:1/none",
        &run_args(&["worker", "--store", "postgres://nobody@127.0.0.1:1/none"]),
    );
    assert!(
        line.contains("postgres"),
        "unreachable store: measured {line:?}, expected a line naming postgres"
    );
}
