//! Shared helpers of the CLI tests: run the binary, read what it said.
#![allow(dead_code, clippy::unwrap_used)]

use std::io::Write;
use std::process::{Command, Output, Stdio};

/// The binary under test.
pub fn binary() -> &'static str {
    env!("CARGO_BIN_EXE_kinetree")
}

/// Runs `kinetree ARGS`, with `stdin` as its input when given.
pub fn kinetree(args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(binary())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    if let Some(input) = stdin {
        child
            .stdin
            .take()
            .unwrap()
            .write_all(input.as_bytes())
            .unwrap();
    } else {
        drop(child.stdin.take());
    }
    child.wait_with_output().unwrap()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The command fails with a message containing every needle, and does not panic.
#[track_caller]
pub fn fails_with(args: &[&str], stdin: Option<&str>, needles: &[&str]) {
    let o = kinetree(args, stdin);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} should fail");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr `{err}` lacks `{n}`");
    }
}

/// The command succeeds, and its stderr holds every needle (warnings).
#[track_caller]
pub fn warns(args: &[&str], stdin: Option<&str>, needles: &[&str]) -> Output {
    let o = kinetree(args, stdin);
    let err = stderr(&o);
    assert!(o.status.success(), "{args:?} should succeed: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
    o
}

/// A fresh, empty folder under the system's temporary folder.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("kinetree-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shared corpus, if it is there (see `kinetree_testkit`).
pub fn corpus() -> Option<std::path::PathBuf> {
    kinetree_testkit::corpus()
}

/// A time budget (ms) for IK runs whose answers are asserted: they are bounded
/// by `--max-restarts`, never by the clock of a loaded machine.
pub const GENEROUS_MS: &str = "60000";
