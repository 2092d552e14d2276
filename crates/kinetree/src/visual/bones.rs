//! Shaded bones for skeletons that have no geometry (BVH, the built-ins):
//! a tapered octahedron from each joint to each joint below it, and to
//! each end frame, so that a skeleton reads in 3D.

use std::sync::Arc;

use crate::math::{Mat3, Real, Vec3};
use crate::mesh::TriangleMesh;
use crate::model::{FrameKind, Model};
use crate::spatial::Pose;

use super::{Rgba, Visual, VisualShape};

/// A bone's widest half-width for its length.
const BONE_WIDTH: Real = 0.1;
/// Where along the bone it is widest (a fraction of its length).
const BONE_WAIST: Real = 0.2;
/// Bones shorter than this (m, or the file's units) are not drawn.
const SHORTEST_BONE: Real = 1e-6;

/// A bone for every parent–child pair of joints and every end frame
/// (a link or operational frame on a joint with no joint below it), in
/// `color`; left-side bones (names with `left`/`Left`/`L_`/`l_` …) a shade
/// darker, so that left and right limbs can be told apart.
pub fn bone_visuals(model: &Model, color: Rgba) -> Vec<Visual> {
    let unit = Arc::new(unit_bone());
    let mut out = Vec::new();
    let mut push = |joint: usize, end: Vec3, name: &str| {
        let length = end.norm();
        if length < SHORTEST_BONE {
            return;
        }
        let z = end.scale(1.0 / length);
        let x = perpendicular(z);
        let y = z.cross(x);
        let w = BONE_WIDTH * length;
        let rotation = Mat3([
            [x[0] * w, y[0] * w, z[0] * length],
            [x[1] * w, y[1] * w, z[1] * length],
            [x[2] * w, y[2] * w, z[2] * length],
        ]);
        // The scale goes into the vertices: placements stay rigid.
        let mesh = TriangleMesh {
            vertices: unit.vertices.iter().map(|v| rotation * *v).collect(),
            triangles: unit.triangles.clone(),
        };
        let shade = if is_left(name) { 0.75 } else { 1.0 };
        out.push(Visual {
            name: format!("bone:{name}"),
            joint,
            link: None,
            placement: Pose::IDENTITY,
            shape: VisualShape::Mesh(Arc::new(mesh)),
            color: [
                color[0] * shade,
                color[1] * shade,
                color[2] * shade,
                color[3],
            ],
        });
    };
    let joints = model.joints();
    for j in joints.iter().skip(1).filter(|j| j.parent != 0) {
        push(j.parent, j.placement.translation, &j.name);
    }
    for f in model.frames() {
        let leaf = matches!(f.kind, FrameKind::Body | FrameKind::Operational)
            && f.parent_joint != 0
            && !joints.iter().any(|j| j.parent == f.parent_joint);
        if leaf {
            push(f.parent_joint, f.placement.translation, &f.name);
        }
    }
    out
}

/// A bone of length 1 along z and half-width 1 at its waist.
fn unit_bone() -> TriangleMesh {
    let vertices = vec![
        Vec3::ZERO,
        Vec3::new(1.0, 0.0, BONE_WAIST),
        Vec3::new(0.0, 1.0, BONE_WAIST),
        Vec3::new(-1.0, 0.0, BONE_WAIST),
        Vec3::new(0.0, -1.0, BONE_WAIST),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    let mut triangles = Vec::new();
    for k in 0..4u32 {
        let (a, b) = (1 + k, 1 + (k + 1) % 4);
        triangles.push([0, b, a]);
        triangles.push([5, a, b]);
    }
    TriangleMesh {
        vertices,
        triangles,
    }
}

/// A unit vector perpendicular to unit `z`.
fn perpendicular(z: Vec3) -> Vec3 {
    let helper = if z[0].abs() < 0.9 { Vec3::X } else { Vec3::Y };
    z.cross(helper).normalized().unwrap_or(Vec3::X)
}

/// Whether a name marks the left side: `left`, `Left`, `L_`, `l_`, `_l`, `.L`, `LeftUpLeg` …
fn is_left(name: &str) -> bool {
    let lower = name.to_ascii_lowercase();
    lower.contains("left")
        || name.starts_with("L_")
        || name.starts_with("l_")
        || name.starts_with('L') && name[1..].starts_with(|c: char| c.is_ascii_uppercase())
        || lower.ends_with("_l")
        || lower.ends_with(".l")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::builtin;

    #[test]
    fn each_bone_spans_its_joint_pair_and_left_is_darker() {
        let model = builtin::humanoid();
        let bones = bone_visuals(&model, [0.8, 0.8, 0.8, 1.0]);
        assert!(bones.len() >= model.njoints() - 2, "{}", bones.len());
        for b in &bones {
            let VisualShape::Mesh(m) = &b.shape else {
                panic!("a bone is a mesh")
            };
            // Base at the joint, tip at the child: the farthest vertex is the bone's end.
            assert_eq!(m.vertices[0], Vec3::ZERO);
            let tip = m.vertices[5];
            let joint_end = model
                .joints()
                .iter()
                .filter(|j| j.parent == b.joint)
                .map(|j| j.placement.translation)
                .chain(
                    model
                        .frames()
                        .iter()
                        .filter(|f| f.parent_joint == b.joint)
                        .map(|f| f.placement.translation),
                )
                .any(|p| (p - tip).norm() < 1e-12);
            assert!(joint_end, "{}: tip {tip:?} is no child's origin", b.name);
        }
        let left = bones.iter().find(|b| b.name.contains("left")).unwrap();
        let right = bones.iter().find(|b| b.name.contains("right")).unwrap();
        assert!(left.color[0] < right.color[0]);
        assert!(is_left("LeftUpLeg") && is_left("L_Hip") && is_left("hip.L"));
        assert!(!is_left("Lower") && !is_left("RightArm") && !is_left("Leg"));
    }
}
