//! `filament reproduce`: the experiments of Cosentino Lagomarsino, Capuani
//! and Lowe, "A simulation study of the dynamics of a driven filament in an
//! Aristotelian fluid", run again with this simulator.
//!
//! Ten experiments (`experiments`): the small-amplitude waveforms (fig. 2),
//! the velocity against Sp with the linear theory (fig. 3), Wiggins and
//! Goldstein's Y(Sp), equal and swapped drags, large amplitudes against Sp
//! ("largampli") and against amplitude ("ampli"), the large-amplitude
//! waveform ("largewave"), the torque drive at 60 degrees ("torque"), the
//! efficiency beyond those amplitudes, and the actin example. Each writes a
//! CSV and an SVG plot into the output directory, and `index.md` shows the
//! plots and a table: the paper's statement | our number with its estimated
//! error | agrees or differs.
//!
//! Every scene runs with its error estimate (`estimate`); the number
//! reported is the one the result reports (the Richardson-extrapolated one
//! with the estimated error of that extrapolation, unless the estimate says
//! why not; the raw main-run values and their errors are in the CSVs).
//! Resolutions: the full run takes the default bead count
//! (`model::default_beads`, sized for 1 % on its own) and 200 steps per
//! cycle (800 for large amplitudes at high Sp, where the end angle nears
//! 90 degrees and the time error grows; below Sp 2 the implicit
//! integrator's default rule); `--quick` takes 6 Sp + 21 beads (81 to 201)
//! and 100 steps (400; half the default rule below Sp 2), which the
//! extrapolation still brings within about 1 % at small amplitude.

mod experiments;
pub mod runner;

use crate::sim::theory::TheoryError;
use serde::Serialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How fine and how many: `Quick` is the coarse CI version.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Quick,
    Full,
}

/// Why a reproduction stopped: the output directory or one of the
/// experiments' files could not be made (the message names it), or the
/// linear theory an experiment compares with refused an input. A run that fails
/// is no error: the experiments report it in their tables.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// The output directory, or a file in it (CSV, SVG, `index.md`),
    /// could not be made.
    #[error("{}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A CSV's rows could not be encoded.
    #[error("{}: {source}", path.display())]
    Csv { path: PathBuf, source: csv::Error },
    /// The linear theory refused a scene an experiment compares with (the
    /// error names the field and its value).
    #[error(transparent)]
    Theory(#[from] TheoryError),
    /// A curve an experiment finds the maximum of had no points.
    #[error("{curve}: no points, so no maximum")]
    NoPeak { curve: &'static str },
}

/// What `filament reproduce` was asked for.
#[derive(Debug, Clone)]
pub struct Options {
    pub out: PathBuf,
    pub quick: bool,
}

/// Whether our number supports the paper's statement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Agrees,
    Differs,
    /// A number the paper does not state (context).
    Info,
}

impl Verdict {
    fn text(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Differs => "differs",
            Verdict::Info => "(no claim)",
        }
    }

    /// Agrees when `ok`.
    pub fn from(ok: bool) -> Self {
        if ok {
            Verdict::Agrees
        } else {
            Verdict::Differs
        }
    }
}

/// One row of the summary table.
#[derive(Debug, Clone)]
pub struct Row {
    /// Experiment number, 1 to 11 (11 past the paper).
    pub exp: u32,
    /// What the paper says.
    pub claim: String,
    /// Our number, with its estimated error.
    pub ours: String,
    pub verdict: Verdict,
    /// Where we differ, why we believe our number; else a remark.
    pub note: String,
}

/// What one experiment writes into `index.md`.
#[derive(Debug, Clone)]
pub struct Section {
    pub exp: u32,
    pub title: String,
    /// A paragraph: what was run and how to read the plot.
    pub text: String,
    /// (SVG file, caption).
    pub figures: Vec<(String, String)>,
    pub csvs: Vec<String>,
    pub rows: Vec<Row>,
}

/// What a reproduction produced.
#[derive(Debug, Clone)]
pub struct Summary {
    pub index: PathBuf,
    /// The summary table, Markdown.
    pub table: String,
    /// Distinct runs, and those that failed or did not converge.
    pub runs: usize,
    pub unstable: usize,
    pub wall_s: f64,
}

/// Context of the reports: the mode, every run's outcome, the output directory.
pub struct Ctx<'a> {
    pub mode: Mode,
    pub results: &'a runner::Results,
    pub out: &'a Path,
}

