//! Test support shared by kinetree's crates.
//!
//! The corpus (`../shared/corpus`, or the folder `KINETREE_CORPUS` names)
//! holds real robots and motion files with reference values from independent
//! implementations. The repository's own models and references make the
//! tests meaningful without it, but what needs the corpus cannot run without
//! it, and that must never look like a pass:
//!
//! - with `CI` set, a missing corpus fails the test, naming the folder;
//! - otherwise the test returns early and says so on the terminal (past
//!   the test harness's capture), one line per test not run.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Once;

/// The variable that names the corpus folder.
pub const CORPUS_VARIABLE: &str = "KINETREE_CORPUS";

/// The corpus folder, when it is there.
///
/// # Panics
/// When the corpus is missing and the `CI` variable is set: a CI run must
/// test everything.
pub fn corpus() -> Option<PathBuf> {
    corpus_for("the whole test")
}

/// Like [`corpus`], for a test whose other checks ran without it: `part`
/// says what was left out.
pub fn corpus_for(part: &str) -> Option<PathBuf> {
    let dir = corpus_location();
    if dir.join("urdf").is_dir() {
        return Some(dir);
    }
    let ci = std::env::var_os("CI").is_some_and(|v| !v.is_empty() && v != "false" && v != "0");
    if ci {
        panic!(
            "the corpus is required when CI is set, and it is not at {} (set {CORPUS_VARIABLE} to its folder)",
            dir.display()
        );
    }
    report_not_run(&dir, part);
    None
}

/// Where the corpus is looked for: `KINETREE_CORPUS`, else `../shared/corpus`
/// beside the repository.
pub fn corpus_location() -> PathBuf {
    match std::env::var_os(CORPUS_VARIABLE) {
        Some(d) => PathBuf::from(d),
        None => {
            // The repository's root, named plainly in messages.
            let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
            root.canonicalize().unwrap_or(root).join("../shared/corpus")
        }
    }
}

/// Writes to the process's stderr directly: the harness captures `eprintln!`
/// of passing tests, and a test not run must be seen.
fn report_not_run(dir: &std::path::Path, part: &str) {
    static HEADER: Once = Once::new();
    let mut err = std::io::stderr().lock();
    HEADER.call_once(|| {
        // Nothing to do if the terminal is gone: the test itself is unaffected.
        let _ = writeln!(
            err,
            "\nNOT RUN: the corpus is not at {} (set {CORPUS_VARIABLE}); these checks did not run:",
            dir.display()
        );
    });
    let thread = std::thread::current();
    let test = thread.name().unwrap_or("a test");
    let _ = writeln!(err, "  NOT RUN  {test} ({part})");
}

/// The text of a file, or a panic naming it (for test inputs that must exist).
pub fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The repository's own test data folder (`tests/data` at the repository root).
pub fn repository_data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data")
}

/// The names of the files in `dir` ending with `suffix`, sorted (a test's
/// inputs in a stable order).
///
/// # Panics
/// When `dir` cannot be read: a test's input folder must exist.
pub fn files_ending(dir: &std::path::Path, suffix: &str) -> Vec<String> {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(suffix))
        .collect();
    names.sort();
    names
}
