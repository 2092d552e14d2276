//! The limbs: the planar two-link arm (both elbow solutions, by the cosine
//! rule) and the 3D two-bone limb (shoulder–elbow–wrist, hip–knee–ankle)
//! with a pole vector, twist and softened reach.

use crate::data::Data;
use crate::math::tolerance::{NORM_EPSILON, ROUNDING_SLACK};
use crate::math::{Mat3, Quat, Real, Vec3};
use crate::model::{FrameId, JointId, JointKind, Model};

/// One solution of the planar two-link arm: joint angles (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkSolution {
    /// The shoulder angle (rad).
    pub theta1: Real,
    /// The elbow angle (rad).
    pub theta2: Real,
}

/// The planar two-link arm with links `l1`, `l2` from the origin, tip to
/// reach `(x, y)`. Returns the two elbow solutions (`theta2 ≥ 0` first, then
/// `theta2 ≤ 0`) and whether the point is reachable; when it is not, both
/// are the closest configuration (arm stretched or folded towards the point).
pub fn two_link_planar(l1: Real, l2: Real, x: Real, y: Real) -> ([TwoLinkSolution; 2], bool) {
    let d2 = x * x + y * y;
    let d = d2.sqrt();
    let (outer, inner) = (l1 + l2, (l1 - l2).abs());
    let reachable =
        d <= outer + ROUNDING_SLACK && d >= inner - ROUNDING_SLACK && l1 > 0.0 && l2 > 0.0;
    let aim = if d > 0.0 { y.atan2(x) } else { 0.0 };
    if !reachable {
        // Stretched (too far) or folded (too near): both solutions coincide.
        let (t1, t2) = if d > outer || l1 <= 0.0 || l2 <= 0.0 {
            (aim, 0.0)
        } else if l1 >= l2 {
            (aim, std::f64::consts::PI)
        } else {
            (aim + std::f64::consts::PI, std::f64::consts::PI)
        };
        let s = TwoLinkSolution {
            theta1: t1,
            theta2: t2,
        };
        return ([s, s], false);
    }
    // Cosine rule for the elbow, then the shoulder from the triangle.
    let c2 = ((d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let t2 = c2.acos();
    let solve = |t2: Real| {
        let k1 = l1 + l2 * t2.cos();
        let k2 = l2 * t2.sin();
        TwoLinkSolution {
            theta1: y.atan2(x) - k2.atan2(k1),
            theta2: t2,
        }
    };
    ([solve(t2), solve(-t2)], true)
}

/// A two-bone limb on a model: a root joint (spherical, or any joint whose
/// frame the solver may re-orient), a middle hinge, and the tip frame.
#[derive(Clone, Copy, Debug)]
pub struct TwoBone {
    /// The shoulder or hip: a spherical joint.
    pub root: JointId,
    /// The elbow or knee: a revolute joint between root and tip.
    pub mid: JointId,
    /// The wrist or ankle frame to place.
    pub tip: FrameId,
}

/// The answer of [`two_bone`].
#[derive(Clone, Debug, PartialEq)]
pub struct TwoBoneReport {
    /// The configuration with the limb's two joints set.
    pub q: Vec<Real>,
    /// Whether the target lies within the limb's reach (and the hinge's limits).
    pub reached: bool,
    /// Distance from the tip to the target after solving (m).
    pub position_error: Real,
}

/// Options of [`two_bone`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneOptions {
    /// The bend plane contains the root, the target and this world point
    /// (the elbow or knee points towards it).
    pub pole: Vec3,
    /// Extra rotation of the limb about the root→target axis (rad).
    pub twist: Real,
    /// Over the last `soften` metres before full extension the reach is
    /// eased, so that the limb does not snap straight (0: no softening).
    pub soften: Real,
}

/// Why [`two_bone`] cannot run.
#[derive(Clone, Debug, PartialEq)]
pub enum TwoBoneError {
    /// The limb's root joint is not a ball joint.
    RootNotSpherical,
    /// Its middle joint is not a hinge.
    MidNotRevolute,
    /// The joints are not root above mid above tip (or the model lacks one).
    NotAChain,
    /// The target, pole, twist or softening is not finite.
    NonFinite,
    /// `q` or `data` has the wrong size.
    Dim(crate::math::DimError),
}

impl std::fmt::Display for TwoBoneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TwoBoneError::RootNotSpherical => "the root joint of a two-bone limb must be spherical",
            TwoBoneError::MidNotRevolute => "the middle joint of a two-bone limb must be revolute",
            TwoBoneError::NotAChain => "root, middle joint and tip do not form a chain",
            TwoBoneError::NonFinite => "the target or pole is not finite",
            TwoBoneError::Dim(e) => return e.fmt(f),
        })
    }
}