impl Ctx<'_> {
    /// Writes a file into the output directory.
    pub fn write(&self, name: &str, text: impl AsRef<[u8]>) -> Result<(), ReproduceError> {
        let path = self.out.join(name);
        std::fs::write(&path, text).map_err(|source| ReproduceError::Write { path, source })
    }

    /// Writes a CSV of `rows` with the `csv` crate: a header line of the
    /// row struct's field names (its serde names, in declaration order),
    /// then one line per row; numbers in their shortest round-trip form,
    /// `None` as an empty field. With no rows the file still has the
    /// header (taken from `T::default()`).
    pub fn csv<T: Serialize + Default>(
        &self,
        name: &str,
        rows: &[T],
    ) -> Result<(), ReproduceError> {
        let bytes = csv_bytes(rows).map_err(|source| ReproduceError::Csv {
            path: self.out.join(name),
            source,
        })?;
        self.write(name, bytes)
    }
}

/// The bytes of [`Ctx::csv`]'s file.
fn csv_bytes<T: Serialize + Default>(rows: &[T]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::with_capacity(64 * (rows.len() + 1)));
    if rows.is_empty() {
        w.serialize(T::default())?;
    }
    for r in rows {
        w.serialize(r)?;
    }
    let mut bytes = w.into_inner().map_err(|e| e.into_error())?;
    if rows.is_empty() {
        let header = bytes.iter().position(|&b| b == b'\n').map_or(0, |i| i + 1);
        bytes.truncate(header);
    }
    Ok(bytes)
}

/// Drops trailing zeros of a decimal (not of an exponent form).
fn trim(s: String) -> String {
    if s.contains('e') || !s.contains('.') {
        return s;
    }
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A number with `digits` significant digits (trailing zeros dropped).
fn significant(v: f64, digits: i32) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let d = (digits - 1 - a.log10().floor() as i32).max(0) as usize;
        trim(format!("{v:.d$}"))
    } else {
        let d = (digits - 1) as usize;
        format!("{v:.d$e}")
    }
}

/// A number with four significant digits (trailing zeros dropped).
pub fn g(v: f64) -> String {
    significant(v, 4)
}

/// A number with two significant digits (for errors; trailing zeros dropped).
pub fn g2(v: f64) -> String {
    significant(v, 2)
}

/// `value ± error`.
pub fn pm(v: f64, e: f64) -> String {
    format!("{} ± {}", g(v), g2(e))
}

/// A fraction as a percentage, `12.34 %`.
pub fn pct(x: f64) -> String {
    format!("{} %", g(100.0 * x))
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// Runs every experiment and writes the CSVs, the plots and `index.md`
/// into `opts.out`; `progress` gets a line per finished run.
pub fn run(opts: &Options, progress: &(dyn Fn(&str) + Sync)) -> Result<Summary, ReproduceError> {
    let started = Instant::now();
    let mode = if opts.quick { Mode::Quick } else { Mode::Full };
    std::fs::create_dir_all(&opts.out).map_err(|source| ReproduceError::Write {
        path: opts.out.clone(),
        source,
    })?;
    let mut plan = runner::Plan::default();
    let reports: Vec<Box<dyn experiments::Report>> = experiments::all()
        .iter()
        .map(|e| e.plan(mode, &mut plan))
        .collect();
    progress(&format!(
        "reproduce{}: {} distinct scenes on {} threads, output in {}",
        if opts.quick { " --quick" } else { "" },
        plan.len(),
        rayon::current_num_threads(),
        opts.out.display()
    ));
    let results = runner::run_all(&plan, progress);
    let ctx = Ctx {
        mode,
        results: &results,
        out: &opts.out,
    };
    let sections = reports
        .iter()
        .map(|r| r.report(&ctx))
        .collect::<Result<Vec<Section>, ReproduceError>>()?;
    let unstable = results.unstable();
    let wall_s = started.elapsed().as_secs_f64();
    let table = summary_table(&sections);
    let index = index_md(opts, &sections, &table, &results, &unstable, wall_s);
    ctx.write("index.md", &index)?;
    Ok(Summary {
        index: opts.out.join("index.md"),
        table,
        runs: results.len(),
        unstable: unstable.len(),
        wall_s,
    })
}

fn summary_table(sections: &[Section]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "| # | the paper says | ours (estimated error) | agrees? | why we believe ours / remark |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|");
    for s in sections {
        for r in &s.rows {
            let _ = writeln!(
                t,
                "| {} | {} | {} | {} | {} |",
                r.exp,
                cell(&r.claim),
                cell(&r.ours),
                r.verdict.text(),
                cell(&r.note)
            );
        }
    }
    t
}

