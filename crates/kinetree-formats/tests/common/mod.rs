//! Shared helpers for tests that read the corpus.
#![allow(dead_code)]
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

/// The corpus folder: `KINETREE_CORPUS`, else `../shared/corpus` beside the
/// repository. `None` (with a message) when it is not there.
pub fn corpus_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("KINETREE_CORPUS") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus"),
    };
    if dir.join("urdf").is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipping: corpus not found at {} (set KINETREE_CORPUS)",
            dir.display()
        );
        None
    }
}

pub fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
