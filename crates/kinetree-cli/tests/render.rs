//! `kinetree plot`: effector positions, bad links named.

#![allow(clippy::unwrap_used)]

mod common;

use common::{corpus, fails_with, kinetree, stderr};

#[test]
fn plot_draws_effector_positions_and_names_bad_links() {
    let Some(c) = corpus() else { return };
    let bvh = c.join("bvh/01_01.bvh");
    let out = std::env::temp_dir().join(format!("kinetree-eff-{}.svg", std::process::id()));
    let o = kinetree(
        &[
            "plot",
            bvh.to_str().unwrap(),
            "--effectors",
            "LeftFoot",
            "--size",
            "800x400",
            "-o",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.contains(r#"width="800" height="400""#));
    for label in [
        "LeftFoot.x",
        "LeftFoot.y",
        "LeftFoot.z",
        "position (file units)",
        "time (s)",
    ] {
        assert!(svg.contains(label), "{label} missing");
    }
    fails_with(
        &[
            "plot",
            bvh.to_str().unwrap(),
            "--effectors",
            "Nose",
            "-o",
            out.to_str().unwrap(),
        ],
        None,
        &["no link or frame named `Nose`"],
    );
    fails_with(
        &["plot", bvh.to_str().unwrap(), "-o", "/tmp/x.gif"],
        None,
        &["must be a .png or .svg"],
    );
    fails_with(
        &["plot", "builtin:arm6", "-o", "/tmp/x.png"],
        None,
        &["needs a clip"],
    );
}
