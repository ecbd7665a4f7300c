//! Behaviour checked: every example output in `api/README.md` and the
//! README is what the documented commands print. Each `sh` block of
//! `api/README.md`, and the README's "With curl" block, runs in order in
//! one bash session against a fresh server (as a reader would run them,
//! from a directory holding the repository's `api/`), and each command's
//! shown output (the `# ` lines under it) must match what it printed: in
//! order, `...` standing for anything, a number equal to the digits shown
//! (rounded), whitespace aside, a trailing note after three spaces (`
//! (409)`) left out. The README's result JSON is `filament run` of the spec
//! it names. With `FILAMENT_DOCS_PRINT=1` each command's output is printed,
//! to write the examples from.

use crate::helpers::*;
use std::collections::HashSet;
use std::path::Path;
use std::process::Command;

const REPO: &str = env!("CARGO_MANIFEST_DIR");

/// One command of a shell block and the output shown under it.
#[derive(Debug)]
struct Example {
    /// The file and line of the command, for messages.
    place: String,
    command: String,
    shown: Vec<String>,
}

/// The lines of every fenced block of `lang` in `markdown`, with the
/// number of each block's first line.
fn blocks(markdown: &str, lang: &str) -> Vec<(usize, Vec<String>)> {
    let mut out = Vec::new();
    let mut current: Option<(usize, Vec<String>)> = None;
    for (i, line) in markdown.lines().enumerate() {
        match &mut current {
            None if line.trim_end() == format!("```{lang}") => current = Some((i + 2, Vec::new())),
            Some(_) if line.trim_end() == "```" => out.extend(current.take()),
            Some((_, lines)) => lines.push(line.to_string()),
            None => {}
        }
    }
    out
}

/// A shown line without its `# ` and without a trailing note.
fn shown_line(line: &str) -> String {
    let text = line.strip_prefix('#').unwrap_or(line);
    let text = text.strip_prefix(' ').unwrap_or(text);
    match text.find("   (") {
        Some(i) if text.trim_end().ends_with(')') => text[..i].to_string(),
        _ => text.to_string(),
    }
}

/// The commands of the `sh` blocks of `file` and their shown outputs.
fn examples(file: &str, markdown: &str) -> Vec<Example> {
    let mut out: Vec<Example> = Vec::new();
    for (first, lines) in blocks(markdown, "sh") {
        let mut continued = false;
        for (k, line) in lines.iter().enumerate() {
            let output = line.starts_with('#') && !continued;
            match out.last_mut() {
                Some(e) if continued => {
                    e.command.push('\n');
                    e.command.push_str(line);
                }
                Some(e) if output && e.place.starts_with(&format!("{file}:")) => {
                    e.shown.push(shown_line(line));
                }
                _ if output || line.trim().is_empty() => {}
                _ => out.push(Example {
                    place: format!("{file}:{}", first + k),
                    command: line.clone(),
                    shown: Vec::new(),
                }),
            }
            continued = !output && line.trim_end().ends_with('\\');
        }
        // A block's last command takes no output from the next block.
        out.push(Example {
            place: String::new(),
            command: String::new(),
            shown: Vec::new(),
        });
    }
    out.retain(|e| !e.command.is_empty());
    out
}

/// A piece of a shown line: text, anything (`...`), or a number and the
/// half of its last digit's unit.
#[derive(Debug)]
enum Piece {
    Text(String),
    Any,
    Number(f64, f64),
}

/// The length of the number at the start of `s`, if one is there.
fn number_at(s: &[u8]) -> Option<usize> {
    let mut i = usize::from(s.first() == Some(&b'-'));
    let digits = |s: &[u8], mut i: usize| {
        while s.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        i
    };
    let start = i;
    i = digits(s, i);
    if i == start {
        return None;
    }
    if s.get(i) == Some(&b'.') && s.get(i + 1).is_some_and(u8::is_ascii_digit) {
        i = digits(s, i + 1);
    }
    if matches!(s.get(i), Some(b'e' | b'E')) {
        let sign = usize::from(matches!(s.get(i + 1), Some(b'-' | b'+')));
        let end = digits(s, i + 1 + sign);
        if end > i + 1 + sign {
            i = end;
        }
    }
    Some(i)
}

