//! `kinetree bench`: one line per algorithm.

#![allow(clippy::unwrap_used)]

mod common;

use common::{kinetree, stderr, stdout};

#[test]
fn bench_prints_one_line_per_algorithm() {
    let o = kinetree(&["bench", "builtin:arm6", "--iters", "20"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for name in [
        "fk_joints",
        "fk_frames",
        "jacobian_all",
        "frame_jacobian",
        "com",
    ] {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("no {name} in {out}"));
        let ns: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(ns > 0.0 && ns < 1e7, "{line}");
    }
}
