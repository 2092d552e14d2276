//! Kinematics kernels: joint and frame placements, selected frames, a
//! frame's Jacobian, the centre of mass — the scalar algorithms of
//! `crate::kinematics`, one configuration per lane.

// Index loops, not iterator closures: everything here must inline into the
// AVX2 context (see driver.rs), and closures are where inlining stops.
#![allow(clippy::needless_range_loop)]

use super::algebra::{LPose, V3};
use super::driver::{load_rows, Kernel, Stopped};
use super::joints::{world_column, world_pose};
use super::lanes::Lane;
use crate::kinematics::Reference;
use crate::math::{Real, Vec3};
use crate::model::{FrameId, JointId, Model};
use crate::spatial::Pose;

/// Places `joints` (in model order, each joint's parent placed before it).
#[inline(always)]
fn place<L: Lane>(model: &Model, joints: &[JointId], q: &[L], world: &mut [LPose<L>]) {
    for &i in joints {
        let j = &model.joints[i];
        world[i] = world_pose(j, &world[j.parent], &q[j.idx_q..j.idx_q + j.nq]);
    }
}

/// The lanes' `q` and the joints' world placements.
pub(crate) struct PlacementScratch<L> {
    q: Vec<L>,
    world: Vec<LPose<L>>,
}

fn placement_scratch<L: Lane>(model: &Model) -> PlacementScratch<L> {
    PlacementScratch {
        q: vec![L::splat(0.0); model.nq],
        world: vec![LPose::identity(); model.njoints()],
    }
}

/// Which poses a placement kernel writes for each configuration.
pub(crate) enum Placed<'a> {
    /// Every joint (`world_from_joint`, the universe's identity included).
    Joints,
    /// Every frame.
    Frames,
    /// The given frames, in the given order.
    Selected(&'a [FrameId]),
}

/// World placements of joints or frames.
pub(crate) struct Placements<'a> {
    pub model: &'a Model,
    pub qs: &'a [Real],
    pub placed: Placed<'a>,
    /// The joints to place: all, or the supports of the selected frames.
    pub joints: Vec<JointId>,
}

impl<'a> Placements<'a> {
    pub(crate) fn new(model: &'a Model, qs: &'a [Real], placed: Placed<'a>) -> Placements<'a> {
        let joints = match placed {
            Placed::Selected(frames) => {
                let mut needed = vec![false; model.njoints()];
                for &f in frames {
                    for &i in model.support(model.frames[f].parent_joint) {
                        needed[i] = true;
                    }
                }
                (1..model.njoints()).filter(|&i| needed[i]).collect()
            }
            _ => (1..model.njoints()).collect(),
        };
        Placements {
            model,
            qs,
            placed,
            joints,
        }
    }
}

impl Kernel for Placements<'_> {
    type Out = Pose;
    type Scratch<L: Lane> = PlacementScratch<L>;
    fn stride(&self) -> usize {
        match self.placed {
            Placed::Joints => self.model.njoints(),
            Placed::Frames => self.model.frames.len(),
            Placed::Selected(f) => f.len(),
        }
    }
    fn scratch<L: Lane>(&self) -> PlacementScratch<L> {
        placement_scratch(self.model)
    }
    fn scratch_sizes(&self) -> [usize; 4] {
        [self.model.nq, self.model.njoints(), 0, 0]
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        s: &mut PlacementScratch<L>,
        first: usize,
        out: &mut [Pose],
    ) -> Result<(), Stopped> {
        let model = self.model;
        load_rows(self.qs, model.nq, first, &mut s.q);
        place(model, &self.joints, &s.q, &mut s.world);
        let stride = self.stride();
        let frame = |f: FrameId| {
            let fr = &model.frames[f];
            // Joint and body frames often sit on their joint's frame.
            if fr.placement.is_identity() {
                s.world[fr.parent_joint]
            } else {
                s.world[fr.parent_joint].compose_const(&fr.placement)
            }
        };
        for (slot, k) in (0..stride).enumerate() {
            let pose = match self.placed {
                Placed::Joints => s.world[k],
                Placed::Frames => frame(k),
                Placed::Selected(frames) => frame(frames[k]),
            };
            pose.store(&mut out[slot..], stride);
        }
        Ok(())
    }
}

