//! BVH motion capture: a hierarchy of joints with offsets and channels, then
//! one row of channel values per frame.
//!
//! Reading of the format (as Blender and the corpus references read it):
//! rotation channels compose in the order listed, each about the joint's
//! own axes, in degrees: `R = R(c1) · R(c2) · R(c3)`; position channels are
//! the joint's translation relative to its parent and replace OFFSET (which
//! stays the rest pose); `local = translate(t) · rotate(R)`; only the frames
//! the header declares are data.
//!
//! A [`Bvh`] keeps the file's own numbers (units, degrees), so writing it
//! back loses nothing. [`Bvh::skeleton`] makes a kinetree [`Model`] of it
//! (FK, Jacobians and IK work on it) and [`Bvh::clip`] its motion as a
//! kinetree [`Clip`].

mod parse;
mod write;

pub use parse::{parse_bvh, LoadedBvh};
pub use write::{write_bvh, BvhFromModelOptions};

use kinetree::animation::euler::{angles_from_rotation, axis_rotation, Axis};
use kinetree::animation::{AnimationError, Clip, Interpolation, Wrap};
use kinetree::math::{Mat3, Quat, Real, Vec3};
use kinetree::model::{FrameId, JointId, JointKind, Model, ModelBuilder};
use kinetree::spatial::Pose;

use crate::diagnostics::{ParseError, Position, Warning};

/// One channel of a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// `Xposition`, `Yposition` or `Zposition`.
    Position(Axis),
    /// `Xrotation`, `Yrotation` or `Zrotation` (degrees in the file).
    Rotation(Axis),
}

impl Channel {
    /// The channel's name as BVH writes it.
    pub fn name(self) -> String {
        match self {
            Channel::Position(a) => format!("{}position", a.letter()),
            Channel::Rotation(a) => format!("{}rotation", a.letter()),
        }
    }
}

/// A joint of the hierarchy, in file order (parents before children).
#[derive(Clone, Debug, PartialEq)]
pub struct BvhJoint {
    /// The joint's name.
    pub name: String,
    /// Its parent joint, by index (None for a root).
    pub parent: Option<usize>,
    /// `OFFSET`: where it sits in its parent's frame (the file's units).
    pub offset: Vec3,
    /// `CHANNELS`, in file order.
    pub channels: Vec<Channel>,
    /// Index of this joint's first channel in a frame row.
    pub channel_start: usize,
    /// The End Site's offset, for a joint that has one.
    pub end_site: Option<Vec3>,
    /// Line of the joint's ROOT or JOINT keyword (1-based; 0 when made in code).
    pub line: u32,
}

impl BvhJoint {
    fn rotation_axes(&self) -> impl Iterator<Item = Axis> + '_ {
        self.channels.iter().filter_map(|c| match c {
            Channel::Rotation(a) => Some(*a),
            Channel::Position(_) => None,
        })
    }
    fn has_position(&self) -> bool {
        self.channels
            .iter()
            .any(|c| matches!(c, Channel::Position(_)))
    }
    /// The kinetree joint that moves as these channels do.
    fn joint_kind(&self) -> (JointKind, Vec3) {
        let rotations: Vec<Axis> = self.rotation_axes().collect();
        if self.has_position() {
            (JointKind::Floating, Vec3::Z)
        } else {
            match rotations.as_slice() {
                [] => (JointKind::Fixed, Vec3::Z),
                [a] => (JointKind::Continuous, a.unit()),
                _ => (JointKind::Spherical, Vec3::Z),
            }
        }
    }
    /// Three distinct rotation axes in order, when the channels have them.
    fn tait_bryan(&self) -> Option<[Axis; 3]> {
        let r: Vec<Axis> = self.rotation_axes().collect();
        match r.as_slice() {
            [a, b, c] if a != b && b != c && a != c => Some([*a, *b, *c]),
            _ => None,
        }
    }
}

/// A BVH document: hierarchy and motion in the file's own units and degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Every joint, parents first (file order).
    pub joints: Vec<BvhJoint>,
    /// Values per frame row.
    pub channel_count: usize,
    /// Seconds per frame.
    pub frame_time: Real,
    /// Rows of motion (`Frames:`).
    pub frame_count: usize,
    /// `frame_count × channel_count` values, row after row.
    pub motion: Vec<Real>,
}

