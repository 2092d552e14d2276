//! Dynamics: the torques for an acceleration (RNEA), the acceleration they
//! give back (ABA), and the mass matrix (CRBA), on the project's own arm.
//!
//! `cargo run -p kinetree-formats --example dynamics`

use kinetree::prelude::*;
use kinetree_formats::{parse_urdf, UrdfOptions};

pub fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/urdf/branching_arm.urdf"
    );
    let model = parse_urdf(&std::fs::read_to_string(path)?, &UrdfOptions::default())?.model;
    let mut data = Data::new(&model);
    let q = configuration::neutral(&model);
    let v: Vec<Real> = (0..model.nv()).map(|i| 0.1 * i as Real).collect();
    let a: Vec<Real> = (0..model.nv()).map(|i| 1.0 - 0.2 * i as Real).collect();
    let tau = rnea(&model, &mut data, &q, &v, &a, None)?.to_vec();
    let back = aba(&model, &mut data, &q, &v, &tau, None)?.to_vec();
    let worst = a
        .iter()
        .zip(&back)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, Real::max);
    println!("tau = {tau:.4?}");
    println!("aba(rnea(a)) differs from a by at most {worst:.1e}");
    let m = crba(&model, &mut data, &q)?;
    println!(
        "mass matrix diagonal: {:.4?}",
        (0..model.nv())
            .map(|i| m[i * model.nv() + i])
            .collect::<Vec<_>>()
    );
    Ok(())
}
