//! Shared helpers for tests that read the corpus.
#![allow(dead_code)]
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

/// The corpus folder, or `None` (said on the terminal; a failure with `CI`
/// set) when it is not there.
pub fn corpus_dir() -> Option<PathBuf> {
    kinetree_testkit::corpus()
}

pub fn read(path: &std::path::Path) -> String {
    kinetree_testkit::read(path)
}