/// A BVH hierarchy as a kinetree model, with where each BVH joint went.
#[derive(Clone, Debug)]
pub struct BvhSkeleton {
    /// The skeleton as a model (in metres after the scale).
    pub model: Model,
    /// Scale applied to the file's lengths (1: the file's units).
    pub scale: Real,
    /// Per BVH joint: the model joint that carries its channels (0 for a joint without channels).
    pub joints: Vec<JointId>,
    /// Per BVH joint: its body frame (world position and rotation of the joint).
    pub frames: Vec<FrameId>,
    /// Per BVH joint: the frame of its End Site.
    pub end_sites: Vec<Option<FrameId>>,
}

impl Bvh {
    /// Duration from the first frame to the last (s).
    pub fn duration(&self) -> Real {
        self.frame_count.saturating_sub(1) as Real * self.frame_time
    }

    /// The channel values of frame `frame` (file order).
    pub fn row(&self, frame: usize) -> &[Real] {
        &self.motion[frame * self.channel_count..(frame + 1) * self.channel_count]
    }

    /// Largest distance between two joints or end sites at the rest pose:
    /// the skeleton's size, for tolerances.
    pub fn rest_extent(&self) -> Real {
        let mut world = vec![Vec3::ZERO; self.joints.len()];
        let mut points = Vec::new();
        for (i, j) in self.joints.iter().enumerate() {
            world[i] = j.parent.map_or(Vec3::ZERO, |p| world[p]) + j.offset;
            points.push(world[i]);
            if let Some(e) = j.end_site {
                points.push(world[i] + e);
            }
        }
        let (mut lo, mut hi) = (Vec3([Real::INFINITY; 3]), Vec3([Real::NEG_INFINITY; 3]));
        for p in &points {
            for a in 0..3 {
                lo.0[a] = lo.0[a].min(p.0[a]);
                hi.0[a] = hi.0[a].max(p.0[a]);
            }
        }
        (hi - lo).norm()
    }

    /// Multiplies every length (offsets, end sites, position channels) by `s`.
    pub fn scale(&mut self, s: Real) {
        for j in &mut self.joints {
            j.offset = j.offset.scale(s);
            j.end_site = j.end_site.map(|e| e.scale(s));
        }
        if self.channel_count == 0 {
            return;
        }
        for row in self.motion.chunks_exact_mut(self.channel_count) {
            for j in &self.joints {
                for (k, c) in j.channels.iter().enumerate() {
                    if matches!(c, Channel::Position(_)) {
                        row[j.channel_start + k] *= s;
                    }
                }
            }
        }
    }