impl std::error::Error for TwoBoneError {}

/// Places `limb.tip` at `target` (world) by setting the hinge from the
/// distance (cosine rule about its actual axis) and then re-orienting the
/// root so that the tip lies on the target and the bend plane faces the pole.
pub fn two_bone(
    model: &Model,
    data: &mut Data,
    q: &[Real],
    limb: &TwoBone,
    target: Vec3,
    options: &TwoBoneOptions,
) -> Result<TwoBoneReport, TwoBoneError> {
    model.check_q(q).map_err(TwoBoneError::Dim)?;
    model.check_data(data).map_err(TwoBoneError::Dim)?;
    if !target.is_finite()
        || !options.pole.is_finite()
        || !options.twist.is_finite()
        || !options.soften.is_finite()
    {
        return Err(TwoBoneError::NonFinite);
    }
    let (Some(root), Some(mid)) = (model.joints.get(limb.root), model.joints.get(limb.mid)) else {
        return Err(TwoBoneError::NotAChain);
    };
    if root.kind != JointKind::Spherical {
        return Err(TwoBoneError::RootNotSpherical);
    }
    if !matches!(mid.kind, JointKind::Revolute | JointKind::Continuous) {
        return Err(TwoBoneError::MidNotRevolute);
    }
    let tip_joint = model
        .frames
        .get(limb.tip)
        .map(|f| f.parent_joint)
        .ok_or(TwoBoneError::NotAChain)?;
    if !model.support(tip_joint).contains(&limb.mid)
        || !model.support(limb.mid).contains(&limb.root)
        || limb.mid == limb.root
    {
        return Err(TwoBoneError::NotAChain);
    }
    let mut q = q.to_vec();
    // Only the tip's path to the root of the tree moves: place just that.
    let tip_placement = model.frames[limb.tip].placement;
    let place = |data: &mut Data, q: &[Real]| {
        crate::kinematics::place_support(model, data, q, tip_joint);
        (
            data.world_from_joint[limb.root].translation,
            data.world_from_joint[limb.mid],
            data.world_from_joint[tip_joint]
                .compose(&tip_placement)
                .translation,
        )
    };
    let (p_root, mid_pose, p_tip) = place(data, &q);
    let p_mid = mid_pose.translation;
    let a = (p_mid - p_root).norm();
    let b = (p_tip - p_mid).norm();
    let d_want = (target - p_root).norm();
    // Softened reach near full extension.
    let full = a + b;
    let soft = options.soften.max(0.0).min(full);
    let d = if soft > 0.0 && d_want > full - soft {
        full - soft * (-(d_want - (full - soft)) / soft).exp()
    } else {
        d_want
    };
    let current = q[mid.idx_q];
    let (lo, hi) = (model.lower[mid.idx_q], model.upper[mid.idx_q]);
    let n = mid_pose.rotation.mul_vec(mid.axis);
    let (value, exact) = hinge_for_distance(n, p_mid, p_root, p_tip, d, current, lo, hi);
    let reached = d_want <= full + 1e-9 && exact;
    q[mid.idx_q] = value;
    // Swing the root so that the tip points at the target.
    let (p_root, mid_pose, p_tip) = place(data, &q);
    let from = p_tip - p_root;
    let to = target - p_root;
    let mut world_delta = rotation_between(from, to);
    // Turn about the root→target axis so that the mid joint faces the pole, plus the twist.
    if let Some(axis) = to.normalized() {
        let mid_now = world_delta.mul_vec(mid_pose.translation - p_root);
        let pole = options.pole - p_root;
        let project = |v: Vec3| v - axis.scale(v.dot(axis));
        let (m_p, pole_p) = (project(mid_now), project(pole));
        let mut angle = options.twist;
        if m_p.norm() > 1e-9 && pole_p.norm() > 1e-9 {
            angle += m_p.cross(pole_p).dot(axis).atan2(m_p.dot(pole_p));
        }
        world_delta = Mat3::from_axis_angle(axis, angle).mul_mat(&world_delta);
    }
    // The root's new local rotation: parentᵀ · delta · world(root).
    let world_root = data.world_from_joint[limb.root];
    let parent_world = data.world_from_joint[root.parent].compose(&root.placement);
    let local = parent_world
        .rotation
        .transpose()
        .mul_mat(&world_delta.mul_mat(&world_root.rotation));
    let quat = Quat::from_rotation(&local);
    q[root.idx_q..root.idx_q + 4].copy_from_slice(&quat.0);
    let (_, _, p_tip) = place(data, &q);
    let position_error = (p_tip - target).norm();
    Ok(TwoBoneReport {
        q,
        reached: reached && position_error <= 1e-6 * (1.0 + full),
        position_error,
    })
}

