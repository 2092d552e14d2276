//! Load a URDF and place its links: forward kinematics at a configuration.
//!
//! `cargo run -p kinetree-formats --example load_and_fk [MODEL.urdf]`

use kinetree::prelude::*;
use kinetree_formats::{parse_urdf, UrdfOptions};

pub fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A flag is no path: run by tests/examples.rs, the arguments are the
    // test harness's (`--quiet`, a filter's flags).
    let path = std::env::args()
        .nth(1)
        .filter(|a| !a.starts_with('-'))
        .unwrap_or_else(|| {
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../tests/data/urdf/branching_arm.urdf"
            )
            .into()
        });
    let loaded = parse_urdf(&std::fs::read_to_string(&path)?, &UrdfOptions::default())?;
    for w in &loaded.warnings {
        eprintln!("warning: {path}: {w}");
    }
    let model = &loaded.model;
    let mut data = Data::new(model);
    // Every joint at the middle of its limits (neutral where it has none).
    let mut q = configuration::neutral(model);
    for j in &model.joints()[1..] {
        let (lo, hi) = (model.lower()[j.idx_q], model.upper()[j.idx_q]);
        if j.nq == 1 && lo.is_finite() && hi.is_finite() {
            q[j.idx_q] = 0.5 * (lo + hi);
        }
    }
    frames_forward_kinematics(model, &mut data, &q)?;
    println!(
        "{} joints, nq {}, nv {}",
        model.njoints() - 1,
        model.nq(),
        model.nv()
    );
    for (frame, pose) in model.frames().iter().zip(&data.world_from_frame) {
        println!("{:>16} at {:?}", frame.name, pose.translation.0);
    }
    Ok(())
}
