//! A revolute chain as its joint axes in the zero configuration (product of
//! exponentials): joint `i` turns everything after it by `θᵢ` about the line
//! through `p[i]` along `h[i]`, both in the base frame, and the tip sits at
//! `tip` when every angle is zero. The families, the checks by FK and the
//! Newton polish all work on this form.

use crate::math::{Mat3, Real, Vec3};
use crate::model::{FrameId, JointId, JointKind, Model};
use crate::spatial::Pose;

/// The most joints a closed-form chain has (a 7-axis arm).
pub(super) const MAX_JOINTS: usize = 7;

/// Polishing stops once both errors are below this (m, rad).
const POLISHED: Real = 1e-14;

/// At most this many Newton steps polish one solution.
const POLISH_STEPS: usize = 8;

/// A chain of revolute axes, base to tip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Axes {
    /// How many joints.
    pub n: usize,
    /// Unit axis directions in the base frame.
    pub h: [Vec3; MAX_JOINTS],
    /// A point on each axis, in the base frame.
    pub p: [Vec3; MAX_JOINTS],
    /// `base_from_tip` with every angle zero.
    pub tip: Pose,
}

/// The moving joints between two frames of a model, base to tip, or why the
/// frames do not form a chain.
pub(super) fn chain_joints(
    model: &Model,
    base: Option<FrameId>,
    tip: FrameId,
) -> Result<Vec<JointId>, String> {
    let frames = model.frames();
    let tip_frame = frames
        .get(tip)
        .ok_or_else(|| format!("the model has no frame {tip}"))?;
    let base_joint = match base {
        Some(b) => {
            frames
                .get(b)
                .ok_or_else(|| format!("the model has no frame {b}"))?
                .parent_joint
        }
        None => 0,
    };
    let path = model.support(tip_frame.parent_joint);
    let start = if base_joint == 0 {
        0
    } else {
        match path.iter().position(|&j| j == base_joint) {
            Some(i) => i + 1,
            None => {
                return Err(format!(
                    "frame `{}` is not below the base: the chain must run from the base down to the tip",
                    tip_frame.name
                ))
            }
        }
    };
    Ok(path[start..].to_vec())
}

/// The axes of the chain `joints` (from [`chain_joints`]) in the base frame,
/// or why it is not a chain of revolute joints closed form can take.
pub(super) fn chain_axes(
    model: &Model,
    base: Option<FrameId>,
    tip: FrameId,
    joints: &[JointId],
) -> Result<Axes, String> {
    let frames = model.frames();
    let tip_frame = &frames[tip];
    let (base_joint, base_from_base_joint) = match base {
        Some(b) => (frames[b].parent_joint, frames[b].placement.inverse()),
        None => (0, Pose::IDENTITY),
    };
    for &j in joints {
        let joint = &model.joints()[j];
        match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {}
            kind => {
                return Err(format!(
                    "joint `{}` is {}: the closed-form families are chains of revolute joints",
                    joint.name,
                    kind.name()
                ))
            }
        }
        if joint.mimic.is_some() {
            return Err(format!(
                "joint `{}` mimics another joint: closed form needs independent joints",
                joint.name
            ));
        }
    }
    if joints.len() > MAX_JOINTS {
        return Err(format!(
            "{} joints move the tip: closed form covers 6, 7 with one held, and planar 2–3",
            joints.len()
        ));
    }
    let mut axes = Axes {
        n: joints.len(),
        h: [Vec3::ZERO; MAX_JOINTS],
        p: [Vec3::ZERO; MAX_JOINTS],
        tip: Pose::IDENTITY,
    };
    let mut placed: Vec<(JointId, Pose)> = vec![(base_joint, base_from_base_joint)];
    let pose_of = |placed: &[(JointId, Pose)], j: JointId| {
        placed
            .iter()
            .find(|(k, _)| *k == j)
            .map_or(Pose::IDENTITY, |(_, pose)| *pose)
    };
    for (i, &j) in joints.iter().enumerate() {
        let joint = &model.joints()[j];
        let pose = pose_of(&placed, joint.parent).compose(&joint.placement);
        axes.h[i] = pose
            .rotation
            .mul_vec(joint.axis)
            .normalized()
            .ok_or_else(|| format!("joint `{}` has no axis", joint.name))?;
        axes.p[i] = pose.translation;
        placed.push((j, pose));
    }
    axes.tip = pose_of(&placed, tip_frame.parent_joint).compose(&tip_frame.placement);
    Ok(axes)
}

