//! The changes users legitimately make to a compiled model (inertias,
//! limits, armature, damping and friction, gravity, added frames), each
//! checked and keeping the caches the recursions use in step.

use super::compiled::{Frame, FrameId, FrameKind, Joint, JointId, Model};
use crate::math::{Real, Vec3};
use crate::spatial::{Inertia, Pose, SpatialInertia};

/// Why a change to a [`Model`] was refused; the model is then unchanged.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelError {
    /// No joint (or frame) has this index.
    NoSuchJoint(JointId),
    /// No frame has this index.
    NoSuchFrame(FrameId),
    /// A value has the wrong size for the joint (its nq or nv).
    Size {
        /// The joint's name.
        joint: String,
        /// What was given.
        what: &'static str,
        /// The size expected.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A value is not finite, negative where it must not be, or a lower
    /// limit above its upper one.
    Value {
        /// The joint's (or frame's) name.
        name: String,
        /// What was given.
        what: &'static str,
    },
    /// A frame of this name is already attached.
    DuplicateFrame(String),
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelError::NoSuchJoint(j) => write!(f, "the model has no joint {j}"),
            ModelError::NoSuchFrame(i) => write!(f, "the model has no frame {i}"),
            ModelError::Size {
                joint,
                what,
                expected,
                got,
            } => write!(
                f,
                "joint `{joint}`: {what} has {got} values, expected {expected}"
            ),
            ModelError::Value { name, what } => write!(f, "`{name}`: {what}"),
            ModelError::DuplicateFrame(name) => {
                write!(f, "a frame named `{name}` is already attached")
            }
        }
    }
}

impl std::error::Error for ModelError {}

/// How far from symmetric an inertia matrix may be (kg·m²).
const SYMMETRY_TOLERANCE: Real = 1e-9;

impl Model {
    /// The joint `joint`, or an error naming the index.
    fn moving_joint(&self, joint: JointId) -> Result<&Joint, ModelError> {
        match self.joints.get(joint) {
            Some(j) if joint > 0 => Ok(j),
            _ => Err(ModelError::NoSuchJoint(joint)),
        }
    }

    /// Replaces the inertia of a joint's body (in the joint frame; joint 0
    /// is what is welded to the world), and the form the recursions use
    /// with it, so that RNEA, ABA, CRBA and the energies stay consistent.
    ///
    /// # Errors
    /// A joint the model lacks, or a mass, centre or inertia that is not
    /// finite, a negative mass, or an inertia that is not symmetric.
    pub fn set_inertia(&mut self, joint: JointId, inertia: Inertia) -> Result<(), ModelError> {
        let Some(j) = self.joints.get(joint) else {
            return Err(ModelError::NoSuchJoint(joint));
        };
        let i = &inertia;
        let symmetric = (0..3).all(|r| {
            (0..3).all(|c| {
                (i.inertia_com.0[r][c] - i.inertia_com.0[c][r]).abs() <= SYMMETRY_TOLERANCE
            })
        });
        let finite = i.mass.is_finite() && i.com.is_finite() && i.inertia_com.is_finite();
        if !(finite && i.mass >= 0.0 && symmetric) {
            return Err(ModelError::Value {
                name: j.name.clone(),
                what: "an inertia needs a finite, non-negative mass, a finite centre and a finite, symmetric inertia",
            });
        }
        self.inertias[joint] = inertia;
        self.body_inertias[joint] = SpatialInertia::from(&inertia);
        Ok(())
    }

    /// Replaces a joint's position limits (one value per entry of its `q`;
    /// `±∞` for none).
    ///
    /// # Errors
    /// A joint the model lacks, sizes other than its nq, NaN, or a lower
    /// limit above the upper one.
    pub fn set_position_limits(
        &mut self,
        joint: JointId,
        lower: &[Real],
        upper: &[Real],
    ) -> Result<(), ModelError> {
        let j = self.moving_joint(joint)?;
        let (iq, nq) = (j.idx_q, j.nq);
        for (what, x) in [("lower", lower), ("upper", upper)] {
            if x.len() != nq {
                return Err(ModelError::Size {
                    joint: j.name.clone(),
                    what,
                    expected: nq,
                    got: x.len(),
                });
            }
        }
        if lower
            .iter()
            .zip(upper)
            .any(|(l, u)| l.is_nan() || u.is_nan() || l > u)
        {
            return Err(ModelError::Value {
                name: j.name.clone(),
                what: "limits must be numbers (±∞ for none) with lower ≤ upper",
            });
        }
        self.lower[iq..iq + nq].copy_from_slice(lower);
        self.upper[iq..iq + nq].copy_from_slice(upper);
        Ok(())
    }