/// One frame's Jacobian (6 × nv, row-major, rows `[v; ω]`) in each configuration.
pub(crate) struct FrameJacobians<'a> {
    pub model: &'a Model,
    pub qs: &'a [Real],
    pub frame: FrameId,
    pub reference: Reference,
}

impl Kernel for FrameJacobians<'_> {
    type Out = Real;
    type Scratch<L: Lane> = PlacementScratch<L>;
    fn stride(&self) -> usize {
        6 * self.model.nv
    }
    fn scratch<L: Lane>(&self) -> PlacementScratch<L> {
        placement_scratch(self.model)
    }
    fn scratch_sizes(&self) -> [usize; 4] {
        [self.model.nq, self.model.njoints(), 0, 0]
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        s: &mut PlacementScratch<L>,
        first: usize,
        out: &mut [Real],
    ) -> Result<(), Stopped> {
        let model = self.model;
        let nv = model.nv;
        let f = &model.frames[self.frame];
        let support = model.support(f.parent_joint);
        load_rows(self.qs, model.nq, first, &mut s.q);
        place(model, support, &s.q, &mut s.world);
        let world_from_frame = s.world[f.parent_joint].compose_const(&f.placement);
        let point = match self.reference {
            Reference::World => V3::zero(),
            _ => world_from_frame.translation,
        };
        out.fill(0.0);
        let stride = 6 * nv;
        for &i in support {
            let j = &model.joints[i];
            let pose = &s.world[i];
            let arm = point.sub(pose.translation);
            for k in 0..j.nv {
                let (v_joint, w) = world_column(j, pose, k);
                let mut v = v_joint.add(w.cross(arm));
                let mut w = w;
                if self.reference == Reference::Local {
                    v = world_from_frame.rotation.tr_mul_vec(v);
                    w = world_from_frame.rotation.tr_mul_vec(w);
                }
                let col = j.idx_v + k;
                for (r, x) in v.0.iter().chain(&w.0).enumerate() {
                    for l in 0..L::WIDTH {
                        out[l * stride + r * nv + col] = x.lane(l);
                    }
                }
            }
        }
        Ok(())
    }
}

/// The whole model's centre of mass in each configuration.
pub(crate) struct CentersOfMass<'a> {
    pub model: &'a Model,
    pub qs: &'a [Real],
    pub joints: Vec<JointId>,
}

impl Kernel for CentersOfMass<'_> {
    type Out = Vec3;
    type Scratch<L: Lane> = PlacementScratch<L>;
    fn stride(&self) -> usize {
        1
    }
    fn scratch<L: Lane>(&self) -> PlacementScratch<L> {
        placement_scratch(self.model)
    }
    fn scratch_sizes(&self) -> [usize; 4] {
        [self.model.nq, self.model.njoints(), 0, 0]
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        s: &mut PlacementScratch<L>,
        first: usize,
        out: &mut [Vec3],
    ) -> Result<(), Stopped> {
        let model = self.model;
        load_rows(self.qs, model.nq, first, &mut s.q);
        place(model, &self.joints, &s.q, &mut s.world);
        let mut sum = V3::zero();
        let mut mass = 0.0;
        for (inertia, pose) in model.inertias.iter().zip(&s.world).skip(1) {
            let c = pose.transform_point(V3::splat(inertia.com));
            sum = c.scale_add(L::splat(inertia.mass), sum);
            mass += inertia.mass;
        }
        let inv = if mass > 0.0 { 1.0 / mass } else { 0.0 };
        let com = sum.scale(L::splat(inv));
        for (l, o) in out.iter_mut().enumerate() {
            *o = Vec3([com.0[0].lane(l), com.0[1].lane(l), com.0[2].lane(l)]);
        }
        Ok(())
    }
}
