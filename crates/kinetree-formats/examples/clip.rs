//! A motion clip: read a BVH walk, and sample where a foot is over time.
//!
//! `cargo run -p kinetree-formats --example clip [FILE.bvh]`

use kinetree::animation::{Interpolation, Wrap};
use kinetree::prelude::*;
use kinetree_formats::bvh::parse_bvh;

pub fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A flag is no path: run by tests/examples.rs, the arguments are the
    // test harness's (`--quiet`, a filter's flags).
    let path = std::env::args()
        .nth(1)
        .filter(|a| !a.starts_with('-'))
        .unwrap_or_else(|| {
            concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/bvh/walk.bvh").into()
        });
    let bvh = parse_bvh(&std::fs::read_to_string(&path)?)?.bvh;
    let skeleton = bvh.skeleton(1.0)?;
    let clip = bvh.clip(&skeleton)?;
    let model = &skeleton.model;
    let foot = model
        .frame_id("LeftFoot")
        .or_else(|| model.frames().len().checked_sub(1))
        .unwrap_or(0);
    let mut q = vec![0.0; model.nq()];
    let mut data = Data::new(model);
    println!(
        "{} frames at {:.1} fps; {} at:",
        bvh.frame_count,
        1.0 / bvh.frame_time,
        model.frames()[foot].name
    );
    for k in 0..=8 {
        let t = 0.25 * k as Real;
        clip.sample(model, t, Interpolation::Cubic, Wrap::Clamp, &mut q)?;
        frames_forward_kinematics(model, &mut data, &q)?;
        println!(
            "  t = {t:.2} s: {:.1?}",
            data.world_from_frame[foot].translation.0
        );
    }
    Ok(())
}