impl Axes {
    /// The same chain seen from the tip: `T(θ)⁻¹` is the chain of the axes in
    /// reverse order, in the tip's zero frame, at angles `−θ` reversed.
    pub fn reversed(&self) -> Axes {
        let inv = self.tip.inverse();
        let mut out = *self;
        for k in 0..self.n {
            let i = self.n - 1 - k;
            out.h[k] = inv.rotation.mul_vec(self.h[i]);
            out.p[k] = inv.transform_point(self.p[i]);
        }
        out.tip = inv;
        out
    }

    /// The chain with joint `j` held at `angle`: the axes after it turn
    /// with it, and so does the tip.
    pub fn holding(&self, j: usize, angle: Real) -> Axes {
        let turn = line_rotation(self.h[j], self.p[j], angle);
        let mut out = *self;
        for i in j..self.n - 1 {
            out.h[i] = turn.rotation.mul_vec(self.h[i + 1]);
            out.p[i] = turn.transform_point(self.p[i + 1]);
        }
        out.h[self.n - 1] = Vec3::ZERO;
        out.p[self.n - 1] = Vec3::ZERO;
        out.n = self.n - 1;
        out.tip = turn.compose(&self.tip);
        out
    }

    /// `base_from_tip` at `theta` (one angle per joint).
    pub fn pose(&self, theta: &[Real]) -> Pose {
        let mut acc = Pose::IDENTITY;
        for i in 0..self.n {
            acc = acc.compose(&line_rotation(self.h[i], self.p[i], theta[i]));
        }
        acc.compose(&self.tip)
    }

    /// The position and rotation errors of `theta` for `target` (m, rad).
    pub fn errors(&self, target: &Pose, theta: &[Real]) -> (Real, Real) {
        let (ep, er) = pose_error(target, &self.pose(theta));
        (ep.norm(), er.norm())
    }

    /// A few Newton steps on the chain's own Jacobian towards `target`
    /// (damped by a trace-relative hair, so a singular Jacobian still
    /// solves); keeps the best angles seen. Returns their errors.
    pub fn polish(&self, target: &Pose, theta: &mut [Real]) -> (Real, Real) {
        let n = self.n;
        let mut best = self.errors(target, theta);
        for _ in 0..POLISH_STEPS {
            if best.0 <= POLISHED && best.1 <= POLISHED {
                break;
            }
            let mut jac = [[0.0; 6]; MAX_JOINTS];
            let current = self.pose_and_jacobian(theta, &mut jac);
            let (ep, er) = pose_error(target, &current);
            let e = [ep[0], ep[1], ep[2], er[0], er[1], er[2]];
            let mut a = [0.0; MAX_JOINTS * MAX_JOINTS];
            let mut b = [0.0; MAX_JOINTS];
            let mut trace = 0.0;
            for r in 0..n {
                for c in 0..n {
                    a[r * n + c] = (0..6).map(|k| jac[r][k] * jac[c][k]).sum();
                }
                b[r] = (0..6).map(|k| jac[r][k] * e[k]).sum();
                trace += a[r * n + r];
            }
            for r in 0..n {
                a[r * n + r] += 1e-14 * trace + Real::MIN_POSITIVE;
            }
            if !crate::linalg::cholesky_solve(&mut a[..n * n], n, &mut b[..n]) {
                break;
            }
            let mut trial = [0.0; MAX_JOINTS];
            for i in 0..n {
                trial[i] = theta[i] + b[i];
            }
            let got = self.errors(target, &trial[..n]);
            if got.0 + got.1 < best.0 + best.1 {
                theta[..n].copy_from_slice(&trial[..n]);
                best = got;
            } else {
                break;
            }
        }
        best
    }

