//! What `crate::model::joint::JointMotion` computes, in lanes: a joint's
//! transform for each lane's `q`, its motion subspace applied to a
//! velocity-sized vector, and its columns in world axes.

// Index loops, not iterator closures: everything here must inline into the
// AVX2 context (see driver.rs), and closures are where inlining stops.
#![allow(clippy::needless_range_loop)]

use super::algebra::{LPose, Spatial, M3, V3};
use super::lanes::{fma, Lane};
use crate::model::joint::JointMotion;
use crate::model::Joint;
use crate::spatial::Pose;

/// The joint's slice of `q` (or of any vector) in lanes: entry `k` of the
/// joint is `x[k]`.
pub(crate) type JointValues<'a, L> = &'a [L];

/// The rotation of a unit quaternion `[x, y, z, w]` (not renormalised, as
/// `Quat::to_rotation`).
#[inline(always)]
fn quat_rotation<L: Lane>(q: &[L]) -> M3<L> {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    let two = L::splat(2.0);
    let one = L::splat(1.0);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (w * x, w * y, w * z);
    M3([
        [one - two * (yy + zz), two * (xy - wz), two * (xz + wy)],
        [two * (xy + wz), one - two * (xx + zz), two * (yz - wx)],
        [two * (xz - wy), two * (yz + wx), one - two * (xx + yy)],
    ])
}

/// The rotation by the angle with sine `s` and cosine `c` about a constant unit axis.
#[inline(always)]
fn axis_rotation<L: Lane>(axis: crate::math::Vec3, s: L, c: L) -> M3<L> {
    let [x, y, z] = [
        L::splat(axis.0[0]),
        L::splat(axis.0[1]),
        L::splat(axis.0[2]),
    ];
    let t = L::splat(1.0) - c;
    M3([
        [
            fma(t * x, x, c),
            fma(t * x, y, -(s * z)),
            fma(t * x, z, s * y),
        ],
        [
            fma(t * x, y, s * z),
            fma(t * y, y, c),
            fma(t * y, z, -(s * x)),
        ],
        [
            fma(t * x, z, -(s * y)),
            fma(t * y, z, s * x),
            fma(t * z, z, c),
        ],
    ])
}

/// Columns `u` and `v` of `a` turned by the angle (`s`, `c`): right-multiplying
/// by a rotation about the third axis only mixes the other two columns.
#[inline(always)]
fn mix_columns<L: Lane>(a: &mut M3<L>, axis: usize, s: L, c: L) {
    match axis {
        0 => mix::<L, 1, 2>(a, s, c),
        1 => mix::<L, 2, 0>(a, s, c),
        _ => mix::<L, 0, 1>(a, s, c),
    }
}

/// [`mix_columns`] with the columns fixed at compile time: indices chosen at
/// run time keep the matrix in memory, and reading it back whole after
/// element-wise writes stalls the loads (the single-lane path ran 1.4× the
/// scalar one).
#[inline(always)]
fn mix<L: Lane, const U: usize, const V: usize>(a: &mut M3<L>, s: L, c: L) {
    for row in a.0.iter_mut() {
        let (x, y) = (row[U], row[V]);
        row[U] = fma(x, c, y * s);
        row[V] = fma(y, c, -(x * s));
    }
}

/// `M(q)`: the child frame in the joint's own frame.
#[inline(always)]
fn joint_pose<L: Lane>(motion: &JointMotion, q: JointValues<L>) -> LPose<L> {
    match *motion {
        JointMotion::Universe => LPose::identity(),
        JointMotion::RevoluteX | JointMotion::RevoluteY | JointMotion::RevoluteZ => {
            let (s, c) = q[0].sin_cos();
            let mut r = M3::identity();
            mix_columns(&mut r, motion.axis_index(), s, c);
            LPose {
                rotation: r,
                translation: V3::zero(),
            }
        }
        JointMotion::Revolute(axis) => {
            let (s, c) = q[0].sin_cos();
            LPose {
                rotation: axis_rotation(axis, s, c),
                translation: V3::zero(),
            }
        }
        JointMotion::Prismatic(axis) => LPose {
            rotation: M3::identity(),
            translation: V3::splat(axis).scale(q[0]),
        },
        JointMotion::Spherical => LPose {
            rotation: quat_rotation(&q[0..4]),
            translation: V3::zero(),
        },
        JointMotion::Planar { u, w, n } => {
            let (s, c) = q[2].sin_cos();
            LPose {
                rotation: axis_rotation(n, s, c),
                translation: V3::splat(u).scale_add(q[0], V3::splat(w).scale(q[1])),
            }
        }
        JointMotion::Floating => LPose {
            rotation: quat_rotation(&q[3..7]),
            translation: V3([q[0], q[1], q[2]]),
        },
    }
}

/// `placement · m` for a constant placement.
#[inline(always)]
fn const_compose<L: Lane>(p: &Pose, m: &LPose<L>) -> LPose<L> {
    if p.is_identity() {
        return *m;
    }
    let r = M3::splat(&p.rotation);
    LPose {
        rotation: r.mul_mat(&m.rotation),
        translation: r.mul_vec(m.translation).add(V3::splat(p.translation)),
    }
}

