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

#[test]
fn bench_batch_prints_nanoseconds_per_configuration_and_the_work_done() {
    let o = kinetree(
        &[
            "bench",
            "builtin:arm6",
            "--iters",
            "40",
            "--batch",
            "13",
            "--threads",
            "2",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("batch n=13 threads=2"), "{out}");
    for name in ["fk_frames", "frame_jacobian", "com", "rnea", "aba", "crba"] {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("batch_{name} ")))
            .unwrap_or_else(|| panic!("no batch_{name} in {out}"));
        let ns: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(ns > 0.0 && ns < 1e7, "{line}");
        let flops = out
            .lines()
            .find(|l| l.starts_with("batch flops per configuration:"))
            .and_then(|l| l.split(&format!(" {name}=")).nth(1))
            .and_then(|rest| rest.split_whitespace().next())
            .unwrap_or_else(|| panic!("no {name} count in {out}"));
        assert!(flops.parse::<u64>().unwrap() > 100, "{name}={flops}");
    }
    // A batch of no configurations is refused by name.
    let o = kinetree(&["bench", "builtin:arm6", "--batch", "0"], None);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--batch"), "{}", stderr(&o));
}
