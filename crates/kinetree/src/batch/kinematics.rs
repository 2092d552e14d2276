//! Kinematics kernels: joint and frame placements, selected frames, a
//! frame's Jacobian, the centre of mass — the scalar algorithms of
//! `crate::kinematics`, one configuration per lane.

// Index loops, not iterator closures: everything here must inline into the
// AVX2 context (see driver.rs), and closures are where inlining stops.
#![allow(clippy::needless_range_loop)]

use super::algebra::{LPose, V3};
use super::driver::{load_rows, Kernel, Stopped};
use super::joints::{world_column, world_pose};
use super::lanes::{shuffles, Lane};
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

/// The lanes' `q` and the joints' world placements (then, for the
/// placement kernel, the frames' that are off their joints).
pub(crate) struct PlacementScratch<L> {
    q: Vec<L>,
    world: Vec<LPose<L>>,
}

fn placement_scratch<L: Lane>(model: &Model, extra: usize) -> PlacementScratch<L> {
    PlacementScratch {
        q: vec![L::splat(0.0); model.nq],
        world: vec![LPose::identity(); model.njoints() + extra],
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

/// Where one written pose comes from.
#[derive(Clone, Copy)]
enum Slot {
    /// A pose of the workspace: a joint's, or (past the joints) a frame's
    /// off its joint, computed before any is written.
    Placed(usize),
    /// The same pose as an earlier slot: a row copy, not a second transpose.
    Copy(usize),
}

/// World placements of joints or frames.
pub(crate) struct Placements<'a> {
    pub model: &'a Model,
    pub qs: &'a [Real],
    /// The joints to place: all, or the supports of the selected frames.
    pub joints: Vec<JointId>,
    /// Frames off their joints: the joint and the frame's placement on it.
    offsets: Vec<(JointId, Pose)>,
    /// Each written pose, in output order.
    slots: Vec<Slot>,
}

impl<'a> Placements<'a> {
    pub(crate) fn new(model: &'a Model, qs: &'a [Real], placed: Placed<'_>) -> Placements<'a> {
        let (joints, sources): (Vec<JointId>, Vec<(JointId, Pose)>) = match placed {
            Placed::Joints => (
                (1..model.njoints()).collect(),
                (0..model.njoints()).map(|i| (i, Pose::IDENTITY)).collect(),
            ),
            Placed::Frames => (
                (1..model.njoints()).collect(),
                model
                    .frames
                    .iter()
                    .map(|f| (f.parent_joint, f.placement))
                    .collect(),
            ),
            Placed::Selected(frames) => {
                let mut needed = vec![false; model.njoints()];
                for &f in frames {
                    for &i in model.support(model.frames[f].parent_joint) {
                        needed[i] = true;
                    }
                }
                let sources = frames
                    .iter()
                    .map(|&f| (model.frames[f].parent_joint, model.frames[f].placement))
                    .collect();
                (
                    (1..model.njoints()).filter(|&i| needed[i]).collect(),
                    sources,
                )
            }
        };
        // Joint and body frames mostly sit on their joint, and a fixed joint's
        // frame on its child link's: each distinct pose is transposed once.
        // Equal sources share a joint, so each is looked for among its
        // joint's only (a Python call of one configuration builds this too).
        let mut by_joint: Vec<usize> = (0..sources.len()).collect();
        by_joint.sort_by_key(|&k| sources[k].0);
        let mut first_of: Vec<usize> = (0..sources.len()).collect();
        for group in by_joint.chunk_by(|&a, &b| sources[a].0 == sources[b].0) {
            for (g, &k) in group.iter().enumerate() {
                // The group keeps output order, so the first equal one is earliest.
                if let Some(&e) = group[..g].iter().find(|&&e| sources[e] == sources[k]) {
                    first_of[k] = first_of[e];
                }
            }
        }
        let mut offsets = Vec::new();
        let mut slots = Vec::with_capacity(sources.len());
        for (slot, &source) in sources.iter().enumerate() {
            slots.push(if first_of[slot] != slot {
                Slot::Copy(first_of[slot])
            } else if source.1.is_identity() {
                Slot::Placed(source.0)
            } else {
                offsets.push(source);
                Slot::Placed(model.njoints() + offsets.len() - 1)
            });
        }
        Placements {
            model,
            qs,
            joints,
            offsets,
            slots,
        }
    }
}

impl Kernel for Placements<'_> {
    type Out = Pose;
    type Scratch<L: Lane> = PlacementScratch<L>;
    fn stride(&self) -> usize {
        self.slots.len()
    }
    fn scratch<L: Lane>(&self) -> PlacementScratch<L> {
        placement_scratch(self.model, self.offsets.len())
    }
    fn scratch_sizes(&self) -> [usize; 4] {
        [
            self.model.nq,
            self.model.njoints() + self.offsets.len(),
            0,
            0,
        ]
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
        let nj = model.njoints();
        for (m, (j, placement)) in self.offsets.iter().enumerate() {
            s.world[nj + m] = s.world[*j].compose_const(placement);
        }
        // Stores from the workspace in a loop of their own: fed straight from
        // the arithmetic, the transposes made the compiler split the lanes.
        let stride = self.slots.len();
        let shuffles = shuffles();
        for (k, slot) in self.slots.iter().enumerate() {
            match *slot {
                Slot::Placed(i) => s.world[i].store(shuffles, &mut out[k..], stride),
                Slot::Copy(earlier) => {
                    for l in 0..L::WIDTH {
                        out[l * stride + k] = out[l * stride + earlier];
                    }
                }
            }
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
        placement_scratch(self.model, 0)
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
        placement_scratch(self.model, 0)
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