/// `parent_from_child = placement · M(q)`.
#[inline(always)]
pub(crate) fn local_pose<L: Lane>(j: &Joint, q: JointValues<L>) -> LPose<L> {
    let p = &j.placement;
    match j.motion {
        JointMotion::RevoluteX | JointMotion::RevoluteY | JointMotion::RevoluteZ => {
            let (s, c) = q[0].sin_cos();
            let mut r = M3::splat(&p.rotation);
            mix_columns(&mut r, j.motion.axis_index(), s, c);
            LPose {
                rotation: r,
                translation: V3::splat(p.translation),
            }
        }
        JointMotion::Prismatic(axis) => LPose {
            rotation: M3::splat(&p.rotation),
            translation: V3::splat(p.rotation.mul_vec(axis))
                .scale_add(q[0], V3::splat(p.translation)),
        },
        _ => const_compose(p, &joint_pose(&j.motion, q)),
    }
}

/// `world_from_parent · placement · M(q)`; for a rotation about a frame axis
/// the rotation product only mixes two columns (and the placement's columns
/// are picked, not multiplied, when it permutes axes).
#[inline(always)]
pub(crate) fn world_pose<L: Lane>(j: &Joint, world: &LPose<L>, q: JointValues<L>) -> LPose<L> {
    if !j.motion.is_axis_rotation() {
        return world.compose(&local_pose(j, q));
    }
    let p = &j.placement;
    let t = world.transform_point(V3::splat(p.translation));
    let mut a = match j.placement_columns {
        Some(cols) => {
            let pick = |(m, sign): (usize, f64)| {
                let c = world.rotation.col(m);
                if sign > 0.0 {
                    c
                } else {
                    c.neg()
                }
            };
            M3::from_cols(pick(cols[0]), pick(cols[1]), pick(cols[2]))
        }
        None => world.rotation.mul_const(&p.rotation),
    };
    let (s, c) = q[0].sin_cos();
    mix_columns(&mut a, j.motion.axis_index(), s, c);
    LPose {
        rotation: a,
        translation: t,
    }
}

/// `S · x` for the joint's slice `x` of a velocity-sized vector.
#[inline(always)]
pub(crate) fn joint_motion<L: Lane>(j: &Joint, x: JointValues<L>) -> Spatial<L> {
    let z = L::splat(0.0);
    let zero = V3([z, z, z]);
    match j.motion {
        JointMotion::Universe => Spatial::zero(),
        JointMotion::RevoluteX => Spatial {
            linear: zero,
            angular: V3([x[0], z, z]),
        },
        JointMotion::RevoluteY => Spatial {
            linear: zero,
            angular: V3([z, x[0], z]),
        },
        JointMotion::RevoluteZ => Spatial {
            linear: zero,
            angular: V3([z, z, x[0]]),
        },
        JointMotion::Revolute(axis) => Spatial {
            linear: zero,
            angular: V3::splat(axis).scale(x[0]),
        },
        JointMotion::Prismatic(axis) => Spatial {
            linear: V3::splat(axis).scale(x[0]),
            angular: zero,
        },
        JointMotion::Spherical => Spatial {
            linear: zero,
            angular: V3([x[0], x[1], x[2]]),
        },
        JointMotion::Planar { u, w, n } => Spatial {
            linear: V3::splat(u).scale_add(x[0], V3::splat(w).scale(x[1])),
            angular: V3::splat(n).scale(x[2]),
        },
        JointMotion::Floating => Spatial {
            linear: V3([x[0], x[1], x[2]]),
            angular: V3([x[3], x[4], x[5]]),
        },
    }
}

/// `Sₖᵀ f`: the generalised force of column `k` (a power with a unit velocity).
#[inline(always)]
pub(crate) fn column_power<L: Lane>(j: &Joint, k: usize, f: &Spatial<L>) -> L {
    match j.motion {
        JointMotion::RevoluteX => f.angular.0[0],
        JointMotion::RevoluteY => f.angular.0[1],
        JointMotion::RevoluteZ => f.angular.0[2],
        JointMotion::Spherical => f.angular.0[k],
        JointMotion::Floating if k < 3 => f.linear.0[k],
        JointMotion::Floating => f.angular.0[k - 3],
        _ => {
            let (lin, ang) = j.motion.motion_column(k);
            V3::splat(lin).dot(f.linear) + V3::splat(ang).dot(f.angular)
        }
    }
}

/// Column `k` of the motion subspace as a constant spatial vector.
#[inline(always)]
pub(crate) fn column<L: Lane>(j: &Joint, k: usize) -> Spatial<L> {
    let (lin, ang) = j.motion.motion_column(k);
    Spatial {
        linear: V3::splat(lin),
        angular: V3::splat(ang),
    }
}

/// Column `k` in world axes for a joint placed at `world`: `(R v, R w)`.
#[inline(always)]
pub(crate) fn world_column<L: Lane>(j: &Joint, world: &LPose<L>, k: usize) -> (V3<L>, V3<L>) {
    let r = &world.rotation;
    let zero = V3::zero();
    match j.motion {
        JointMotion::RevoluteX => (zero, r.col(0)),
        JointMotion::RevoluteY => (zero, r.col(1)),
        JointMotion::RevoluteZ => (zero, r.col(2)),
        JointMotion::Spherical => (zero, r.col(k)),
        JointMotion::Floating if k < 3 => (r.col(k), zero),
        JointMotion::Floating => (zero, r.col(k - 3)),
        _ => {
            let (v, w) = j.motion.motion_column(k);
            (r.mul_vec(V3::splat(v)), r.mul_vec(V3::splat(w)))
        }
    }
}