    /// Replaces a joint's velocity and effort limits (one value per entry of
    /// its `v`; `∞` for none).
    ///
    /// # Errors
    /// A joint the model lacks, sizes other than its nv, or values that are
    /// NaN or negative.
    pub fn set_velocity_effort_limits(
        &mut self,
        joint: JointId,
        velocity: &[Real],
        effort: &[Real],
    ) -> Result<(), ModelError> {
        let (iv, nv) =
            self.checked_v_values(joint, &[("velocity", velocity), ("effort", effort)])?;
        self.velocity_limit[iv..iv + nv].copy_from_slice(velocity);
        self.effort_limit[iv..iv + nv].copy_from_slice(effort);
        Ok(())
    }

    /// Replaces a joint's rotor inertia (one value per entry of its `v`).
    ///
    /// # Errors
    /// A joint the model lacks, a size other than its nv, or values that are
    /// not finite and non-negative.
    pub fn set_armature(&mut self, joint: JointId, armature: &[Real]) -> Result<(), ModelError> {
        let (iv, nv) = self.checked_v_values(joint, &[("armature", armature)])?;
        if armature.iter().any(|a| a.is_infinite()) {
            return Err(self.value_error(joint, "armature must be finite"));
        }
        self.armature[iv..iv + nv].copy_from_slice(armature);
        Ok(())
    }

    /// Replaces a joint's viscous damping (N·m·s/rad or N·s/m) and dry
    /// friction (N·m or N).
    ///
    /// # Errors
    /// A joint the model lacks, or values that are not finite and non-negative.
    pub fn set_damping_friction(
        &mut self,
        joint: JointId,
        damping: Real,
        friction: Real,
    ) -> Result<(), ModelError> {
        self.moving_joint(joint)?;
        if !(damping.is_finite() && damping >= 0.0 && friction.is_finite() && friction >= 0.0) {
            return Err(self.value_error(
                joint,
                "damping and friction must be finite and non-negative",
            ));
        }
        self.joints[joint].damping = damping;
        self.joints[joint].friction = friction;
        Ok(())
    }

    /// Replaces gravity (world axes, m/s²).
    ///
    /// # Errors
    /// A vector that is not finite.
    pub fn set_gravity(&mut self, gravity: Vec3) -> Result<(), ModelError> {
        if !gravity.is_finite() {
            return Err(ModelError::Value {
                name: self.name.clone(),
                what: "gravity must be finite",
            });
        }
        self.gravity = gravity;
        Ok(())
    }

    /// Adds a user frame rigidly attached to the frame `parent`, at
    /// `parent_from_new`; returns its id.
    ///
    /// # Errors
    /// A parent the model lacks, a pose that is not finite, or a name an
    /// added frame already has.
    pub fn add_operational_frame(
        &mut self,
        name: &str,
        parent: FrameId,
        parent_from_new: Pose,
    ) -> Result<FrameId, ModelError> {
        let p = self
            .frames
            .get(parent)
            .ok_or(ModelError::NoSuchFrame(parent))?;
        if !(parent_from_new.translation.is_finite() && parent_from_new.rotation.is_finite()) {
            return Err(ModelError::Value {
                name: name.to_string(),
                what: "a frame's placement must be finite",
            });
        }
        if self
            .frames
            .iter()
            .any(|f| f.kind == FrameKind::Operational && f.name == name)
        {
            return Err(ModelError::DuplicateFrame(name.to_string()));
        }
        let frame = Frame {
            name: name.to_string(),
            kind: FrameKind::Operational,
            parent_joint: p.parent_joint,
            parent_frame: parent,
            placement: p.placement.compose(&parent_from_new),
        };
        self.frames.push(frame);
        Ok(self.frames.len() - 1)
    }

    /// Checks per-`v` values of a joint: sizes, and not NaN or negative.
    fn checked_v_values(
        &self,
        joint: JointId,
        values: &[(&'static str, &[Real])],
    ) -> Result<(usize, usize), ModelError> {
        let j = self.moving_joint(joint)?;
        for (what, x) in values {
            if x.len() != j.nv {
                return Err(ModelError::Size {
                    joint: j.name.clone(),
                    what,
                    expected: j.nv,
                    got: x.len(),
                });
            }
            if x.iter().any(|v| v.is_nan() || *v < 0.0) {
                return Err(self.value_error(joint, "values must be non-negative numbers"));
            }
        }
        Ok((j.idx_v, j.nv))
    }

    fn value_error(&self, joint: JointId, what: &'static str) -> ModelError {
        ModelError::Value {
            name: self.joints[joint].name.clone(),
            what,
        }
    }
}