    /// The pose at `theta` and its Jacobian: per joint, the tip's linear
    /// and angular velocity (base axes) for a unit rate.
    fn pose_and_jacobian(&self, theta: &[Real], jac: &mut [[Real; 6]; MAX_JOINTS]) -> Pose {
        let mut acc = Pose::IDENTITY;
        let mut axes = [(Vec3::ZERO, Vec3::ZERO); MAX_JOINTS];
        for i in 0..self.n {
            axes[i] = (
                acc.rotation.mul_vec(self.h[i]),
                acc.transform_point(self.p[i]),
            );
            acc = acc.compose(&line_rotation(self.h[i], self.p[i], theta[i]));
        }
        let pose = acc.compose(&self.tip);
        for i in 0..self.n {
            let (w, o) = axes[i];
            let v = w.cross(pose.translation - o);
            jac[i] = [v[0], v[1], v[2], w[0], w[1], w[2]];
        }
        pose
    }
}

/// The rotation by `angle` about the line through `p` along unit `h`.
#[inline]
pub(super) fn line_rotation(h: Vec3, p: Vec3, angle: Real) -> Pose {
    let (s, c) = crate::math::sin_cos(angle);
    let r = Mat3::from_axis_sin_cos(h, s, c);
    Pose::new(r, p - r.mul_vec(p))
}

/// The position error and the rotation error (the rotation vector of
/// `target · currentᵀ`, base axes) of `current` for `target`.
fn pose_error(target: &Pose, current: &Pose) -> (Vec3, Vec3) {
    (
        target.translation - current.translation,
        target.rotation.mul_mat(&current.rotation.transpose()).log(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    fn random_axes(rng: &mut Rng, n: usize) -> Axes {
        let mut a = Axes {
            n,
            h: [Vec3::ZERO; MAX_JOINTS],
            p: [Vec3::ZERO; MAX_JOINTS],
            tip: Pose::new(
                Mat3::from_axis_angle(Vec3::new(0.3, -0.5, 0.8).normalized().unwrap(), 0.7),
                Vec3::new(0.1, 0.2, 0.3),
            ),
        };
        for i in 0..n {
            let v = Vec3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            );
            a.h[i] = v.normalized().unwrap();
            a.p[i] = Vec3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                0.3 * i as Real,
            );
        }
        a
    }

    #[test]
    fn reversal_and_holding_keep_the_pose() {
        let mut rng = Rng::new(3);
        for _ in 0..50 {
            let a = random_axes(&mut rng, 7);
            let theta: Vec<Real> = (0..7).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let pose = a.pose(&theta);
            let back: Vec<Real> = theta.iter().rev().map(|t| -t).collect();
            let inv = a.reversed().pose(&back);
            assert!(inv.compose(&pose).translation.norm() < 1e-12);
            assert!(inv.compose(&pose).rotation.max_abs_diff(&Mat3::IDENTITY) < 1e-12);
            for j in 0..7 {
                let mut rest = theta.clone();
                let held = rest.remove(j);
                let q = a.holding(j, held).pose(&rest);
                assert!((q.translation - pose.translation).norm() < 1e-12);
                assert!(q.rotation.max_abs_diff(&pose.rotation) < 1e-12);
            }
        }
    }

    #[test]
    fn the_jacobian_is_the_derivative_of_the_pose_and_polish_converges() {
        let mut rng = Rng::new(4);
        let a = random_axes(&mut rng, 6);
        let theta: Vec<Real> = (0..6).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let mut jac = [[0.0; 6]; MAX_JOINTS];
        let pose = a.pose_and_jacobian(&theta, &mut jac);
        let h = 1e-6;
        for i in 0..6 {
            let mut t = theta.clone();
            t[i] += h;
            let (ep, er) = pose_error(&a.pose(&t), &pose);
            let fd = [ep[0], ep[1], ep[2], er[0], er[1], er[2]];
            for k in 0..6 {
                assert!((fd[k] / h - jac[i][k]).abs() < 1e-5, "{i} {k}");
            }
        }
        let mut start: Vec<Real> = theta.iter().map(|t| t + 1e-4).collect();
        let (ep, er) = a.polish(&pose, &mut start);
        assert!(ep < 1e-13 && er < 1e-13, "{ep} {er}");
    }
}