fn index_md(
    opts: &Options,
    sections: &[Section],
    table: &str,
    results: &runner::Results,
    unstable: &[(&str, String)],
    wall_s: f64,
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# The one-armed swimmer, reproduced{}\n",
        if opts.quick { " (quick)" } else { "" }
    );
    let _ = writeln!(
        md,
        "M. Cosentino Lagomarsino, F. Capuani, C. P. Lowe, *A simulation study of the dynamics \
         of a driven filament in an Aristotelian fluid*, rerun with this crate's bead-rod model \
         and implicit integrator by `filament reproduce{}`.\n",
        if opts.quick { " --quick" } else { "" }
    );
    let _ = writeln!(
        md,
        "{} Wall time {:.0} s for {} distinct runs (their wall times, each on one thread \
         with its companions, add up to {:.0} s; more than the cores' time when other work \
         shares the machine).\n",
        crate::provenance::provenance(),
        wall_s,
        results.len(),
        results.summed_run_seconds()
    );
    let _ = writeln!(
        md,
        "Units (docs/model.md): L = k = xi_perp = 1, omega = Sp^4; velocities are swimming \
         velocities along the filament's mean axis, in filament lengths per cycle, negative \
         towards the driven end; drag ratio xi_perp / xi_par = 1.5 unless stated; efficiency \
         xi_par L U^2 / <P>, U per unit time. Every number is what the run reports: the \
         Richardson extrapolation of a run and its companion runs (twice and half the steps \
         and the links), given with the estimated error of that extrapolation, unless the \
         estimate did not trust it (then the raw value and its error); the main run's raw \
         value and its own error estimate are in the CSVs. Resolution: {}.\n",
        if opts.quick {
            "quick: 6 Sp + 21 beads (81 to 201), 100 steps per cycle (400 for large amplitudes \
             at high Sp; half the implicit default below Sp 2)"
        } else {
            "the default bead count 120 (1 + 0.3 Sp) (at most 1000), 200 steps per cycle \
             (800 for large amplitudes at high Sp; the implicit default below Sp 2)"
        }
    );
    let _ = writeln!(md, "## Summary\n\n{table}");
    for s in sections {
        let _ = writeln!(md, "## {}. {}\n\n{}\n", s.exp, s.title, s.text);
        for (f, caption) in &s.figures {
            let _ = writeln!(md, "![{caption}]({f})\n");
        }
        if !s.csvs.is_empty() {
            let links: Vec<String> = s.csvs.iter().map(|c| format!("[{c}]({c})")).collect();
            let _ = writeln!(md, "Data: {}\n", links.join(", "));
        }
    }
    let _ = writeln!(md, "## Runs that failed or did not converge\n");
    if unstable.is_empty() {
        let _ = writeln!(md, "None.");
    } else {
        for (spec, why) in unstable {
            let _ = writeln!(md, "- `{spec}`: {why}");
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(g(30.0), "30");
        assert_eq!(g(0.005), "0.005");
        assert_eq!(g(-0.09401234), "-0.09401");
        assert_eq!(g(6.533e-5), "6.533e-5");
        assert_eq!(g2(0.0013), "0.0013");
        assert_eq!(pm(4.0, 0.0031), "4 ± 0.0031");
        assert_eq!(pct(0.002104), "0.2104 %");
    }

    #[test]
    fn a_file_that_cannot_be_written_names_its_path() {
        #[derive(Serialize, Default)]
        struct Line {
            x: f64,
        }
        let results = runner::Results::default();
        let out = std::env::temp_dir()
            .join(format!("filament-no-such-dir-{}", std::process::id()))
            .join("below");
        let ctx = Ctx {
            mode: Mode::Quick,
            results: &results,
            out: &out,
        };
        let err = ctx
            .csv("lines.csv", &[Line { x: 1.0 }])
            .expect_err("a directory that does not exist");
        assert!(
            matches!(&err, ReproduceError::Write { path, .. } if path.ends_with("lines.csv")),
            "{err:?}"
        );
        assert!(err.to_string().contains("lines.csv"), "{err}");
    }
}