/// Half the unit of the last digit of the number `text`.
fn half_unit(text: &str) -> f64 {
    let (mantissa, exp) = match text.find(['e', 'E']) {
        Some(i) => (&text[..i], text[i + 1..].parse::<i32>().unwrap_or(0)),
        None => (text, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    0.5 * 10f64.powi(exp - decimals) * (1.0 + 1e-9)
}

/// The pieces of a shown text, whitespace removed.
fn pieces(shown: &str) -> Vec<Piece> {
    let s: String = shown.chars().filter(|c| !c.is_whitespace()).collect();
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut text = String::new();
    let mut i = 0;
    while i < b.len() {
        let boundary = i == 0 || b":,[({=".contains(&b[i - 1]);
        if s[i..].starts_with("...") {
            out.push(Piece::Text(std::mem::take(&mut text)));
            out.push(Piece::Any);
            i += 3;
        } else if let Some(n) = number_at(&b[i..]).filter(|_| boundary) {
            out.push(Piece::Text(std::mem::take(&mut text)));
            let t = &s[i..i + n];
            out.push(Piece::Number(t.parse().unwrap_or(f64::NAN), half_unit(t)));
            i += n;
        } else {
            let c = s[i..].chars().next().unwrap_or_default();
            text.push(c);
            i += c.len_utf8();
        }
    }
    out.push(Piece::Text(text));
    out.retain(|p| !matches!(p, Piece::Text(t) if t.is_empty()));
    out
}

/// Whether `pieces[k..]` match `actual` from `at` on (the rest of `actual`
/// is free); `failed` remembers the states that did not.
fn fits(
    pieces: &[Piece],
    k: usize,
    actual: &str,
    at: usize,
    failed: &mut HashSet<(usize, usize)>,
) -> Option<usize> {
    if k == pieces.len() {
        return Some(at);
    }
    if failed.contains(&(k, at)) {
        return None;
    }
    let found = match &pieces[k] {
        Piece::Text(t) => actual[at..]
            .starts_with(t.as_str())
            .then(|| fits(pieces, k + 1, actual, at + t.len(), failed))
            .flatten(),
        Piece::Number(v, tol) => number_at(&actual.as_bytes()[at..]).and_then(|n| {
            let got: f64 = actual[at..at + n].parse().ok()?;
            ((got - v).abs() <= tol.max(v.abs() * 1e-12))
                .then(|| fits(pieces, k + 1, actual, at + n, failed))
                .flatten()
        }),
        Piece::Any => (at..=actual.len())
            .filter(|&q| actual.is_char_boundary(q))
            .find_map(|q| fits(pieces, k + 1, actual, q, failed)),
    };
    if found.is_none() {
        failed.insert((k, at));
    }
    found
}

/// Checks that the shown lines match `actual` in order; the first line
/// that does not, otherwise.
fn check_shown(shown: &[String], actual: &str) -> Result<(), String> {
    let actual: String = actual.chars().filter(|c| !c.is_whitespace()).collect();
    let mut at = 0;
    for line in shown {
        let p = pieces(line);
        if p.is_empty() {
            continue;
        }
        let mut failed = HashSet::new();
        let start = (at..=actual.len())
            .filter(|&q| actual.is_char_boundary(q))
            .find_map(|q| fits(&p, 0, &actual, q, &mut failed).map(|end| (q, end)));
        match start {
            Some((_, end)) => at = end,
            None => return Err(line.clone()),
        }
    }
    Ok(())
}

/// Runs the commands in one bash session in `dir`, with `BASE` the
/// server's URL (and the documented address replaced by it); the output
/// (stdout and stderr) of each.
fn run_session(examples: &[Example], base: &str, dir: &Path) -> Vec<String> {
    let mut script = String::from("set +e\n");
    for (i, e) in examples.iter().enumerate() {
        let command = e.command.replace("http://127.0.0.1:8080", base);
        script.push_str(&format!("printf '\\n@@{i}@@\\n'\n{{ {command}\n}} 2>&1\n"));
    }
    script.push_str("printf '\\n@@end@@\\n'\n");
    let out = Command::new("bash")
        .arg("-c")
        .arg(&script)
        .current_dir(dir)
        .env("BASE", base)
        .env_remove("FILAMENT_TOKEN")
        .output()
        .expect("run bash");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    (0..examples.len())
        .map(|i| {
            let start = format!("\n@@{i}@@\n");
            let end = format!("\n@@{}@@\n", i + 1);
            text.split_once(&start)
                .map(|(_, rest)| rest.split_once(&end).map_or(rest, |(a, _)| a))
                .map(|s| {
                    s.split("\n@@end@@\n")
                        .next()
                        .unwrap_or_default()
                        .to_string()
                })
                .unwrap_or_default()
        })
        .collect()
}

/// Commands a reader runs that the test does itself: starting the service
/// (the test's server stands in) and naming its address.
fn runs_here(command: &str) -> bool {
    !(command.starts_with("cargo ") || command.starts_with("BASE="))
}

/// Checks each example's shown output against its run, failing with every
/// mismatch at once.
fn check_examples(examples: &[Example], outputs: &[String]) {
    let print = std::env::var_os("FILAMENT_DOCS_PRINT").is_some();
    let mut wrong = Vec::new();
    for (e, out) in examples.iter().zip(outputs) {
        if print {
            println!("==== {} {}\n{out}", e.place, e.command);
        }
        if let Err(line) = check_shown(&e.shown, out) {
            wrong.push(format!(
                "{}: `{}` shows {line:?}, which its output does not have:\n{out}",
                e.place, e.command
            ));
        }
    }
    check(
        wrong.is_empty(),
        "documented outputs",
        &wrong,
        "every one as run",
    );
}

/// A directory with the repository's `api/` in it, to run the examples from.
fn workdir(dir: &TempDir) -> std::path::PathBuf {
    let work = dir.path().join("walk");
    std::fs::create_dir_all(&work).expect("create the working directory");
    std::os::unix::fs::symlink(Path::new(REPO).join("api"), work.join("api")).expect("link api/");
    work
}

#[test]
fn the_api_walkthrough_prints_what_it_shows() {
    let _cpu = cpu_heavy();
    let markdown =
        std::fs::read_to_string(Path::new(REPO).join("api/README.md")).expect("api/README.md");
    let examples: Vec<Example> = examples("api/README.md", &markdown)
        .into_iter()
        .filter(|e| runs_here(&e.command))
        .collect();
    let dir = TempDir::new("documented");
    let server = spawn_server(dir.path(), &[]);
    let outputs = run_session(&examples, &server.url(), &workdir(&dir));
    check_examples(&examples, &outputs);
    let shown = examples.iter().filter(|e| !e.shown.is_empty()).count();
    check(
        shown >= 30,
        "examples with output in api/README.md",
        shown,
        "at least 30",
    );
}

#[test]
fn the_readme_examples_print_what_they_show() {
    let _cpu = cpu_heavy();
    let markdown = std::fs::read_to_string(Path::new(REPO).join("README.md")).expect("README.md");
    // The section's first block: the others (a container's) run nothing here.
    let curl = markdown
        .split_once("### With curl")
        .and_then(|(_, rest)| rest.split_once("```sh"))
        .and_then(|(_, rest)| rest.split_once("\n```"))
        .map(|(block, _)| format!("```sh{block}\n```\n"))
        .unwrap_or_default();
    let examples = examples("README.md (With curl)", &curl);
    check(
        examples.iter().any(|e| !e.shown.is_empty()),
        "the README's curl examples",
        &examples,
        "commands with their output",
    );
    let dir = TempDir::new("documented-readme");
    let server = spawn_server(dir.path(), &[]);
    let outputs = run_session(&examples, &server.url(), &workdir(&dir));
    check_examples(&examples, &outputs);

    // The result: `filament run` of the spec the README names under it.
    let spec = r#"{"drive": {"kind": "torque", "max_angle_deg": 60}, "sp": 2, "outputs":
{"waveform": {"snapshots": 12}}}"#;
    check(
        markdown.contains(&format!("(`{spec}`")),
        "the README names the result's spec",
        spec,
        "quoted under the result",
    );
    let result = markdown
        .split_once("## The result")
        .map(|(_, rest)| blocks(rest, "json"))
        .and_then(|b| b.into_iter().next())
        .map(|(_, lines)| lines)
        .unwrap_or_default();
    let out = cli_run(&spec.replace('\n', " "));
    if std::env::var_os("FILAMENT_DOCS_PRINT").is_some() {
        println!("==== README result\n{out}");
    }
    if let Err(line) = check_shown(&result, &out) {
        check(
            false,
            "the README's result",
            line,
            "as filament run prints it",
        );
    }
}

/// The README's RPY example: `filament run api/job_rpy.json` prints what
/// its block shows (the model echoed, gamma(a), the velocity, the
/// resolution the solver chose).
#[test]
fn the_readme_rpy_example_prints_what_it_shows() {
    let markdown = std::fs::read_to_string(Path::new(REPO).join("README.md")).expect("README.md");
    let section = markdown
        .split_once("### Hydrodynamic interactions")
        .map(|(_, rest)| rest)
        .unwrap_or_default();
    let example = examples("README.md (Hydrodynamic interactions)", section)
        .into_iter()
        .next();
    let Some(example) = example.filter(|e| e.command.starts_with("filament run api/job_rpy.json"))
    else {
        panic!("the README's RPY section has no `filament run api/job_rpy.json` block");
    };
    let spec = std::fs::read_to_string(Path::new(REPO).join("api/job_rpy.json"))
        .expect("api/job_rpy.json");
    let out = cli_run(&spec);
    if let Err(line) = check_shown(&example.shown, &out) {
        check(
            false,
            "the README's RPY example",
            line,
            "as filament run prints it",
        );
    }
}

#[test]
fn shown_outputs_match_by_their_rules() {
    let ok = |shown: &[&str], actual: &str| {
        check_shown(
            &shown.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            actual,
        )
    };
    assert_eq!(
        ok(
            &[r#"{"a":-0.006486,"b":"x"}"#],
            r#"{"a":-0.0064862,"b":"x"}"#
        ),
        Ok(())
    );
    assert!(ok(&[r#"{"a":-0.006486}"#], r#"{"a":-0.0064962}"#).is_err());
    assert_eq!(
        ok(&["{\"id\":\"...\",\"n\":2}"], r#"{"id":"job-1","n":2}"#),
        Ok(())
    );
    assert_eq!(
        ok(&["first", "...", "third 3"], "first\nsecond\nthird 3\n"),
        Ok(())
    );
    assert!(ok(&["third", "first"], "first\nthird\n").is_err());
    assert!(ok(&["outside [0.5, 3]"], "outside [1, 4]").is_err());
    assert_eq!(shown_line("# {\"e\":1}   (409)"), "{\"e\":1}");
    assert_eq!(ok(&["1.2e-5"], "1.23e-5"), Ok(()));
    assert!(ok(&["1.2e-5"], "1.26e-5").is_err());
    let ex = examples(
        "t",
        "```sh\nA=$(curl \\\n  x)\n# out\ncurl y   # a note\n# one\n# two\n```\n```sh\nz\n```\n",
    );
    let got: Vec<(&str, usize)> = ex
        .iter()
        .map(|e| (e.command.as_str(), e.shown.len()))
        .collect();
    assert_eq!(
        got,
        [("A=$(curl \\\n  x)", 1), ("curl y   # a note", 2), ("z", 0)]
    );
}
