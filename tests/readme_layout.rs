//! The README's Layout section matches the tree: every source file under
//! `src/` is named there (by file name, or its folder for a `mod.rs`), and
//! every `*.rs` the section names exists, so neither a new module nor a
//! removed one goes unnoticed.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read src/").flatten() {
        let p = entry.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn readme_layout_names_every_source_file_and_nothing_else() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let layout = readme
        .split_once("## Layout")
        .map(|(_, rest)| rest)
        .expect("a Layout section");
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    let name = |p: &Path| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    for f in &files {
        let n = name(f);
        let folder = f
            .parent()
            .and_then(|d| d.strip_prefix(root).ok())
            .map(|d| format!("{}/", d.display()))
            .unwrap_or_default();
        let last = folder
            .trim_end_matches('/')
            .rsplit('/')
            .next()
            .unwrap_or("")
            .to_string()
            + "/";
        assert!(
            layout.contains(&n)
                || (n == "mod.rs" && (layout.contains(&folder) || layout.contains(&last))),
            "{} is not in the README's Layout",
            f.display()
        );
    }
    let mut known: Vec<String> = files.iter().map(|f| name(f)).collect();
    for dir in ["tests", "examples"] {
        let mut more = Vec::new();
        rust_files(&root.join(dir), &mut more);
        known.extend(more.iter().map(|f| name(f)));
    }
    known.push("build.rs".into());
    for word in layout.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.')) {
        if let Some(stem) = word.strip_suffix(".rs") {
            if !stem.is_empty() {
                assert!(
                    known.iter().any(|k| k == word),
                    "the README's Layout names {word}, which is not in the tree"
                );
            }
        }
    }
}