    /// The kinetree model of the hierarchy, lengths times `scale`. Each BVH
    /// joint becomes a link and a joint of its name: floating with position
    /// channels, continuous with one rotation channel, spherical with more,
    /// fixed with none; several roots hang from a `world` link. End Sites
    /// are operational frames named `<joint>/end`.
    pub fn skeleton(&self, scale: Real) -> Result<BvhSkeleton, ParseError> {
        let names: std::collections::HashSet<&str> =
            self.joints.iter().map(|j| j.name.as_str()).collect();
        let mut world = "world".to_string();
        while names.contains(world.as_str()) {
            world.push('_');
        }
        let mut b = ModelBuilder::new("bvh").link(&world);
        for j in &self.joints {
            let (kind, axis) = j.joint_kind();
            let parent = j.parent.map_or(world.as_str(), |p| &self.joints[p].name);
            b = b.link(&j.name).joint(
                &j.name,
                kind,
                parent,
                &j.name,
                Pose::from_translation(j.offset.scale(scale)),
                axis,
            );
        }
        let mut model = b.build().map_err(|e| {
            let line = e.joint.and_then(|i| self.joints.get(i)).map(|j| j.line);
            ParseError::new(
                line.map(|line| Position { line, column: 1 }),
                e.problem.to_string(),
            )
        })?;
        let mut frames = Vec::with_capacity(self.joints.len());
        let mut joints = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            // `frame_id` finds the link (body) frame first.
            let f = model
                .frame_id(&j.name)
                .ok_or_else(|| ParseError::new(None, format!("joint `{}` lost", j.name)))?;
            frames.push(f);
            joints.push(model.joint_id(&j.name).unwrap_or(0));
        }
        let mut end_sites = Vec::with_capacity(self.joints.len());
        for (j, &f) in self.joints.iter().zip(&frames) {
            let site = match j.end_site {
                Some(e) => {
                    let name = format!("{}/end", j.name);
                    let at = Pose::from_translation(e.scale(scale));
                    let id = model.add_operational_frame(&name, f, at).map_err(|e| {
                        ParseError::new(
                            Some(Position {
                                line: j.line,
                                column: 1,
                            }),
                            e.to_string(),
                        )
                    })?;
                    Some(id)
                }
                None => None,
            };
            end_sites.push(site);
        }
        Ok(BvhSkeleton {
            model,
            scale,
            joints,
            frames,
            end_sites,
        })
    }

    /// The configuration of frame `frame` (0-based), written into `q`.
    pub fn frame_q(&self, skeleton: &BvhSkeleton, frame: usize, q: &mut [Real]) {
        let row = self.row(frame);
        for (j, &mj) in self.joints.iter().zip(&skeleton.joints) {
            if mj == 0 {
                continue;
            }
            let joint = &skeleton.model.joints()[mj];
            let values = &row[j.channel_start..j.channel_start + j.channels.len()];
            let out = &mut q[joint.idx_q..joint.idx_q + joint.nq];
            let mut r = Mat3::IDENTITY;
            let mut p = j.offset;
            for (c, &v) in j.channels.iter().zip(values) {
                match c {
                    Channel::Rotation(a) => r = r.mul_mat(&axis_rotation(*a, v.to_radians())),
                    Channel::Position(a) => p.0[a.index()] = v,
                }
            }
            match joint.kind {
                JointKind::Continuous => out[0] = values[0].to_radians(),
                JointKind::Spherical => out.copy_from_slice(&Quat::from_rotation(&r).0),
                JointKind::Floating => {
                    let t = (p - j.offset).scale(skeleton.scale);
                    out[..3].copy_from_slice(&t.0);
                    out[3..].copy_from_slice(&Quat::from_rotation(&r).0);
                }
                _ => {}
            }
        }
    }

    /// The motion as a clip on the skeleton's model (one key per frame).
    pub fn clip(&self, skeleton: &BvhSkeleton) -> Result<Clip, AnimationError> {
        let nq = skeleton.model.nq();
        let mut frames = vec![0.0; nq * self.frame_count.max(1)];
        if self.frame_count == 0 {
            frames.copy_from_slice(&kinetree::model::configuration::neutral(&skeleton.model));
        }
        for (f, q) in frames
            .chunks_exact_mut(nq.max(1))
            .enumerate()
            .take(self.frame_count)
        {
            self.frame_q(skeleton, f, q);
        }
        if nq == 0 {
            return Clip::new(&skeleton.model, "bvh", Vec::new(), Vec::new());
        }
        Clip::from_frames(&skeleton.model, "bvh", 0.0, self.frame_time, &frames)
    }

    /// This hierarchy with its motion replaced by `clip` sampled every
    /// `frame_time` seconds over the clip's duration. Each joint keeps its
    /// channels; a joint whose rotation channels are not three distinct axes
    /// is given `Zrotation Xrotation Yrotation` (with a warning).
    pub fn resampled(
        &self,
        skeleton: &BvhSkeleton,
        clip: &Clip,
        frame_time: Real,
        interp: Interpolation,
        warnings: &mut Vec<Warning>,
    ) -> Result<Bvh, AnimationError> {
        if !(frame_time.is_finite() && frame_time > 0.0) {
            return Err(AnimationError::BadTimes {
                joint: "bvh".into(),
                reason: format!("need a positive frame time, not {frame_time}"),
            });
        }
        let mut out = self.clone();
        for j in &mut out.joints {
            if j.rotation_axes().count() >= 2 && j.tait_bryan().is_none() {
                warnings.push(Warning {
                    position: Some(Position { line: j.line, column: 1 }),
                    message: format!(
                        "joint `{}`: rotation channels {} are rewritten as Zrotation Xrotation Yrotation",
                        j.name,
                        j.channels.iter().map(|c| c.name()).collect::<Vec<_>>().join(" ")
                    ),
                });
                j.channels.retain(|c| matches!(c, Channel::Position(_)));
                j.channels
                    .extend([Axis::Z, Axis::X, Axis::Y].map(Channel::Rotation));
            }
        }
        let mut start = 0;
        for j in &mut out.joints {
            j.channel_start = start;
            start += j.channels.len();
        }
        out.channel_count = start;
        let count = if self.frame_count == 0 {
            0
        } else {
            frames_over(clip.duration(), frame_time)
        };
        out.frame_count = count;
        out.frame_time = frame_time;
        out.motion = vec![0.0; count * out.channel_count];
        let mut q = clip.rest().to_vec();
        let mut previous: Vec<Real> = Vec::new();
        let is_angle = rotation_mask(&out.joints);
        for f in 0..count {
            let t = clip.start() + f as Real * frame_time;
            clip.sample(&skeleton.model, t, interp, Wrap::Clamp, &mut q)?;
            let mut row = out.q_to_row(skeleton, &q);
            unwrap_angles(&mut row, &previous, &is_angle);
            out.motion[f * out.channel_count..(f + 1) * out.channel_count].copy_from_slice(&row);
            previous = row;
        }
        Ok(out)
    }

    /// Channel values (file units, degrees) that give configuration `q`.
    fn q_to_row(&self, skeleton: &BvhSkeleton, q: &[Real]) -> Vec<Real> {
        let mut row = vec![0.0; self.channel_count];
        for (j, &mj) in self.joints.iter().zip(&skeleton.joints) {
            if mj == 0 {
                continue;
            }
            let joint = &skeleton.model.joints()[mj];
            let v = &q[joint.idx_q..joint.idx_q + joint.nq];
            let (r, p) = match joint.kind {
                JointKind::Continuous => {
                    let a = j.rotation_axes().next().unwrap_or(Axis::Z);
                    (axis_rotation(a, v[0]), j.offset)
                }
                JointKind::Spherical => (quat_rotation(v), j.offset),
                JointKind::Floating => (
                    quat_rotation(&v[3..]),
                    j.offset + Vec3([v[0], v[1], v[2]]).scale(1.0 / skeleton.scale),
                ),
                _ => (Mat3::IDENTITY, j.offset),
            };
            let angles = match (joint.kind, j.tait_bryan()) {
                (JointKind::Continuous, _) => [v[0], 0.0, 0.0],
                (_, Some(order)) => angles_from_rotation(order, &r).unwrap_or([0.0; 3]),
                _ => [0.0; 3],
            };
            let mut k = 0;
            for (c, slot) in j.channels.iter().zip(&mut row[j.channel_start..]) {
                match c {
                    Channel::Position(a) => *slot = p.0[a.index()],
                    Channel::Rotation(_) => {
                        *slot = angles.get(k).copied().unwrap_or(0.0).to_degrees();
                        k += 1;
                    }
                }
            }
        }
        row
    }
}

fn quat_rotation(v: &[Real]) -> Mat3 {
    Quat([v[0], v[1], v[2], v[3]])
        .normalized()
        .unwrap_or(Quat::IDENTITY)
        .to_rotation()
}

/// Frames from 0 to `duration` every `step` seconds, both ends included.
pub(crate) fn frames_over(duration: Real, step: Real) -> usize {
    (duration / step + 1e-9).floor() as usize + 1
}

/// Per value of a frame row (joints in file order): whether it is a rotation channel.
pub(crate) fn rotation_mask(joints: &[BvhJoint]) -> Vec<bool> {
    joints
        .iter()
        .flat_map(|j| j.channels.iter().map(|c| matches!(c, Channel::Rotation(_))))
        .collect()
}

/// Rotation channels moved by whole turns to lie within half a turn of the
/// previous frame's, so curves do not jump at ±180°.
pub(crate) fn unwrap_angles(row: &mut [Real], previous: &[Real], is_angle: &[bool]) {
    if previous.len() != row.len() {
        return;
    }
    for ((v, p), angle) in row.iter_mut().zip(previous).zip(is_angle) {
        if *angle {
            *v += 360.0 * ((p - *v) / 360.0).round();
        }
    }
}