/// The value of a hinge (axis `n` through `p_mid`, now at `current`) that
/// puts `p_tip` at distance `d` from `p_root`: of the two bend directions,
/// the one within `[lo, hi]` nearest the current value. The flag says
/// whether that distance is met exactly (else the closest is returned).
#[allow(clippy::too_many_arguments)]
pub(crate) fn hinge_for_distance(
    n: Vec3,
    p_mid: Vec3,
    p_root: Vec3,
    p_tip: Vec3,
    d: Real,
    current: Real,
    lo: Real,
    hi: Real,
) -> (Real, bool) {
    // Rotating t = tip - mid by φ about n: |t(φ) - r|² = d² ⇔ P cos φ + Q sin φ = R.
    let r = p_root - p_mid;
    let t = p_tip - p_mid;
    let t_par = n.scale(t.dot(n));
    let t_perp = t - t_par;
    let p = r.dot(t_perp);
    let q = r.dot(n.cross(t_perp));
    let rhs = 0.5 * (t.norm_squared() + r.norm_squared() - d * d) - r.dot(t_par);
    let amp = (p * p + q * q).sqrt();
    let mut exact = amp > 0.0 && rhs.abs() <= amp * (1.0 + ROUNDING_SLACK);
    let base = q.atan2(p);
    let spread = if amp > 0.0 {
        (rhs / amp).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    };
    let mut best: Option<(Real, Real)> = None;
    for phi in [base + spread, base - spread] {
        let phi = crate::model::wrap_angle(phi);
        let value = current + phi;
        let inside = value >= lo - ROUNDING_SLACK && value <= hi + ROUNDING_SLACK;
        let cost = phi.abs() + if inside { 0.0 } else { 1e3 };
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, value.clamp(lo, hi)));
        }
    }
    let (cost, value) = best.unwrap_or((0.0, current));
    // Only exact if the chosen bend respects the limits.
    if cost >= 1e3 {
        exact = false;
    }
    (value, exact)
}

/// The smallest rotation taking the direction of `from` to that of `to`.
pub fn rotation_between(from: Vec3, to: Vec3) -> Mat3 {
    let (Some(f), Some(t)) = (from.normalized(), to.normalized()) else {
        return Mat3::IDENTITY;
    };
    let axis = f.cross(t);
    let s = axis.norm();
    let c = f.dot(t);
    if s < NORM_EPSILON {
        if c > 0.0 {
            return Mat3::IDENTITY;
        }
        // Opposite: half a turn about any axis normal to `from`.
        let helper = if f.x().abs() < 0.9 { Vec3::X } else { Vec3::Y };
        let n = f.cross(helper).normalized().unwrap_or(Vec3::Z);
        return Mat3::from_axis_angle(n, std::f64::consts::PI);
    }
    Mat3::from_axis_sin_cos(axis.scale(1.0 / s), s, c)
}
