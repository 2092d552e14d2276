//! The README's commands run as written, on a fresh clone: every line of its
//! `sh` blocks, in order, in a scratch folder that sees the repository's
//! `tests/` and `docs/examples/` (so commands may use files made by earlier
//! ones). The pictures they draw are the README's own, byte for byte.

#![allow(clippy::unwrap_used)]

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn repository() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The lines of every fenced block whose language is `sh`.
fn sh_lines(readme: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut inside = false;
    for line in readme.lines() {
        let fence = line.trim_start().starts_with("```");
        if fence {
            inside = !inside && line.trim() == "```sh";
            continue;
        }
        if inside && !line.trim().is_empty() && !line.trim_start().starts_with('#') {
            lines.push(line.trim_start_matches("$ ").to_string());
        }
    }
    lines
}

/// `kinetree …` of the README as this build's binary (`cargo run --release
/// -- …` is the same command).
fn as_run_here(line: &str) -> Option<String> {
    if line.starts_with("cargo install") || line.starts_with("cargo test") {
        return None; // the install and test commands: this test runs under them
    }
    if line.starts_with("python3 -m venv") || line.starts_with(".venv/bin/") {
        return None; // the Python package's install and tests: CI runs them (.ci/run)
    }
    Some(line.replace("cargo run --release -- ", "kinetree "))
}

/// `kinetree view`: serves until stopped, so it is started, asked for its
/// model, and stopped.
fn check_view(line: &str, dir: &Path) {
    let args: Vec<&str> = line.split_whitespace().skip(1).collect();
    // Port 0: the README's 8080 may be taken on a test machine.
    let mut child = Command::new(common::binary())
        .args(&args)
        .args(["--port", "0"])
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    out.read_line(&mut first).unwrap();
    let rest = first
        .split("http://127.0.0.1:")
        .nth(1)
        .unwrap_or_else(|| panic!("`{line}` printed no address: {first}"));
    let port: u16 = rest
        .split('/')
        .next()
        .and_then(|p| p.parse().ok())
        .unwrap_or_else(|| panic!("`{line}` printed no port: {first}"));
    let token = rest
        .split_whitespace()
        .next()
        .and_then(|u| u.split_once("?token="))
        .map_or("", |(_, t)| t);
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(
        s,
        "GET /api/model HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-Kinetree-Token: {token}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut answer = String::new();
    s.read_to_string(&mut answer).unwrap();
    assert!(answer.starts_with("HTTP/1.1 200"), "{line}: {answer}");
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn every_readme_command_runs_and_redraws_its_pictures() {
    let repo = repository();
    let readme = std::fs::read_to_string(repo.join("README.md")).unwrap();
    let dir = common::scratch("readme");
    // The repository's inputs, seen from the scratch folder; outputs stay there.
    std::os::unix::fs::symlink(repo.join("tests"), dir.join("tests")).unwrap();
    std::fs::create_dir_all(dir.join("docs/images")).unwrap();
    std::os::unix::fs::symlink(repo.join("docs/examples"), dir.join("docs/examples")).unwrap();
    let bin = PathBuf::from(common::binary());
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let lines = sh_lines(&readme);
    assert!(lines.len() >= 20, "{lines:?}");
    // The commands that draw from the corpus run where it is; without it
    // (and without CI) their pictures are the ones not compared.
    let corpus = kinetree_testkit::corpus_for("the README's pictures of corpus models");
    let mut not_drawn = Vec::new();
    let mut ran = 0;
    for line in &lines {
        let Some(command) = as_run_here(line) else {
            continue;
        };
        if command.contains("KINETREE_CORPUS") && corpus.is_none() {
            not_drawn.extend(command.split(" -o ").nth(1).map(|o| {
                let out = o.split_whitespace().next().unwrap_or("");
                out.trim_start_matches("docs/images/").to_string()
            }));
            continue;
        }
        if command.starts_with("kinetree view") {
            check_view(&command, &dir);
            ran += 1;
            continue;
        }
        assert!(
            command.starts_with("kinetree ") || command.contains("| kinetree "),
            "{command}"
        );
        let mut run = Command::new("bash");
        if let Some(c) = &corpus {
            run.env("KINETREE_CORPUS", c);
        }
        let o = run
            .args(["-o", "pipefail", "-c", &command])
            .current_dir(&dir)
            .env("PATH", &path)
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "`{line}` failed: {err}");
        assert!(!err.contains("panicked"), "`{line}`: {err}");
        ran += 1;
    }
    assert!(ran >= 20, "{ran} commands ran");
    // The pictures are the README's own.
    let mut pictures = 0;
    for e in std::fs::read_dir(repo.join("docs/images")).unwrap() {
        let name = e.unwrap().file_name();
        if not_drawn.iter().any(|n| *n == name.to_string_lossy()) {
            continue;
        }
        let drawn = std::fs::read(dir.join("docs/images").join(&name)).unwrap_or_else(|_| {
            panic!("{name:?} is in docs/images but no README command draws it")
        });
        let committed = std::fs::read(repo.join("docs/images").join(&name)).unwrap();
        assert!(
            drawn == committed,
            "{name:?} differs from what its README command draws"
        );
        pictures += 1;
    }
    assert_eq!(not_drawn.len(), if corpus.is_some() { 0 } else { 3 });
    assert_eq!(pictures, 10 - not_drawn.len());
    // The key file shown in the README is the one the tour solves.
    let shown = readme
        .split("```json\n")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    let file = std::fs::read_to_string(repo.join("docs/examples/keys.json")).unwrap();
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(shown).unwrap(),
        serde_json::from_str(&file).unwrap(),
    );
    assert_eq!(a, b, "README's key file and docs/examples/keys.json");
}
