//! Center of mass of the whole model.

use crate::data::Data;
use crate::kinematics::forward_kinematics;
use crate::math::{DimError, Real, Vec3};
use crate::model::Model;

/// The center of mass in world axes (m), stored in `data.com` too. A massless
/// model has its center at the origin.
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[Real]) -> Result<Vec3, DimError> {
    forward_kinematics(model, data, q)?;
    let mut sum = Vec3::ZERO;
    let mut mass = 0.0;
    for (inertia, pose) in model.inertias.iter().zip(&data.world_from_joint).skip(1) {
        sum += pose.transform_point(inertia.com).scale(inertia.mass);
        mass += inertia.mass;
    }
    data.com = if mass > 0.0 {
        sum.scale(1.0 / mass)
    } else {
        Vec3::ZERO
    };
    Ok(data.com)
}
