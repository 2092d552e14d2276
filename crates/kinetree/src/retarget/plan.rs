//! What the two rest poses say, once: the turn from the source's world to
//! the target's, lengths, rotation offsets, soles; and each frame's key-body
//! targets from the source's motion.

use super::parts::{find_parts, is_ancestor, Part, PartMap, Side};
use super::{
    Body, BodyPair, Mapping, Mode, RetargetError, RetargetOptions, Scale, BODY_POSITION_WEIGHT,
    FOOT_POSITION_WEIGHT, TRUNK_ORIENTATION_WEIGHT,
};
use crate::collision::Shape;
use crate::kinematics::{forward_kinematics, update_frame_placements};
use crate::math::tolerance::NORM_EPSILON;
use crate::math::{Mat3, Real, Vec3};
use crate::model::{FrameId, JointId, JointKind, Model};
use crate::spatial::Pose;
use crate::Data;

/// Segments shorter than this share of the skeleton's size take the root's scale.
const SHORT_SEGMENT: Real = 1e-3;

/// Feet-to-pelvis at rest within this cosine of the stated up axis: the axis stands.
const UPRIGHT: Real = 0.7;

/// A model at its rest pose.
pub(crate) struct Rest {
    /// The world's up axis (the stated one unless the rest pose stands along another).
    pub up: Vec3,
    pub joints: Vec<Pose>,
    pub frames: Vec<Pose>,
    pub parts: PartMap,
    /// `[forward, left, up]` as columns (world axes).
    pub facing: Mat3,
    /// Hip to knee to ankle, averaged over the sides found (m).
    pub leg_length: Real,
    /// Largest distance between two joints: the size tolerances scale with.
    pub size: Real,
}

impl Rest {
    pub fn new(body: &Body, which: &'static str) -> Result<Rest, RetargetError> {
        let model = body.model;
        if body.rest.len() != model.nq() || body.rest.iter().any(|x| !x.is_finite()) {
            return Err(RetargetError::BadRest { which });
        }
        let up = body.up.normalized().ok_or(RetargetError::BadOption {
            name: "up",
            expected: "a non-zero axis",
        })?;
        let mut data = Data::new(model);
        forward_kinematics(model, &mut data, body.rest)
            .map_err(|_| RetargetError::BadRest { which })?;
        update_frame_placements(model, &mut data);
        let joints = data.world_from_joint.clone();
        let frames = data.world_from_frame.clone();
        let positions: Vec<Vec3> = joints.iter().map(|p| p.translation).collect();
        let parts = find_parts(model, &positions);
        let at = |p: Part| parts.get(p).map(|f| frames[f].translation);
        // A rest pose standing along another axis than the format's (a y-up
        // URDF) says where up is: the world axis nearest feet-to-pelvis.
        let standing = match (
            at(Part::Pelvis),
            at(Part::Foot(Side::Left)),
            at(Part::Foot(Side::Right)),
        ) {
            (Some(p), Some(l), Some(r)) => (p - (l + r) * 0.5).normalized(),
            _ => None,
        };
        let up = match standing {
            Some(v) if v.dot(up) < UPRIGHT => {
                let k = (0..3)
                    .max_by(|&a, &b| v.0[a].abs().total_cmp(&v.0[b].abs()))
                    .unwrap_or(2);
                let mut axis = Vec3::ZERO;
                axis.0[k] = v.0[k].signum();
                axis
            }
            _ => up,
        };
        let across = [
            (Part::Hip(Side::Left), Part::Hip(Side::Right)),
            (Part::Foot(Side::Left), Part::Foot(Side::Right)),
            (Part::Shoulder(Side::Left), Part::Shoulder(Side::Right)),
        ]
        .iter()
        .find_map(|&(l, r)| {
            let d = at(l)? - at(r)?;
            (d - up * d.dot(up)).normalized()
        });
        // Without sides, the conventions: +x is left when y is up (BVH,
        // glTF), +y when z is up (REP 103).
        let left = across.unwrap_or_else(|| {
            let guess = if up.dot(Vec3::Y).abs() > 0.5 {
                Vec3::X
            } else {
                Vec3::Y
            };
            (guess - up * guess.dot(up)).normalized().unwrap_or(Vec3::X)
        });
        let forward = left.cross(up);
        let facing = Mat3::from_cols(forward, left, up);
        let mut legs = Vec::new();
        for s in [Side::Left, Side::Right] {
            if let (Some(h), Some(k), Some(f)) =
                (at(Part::Hip(s)), at(Part::Knee(s)), at(Part::Foot(s)))
            {
                legs.push((k - h).norm() + (f - k).norm());
            } else if let (Some(p), Some(f)) = (at(Part::Pelvis), at(Part::Foot(s))) {
                legs.push((f - p).norm());
            }
        }
        let mut size: Real = 0.0;
        for a in &positions {
            for b in &positions {
                size = size.max((*a - *b).norm());
            }
        }
        let leg_length = if legs.is_empty() {
            // The pelvis's height over the lowest joint.
            let low = positions
                .iter()
                .map(|p| p.dot(up))
                .fold(Real::INFINITY, Real::min);
            at(Part::Pelvis).map_or(size * 0.5, |p| p.dot(up) - low)
        } else {
            legs.iter().sum::<Real>() / legs.len() as Real
        };
        Ok(Rest {
            up,
            joints,
            frames,
            parts,
            facing,
            leg_length: leg_length.max(NORM_EPSILON),
            size: size.max(NORM_EPSILON),
        })
    }
}

/// A key body as planned.
#[derive(Clone, Debug)]
pub(crate) struct PairPlan {
    pub pair: BodyPair,
    /// The pair whose target this one's is chained from (`None` for the root).
    pub key_parent: Option<usize>,
    /// Target length per source length of the segment from the key parent.
    pub scale: Real,
    /// `target_rotation = align · source_rotation · offset`.
    pub offset: Mat3,
    /// Points of the source body below the frame (frame axes, at rest).
    pub source_sole_points: Vec<Vec3>,
    /// Points of the target body below the frame (frame axes), which must stay above ground.
    pub sole_points: Vec<Vec3>,
    /// The source frame's world rotation at rest.
    pub source_rest_rotation: Mat3,
    /// The source frame's axis that is up at rest (its own axes).
    pub source_up_local: Vec3,
    /// The target frame's axis that is up when the source's is (its own
    /// axes): at rest, or through a bind correction, the source's up carried
    /// by `offset`, so a flat source foot holds the target's as it copies it.
    pub target_up_local: Vec3,
    /// The part, where the pair is one.
    pub part: Option<Part>,
    /// Whether the segment from the key parent is the trunk's (pelvis to
    /// hip, torso to shoulder): it turns with the key parent's body, as
    /// the target's own segment; a limb's segment takes the source's direction.
    pub rigid: bool,
    /// The target's segment from the key parent at rest (world axes).
    pub rest_segment: Vec3,
    /// The source frame's name, for reports.
    pub source_name: String,
}

/// Everything fixed before the frames are read.
pub(crate) struct Plan {
    pub mode: Mode,
    pub pairs: Vec<PairPlan>,
    /// Source world → target world.
    pub align: Mat3,
    pub up_s: Vec3,
    pub up_t: Vec3,
    pub root_scale: Real,
    pub source_leg: Real,
    pub target_size: Real,
    pub ground: Option<Real>,
    /// Robots: the root's hip pairs (both sides, held rigidly by the root),
    /// by which the root is placed (see [`Plan::key_targets`]).
    pub hips: Option<[usize; 2]>,
}

/// Each frame's key-body targets, and the source's own poses of them.
pub(crate) struct Keys {
    pub frames: usize,
    pub pairs: usize,
    /// `frames × pairs` target positions and rotations (target world).
    pub position: Vec<Vec3>,
    pub rotation: Vec<Mat3>,
    /// The source's poses of the same bodies (source world).
    pub source_position: Vec<Vec3>,
    pub source_rotation: Vec<Mat3>,
    /// Height of the source's floor (along its up).
    pub floor: Real,
    /// Height of the target's ground.
    pub ground: Real,
    /// How far the whole motion was lowered so that flat feet in contact
    /// stand on the ground (character mode; see `contacts::settle`).
    pub lowered: Real,
}

impl Keys {
    pub fn at(&self, frame: usize, pair: usize) -> usize {
        frame * self.pairs + pair
    }
}

pub(crate) fn check_frames(
    model: &Model,
    frames: &[Real],
    frame_time: Real,
) -> Result<(), RetargetError> {
    let nq = model.nq();
    if frames.is_empty() {
        return Err(RetargetError::NoFrames);
    }
    if nq == 0 || !frames.len().is_multiple_of(nq) {
        return Err(RetargetError::FrameSize {
            len: frames.len(),
            nq,
        });
    }
    if !(frame_time.is_finite() && frame_time > 0.0) {
        return Err(RetargetError::BadFrameTime(frame_time));
    }
    if let Some(i) = frames.iter().position(|x| !x.is_finite()) {
        return Err(RetargetError::NonFinite {
            frame: i / nq,
            index: i % nq,
        });
    }
    Ok(())
}

/// Whether every target body of the mapping turns freely (a ball or free joint).
fn turns_freely(model: &Model, frame: FrameId) -> bool {
    let j = model.frames()[frame].parent_joint;
    j != 0
        && matches!(
            model.joints()[j].kind,
            JointKind::Spherical | JointKind::Floating
        )
}

fn joint_of(model: &Model, f: FrameId) -> JointId {
    model.frames()[f].parent_joint
}

/// Default weights of a part: `(position, orientation, contact)`.
fn weights(part: Part) -> (Real, Real, bool) {
    match part {
        Part::Pelvis => (BODY_POSITION_WEIGHT, TRUNK_ORIENTATION_WEIGHT, false),
        Part::Torso => (0.5 * BODY_POSITION_WEIGHT, TRUNK_ORIENTATION_WEIGHT, false),
        Part::Head | Part::Neck => (0.0, 0.5 * TRUNK_ORIENTATION_WEIGHT, false),
        Part::Foot(_) => (FOOT_POSITION_WEIGHT, TRUNK_ORIENTATION_WEIGHT, true),
        Part::Toe(_) | Part::Clavicle(_) => (0.0, 0.0, false),
        _ => (BODY_POSITION_WEIGHT, 0.0, false),
    }
}

fn pair(part: Part, source: FrameId, target: FrameId) -> BodyPair {
    let (position_weight, orientation_weight, contact) = weights(part);
    BodyPair {
        name: part.name(),
        source,
        target,
        position_weight,
        orientation_weight,
        contact,
        rotation_offset: None,
        position_offset: Vec3::ZERO,
    }
}

/// The name without a namespace (`mixamorig:Hips` → `hips`).
fn plain(name: &str) -> String {
    name.rsplit(':').next().unwrap_or(name).to_ascii_lowercase()
}

pub(crate) fn auto_mapping(
    source: &Body,
    target: &Body,
    mode: Mode,
) -> Result<Mapping, RetargetError> {
    let rs = Rest::new(source, "source")?;
    let rt = Rest::new(target, "target")?;
    for (which, rest) in [("source", &rs), ("target", &rt)] {
        for part in [
            Part::Pelvis,
            Part::Foot(Side::Left),
            Part::Foot(Side::Right),
        ] {
            if rest.parts.get(part).is_none() {
                return Err(RetargetError::Missing {
                    which,
                    part: part.name(),
                });
            }
        }
    }
    let mut bodies = Vec::new();
    for &(part, sf) in &rs.parts.bodies {
        if let Some(tf) = rt.parts.get(part) {
            bodies.push(pair(part, sf, tf));
        }
    }
    let character = match mode {
        Mode::Character => true,
        Mode::Robot => false,
        Mode::Auto => bodies.iter().all(|b| turns_freely(target.model, b.target)),
    };
    if !character {
        // Robots follow the limbs' joints; collar bones, toes and necks are theirs to place.
        bodies.retain(|b| {
            let part = rs
                .parts
                .bodies
                .iter()
                .find(|(_, f)| *f == b.source)
                .map(|(p, _)| *p);
            !matches!(
                part,
                Some(Part::Toe(_) | Part::Clavicle(_) | Part::Neck | Part::Head)
            )
        });
        return Ok(Mapping { bodies });
    }
    add_character_bones(source, target, &rs, &rt, &mut bodies);
    Ok(Mapping { bodies })
}

/// Bones named alike, then the bones between two paired ones, each to
/// the source bone at the nearest share of the chain's length.
fn add_character_bones(
    source: &Body,
    target: &Body,
    rs: &Rest,
    rt: &Rest,
    bodies: &mut Vec<BodyPair>,
) {
    let (ms, mt) = (source.model, target.model);
    let body_frames = |m: &Model| -> Vec<FrameId> {
        super::parts::moving_bodies(m)
            .into_iter()
            .map(|(f, _)| f)
            .collect()
    };
    let (bs, bt) = (body_frames(ms), body_frames(mt));
    let paired = |bodies: &Vec<BodyPair>, s: Option<FrameId>, t: Option<FrameId>| {
        bodies
            .iter()
            .any(|b| Some(b.source) == s || Some(b.target) == t)
    };
    let mut named = Vec::new();
    for &t in &bt {
        let name = plain(&mt.frames()[t].name);
        if let Some(&s) = bs.iter().find(|&&s| plain(&ms.frames()[s].name) == name) {
            if !paired(bodies, Some(s), Some(t)) && !named.iter().any(|p: &BodyPair| p.source == s)
            {
                named.push(BodyPair {
                    name: mt.frames()[t].name.clone(),
                    ..pair(Part::Toe(Side::Left), s, t)
                });
            }
        }
    }
    bodies.extend(named);
    // Chains between a paired bone and the nearest paired bone above it.
    let body_of = |m: &Model, frames: &[FrameId], j: JointId| {
        frames.iter().copied().find(|&f| joint_of(m, f) == j)
    };
    let mut extra = Vec::new();
    for b in bodies.iter() {
        let (js, jt) = (joint_of(ms, b.source), joint_of(mt, b.target));
        let above_t: Vec<JointId> = mt.support(jt).iter().rev().skip(1).copied().collect();
        let Some(top) = above_t
            .iter()
            .position(|&j| bodies.iter().any(|c| joint_of(mt, c.target) == j))
        else {
            continue;
        };
        let top_t = above_t[top];
        let Some(c) = bodies.iter().find(|c| joint_of(mt, c.target) == top_t) else {
            continue;
        };
        let top_s = joint_of(ms, c.source);
        let path_t: Vec<JointId> = above_t[..top].iter().rev().copied().collect();
        let path_s: Vec<JointId> = ms
            .support(js)
            .iter()
            .copied()
            .skip_while(|&j| j != top_s)
            .skip(1)
            .take_while(|&j| j != js)
            .collect();
        if path_t.is_empty() || path_s.is_empty() || !ms.support(js).contains(&top_s) {
            continue;
        }
        let share = |joints: &[Pose], path: &[JointId], from: JointId, to: JointId| -> Vec<Real> {
            let mut acc = Vec::new();
            let mut len = 0.0;
            let mut prev = joints[from].translation;
            for &j in path {
                len += (joints[j].translation - prev).norm();
                prev = joints[j].translation;
                acc.push(len);
            }
            let total = len + (joints[to].translation - prev).norm();
            acc.iter()
                .map(|a| if total > 0.0 { a / total } else { 0.5 })
                .collect()
        };
        let st = share(&rt.joints, &path_t, top_t, jt);
        let ss = share(&rs.joints, &path_s, top_s, js);
        for (k, &j) in path_t.iter().enumerate() {
            let nearest = (0..path_s.len())
                .min_by(|&a, &b| (ss[a] - st[k]).abs().total_cmp(&(ss[b] - st[k]).abs()))
                .map(|i| path_s[i]);
            if let (Some(t), Some(s)) = (
                body_of(mt, &bt, j),
                nearest.and_then(|s| body_of(ms, &bs, s)),
            ) {
                if !paired(bodies, None, Some(t)) && !extra.iter().any(|p: &BodyPair| p.target == t)
                {
                    extra.push(BodyPair {
                        name: mt.frames()[t].name.clone(),
                        ..pair(Part::Toe(Side::Left), s, t)
                    });
                }
            }
        }
    }
    bodies.extend(extra);
}

/// The lowest point of a shape at `world_from_shape` along `-up`.
fn lowest_point(shape: &Shape, world_from_shape: &Pose, dir: Vec3) -> Vec3 {
    let d = world_from_shape.rotation.tr_mul_vec(dir);
    let local = match shape {
        Shape::Sphere { radius } => d * *radius,
        Shape::Capsule {
            radius,
            half_length,
        } => Vec3::new(0.0, 0.0, half_length.copysign(d.z())) + d * *radius,
        Shape::Box { half_extents } => Vec3::new(
            half_extents.x().copysign(d.x()),
            half_extents.y().copysign(d.y()),
            half_extents.z().copysign(d.z()),
        ),
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            let radial = Vec3::new(d.x(), d.y(), 0.0)
                .normalized()
                .unwrap_or(Vec3::ZERO);
            radial * *radius + Vec3::new(0.0, 0.0, half_length.copysign(d.z()))
        }
        Shape::Hull(h) => h.support(d),
    };
    world_from_shape.transform_point(local)
}

impl Plan {
    pub fn new(
        source: &Body,
        target: &Body,
        mapping: &Mapping,
        options: &RetargetOptions,
    ) -> Result<Plan, RetargetError> {
        check_options(options)?;
        let rs = Rest::new(source, "source")?;
        let rt = Rest::new(target, "target")?;
        let (ms, mt) = (source.model, target.model);
        if mapping.bodies.is_empty() {
            return Err(RetargetError::BadMapping("no bodies are mapped".into()));
        }
        for b in &mapping.bodies {
            if b.source >= ms.frames().len() || b.target >= mt.frames().len() {
                return Err(RetargetError::BadMapping(format!(
                    "`{}` names a frame the model lacks",
                    b.name
                )));
            }
            let w = [b.position_weight, b.orientation_weight];
            if w.iter().any(|x| !(x.is_finite() && *x >= 0.0)) || !b.position_offset.is_finite() {
                return Err(RetargetError::BadMapping(format!(
                    "`{}`: weights must be finite and at least 0, offsets finite",
                    b.name
                )));
            }
        }
        for (i, b) in mapping.bodies.iter().enumerate() {
            if let Some(c) = mapping.bodies[..i].iter().find(|c| c.target == b.target) {
                return Err(RetargetError::BadMapping(format!(
                    "target `{}` is driven by both `{}` and `{}`",
                    mt.frames()[b.target].name,
                    c.name,
                    b.name
                )));
            }
        }
        let mode = match options.mode {
            Mode::Auto if mapping.bodies.iter().all(|b| turns_freely(mt, b.target)) => {
                Mode::Character
            }
            Mode::Auto => Mode::Robot,
            Mode::Character => {
                if let Some(b) = mapping.bodies.iter().find(|b| !turns_freely(mt, b.target)) {
                    return Err(RetargetError::NotCharacter {
                        body: mt.frames()[b.target].name.clone(),
                    });
                }
                Mode::Character
            }
            Mode::Robot => Mode::Robot,
        };
        let (up_s, up_t) = (rs.up, rt.up);
        let align = rt.facing.mul_mat(&rs.facing.transpose());
        let root_scale = match options.scale {
            Scale::Auto => rt.leg_length / rs.leg_length,
            Scale::Uniform(s) => s,
        };
        // Key parents: the nearest paired ancestor in the source's tree.
        let mut pairs: Vec<PairPlan> = Vec::new();
        let depth = |f: FrameId| ms.support(joint_of(ms, f)).len();
        let mut order: Vec<usize> = (0..mapping.bodies.len()).collect();
        order[1..].sort_by_key(|&i| depth(mapping.bodies[i].source));
        for &i in &order {
            let b = &mapping.bodies[i];
            let js = joint_of(ms, b.source);
            let key_parent = if pairs.is_empty() {
                None
            } else {
                let support = ms.support(js);
                let above = pairs
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| {
                        let jp = joint_of(ms, p.pair.source);
                        jp != js && support.contains(&jp)
                    })
                    .max_by_key(|(_, p)| depth(p.pair.source))
                    .map(|(k, _)| k);
                Some(above.unwrap_or(0))
            };
            let scale = match (options.scale, key_parent) {
                (Scale::Uniform(s), _) => s,
                (Scale::Auto, None) => root_scale,
                (Scale::Auto, Some(k)) => {
                    let p = &pairs[k].pair;
                    let ls =
                        (rs.frames[b.source].translation - rs.frames[p.source].translation).norm();
                    let lt =
                        (rt.frames[b.target].translation - rt.frames[p.target].translation).norm();
                    if ls > SHORT_SEGMENT * rs.size {
                        lt / ls
                    } else {
                        root_scale
                    }
                }
            };
            let rs0 = rs.frames[b.source].rotation;
            let rt0 = rt.frames[b.target].rotation;
            let offset = match b.rotation_offset {
                Some(q) => q
                    .normalized()
                    .ok_or_else(|| {
                        RetargetError::BadMapping(format!(
                            "`{}`: rotation_offset is not a rotation",
                            b.name
                        ))
                    })?
                    .to_rotation(),
                None => align.mul_mat(&rs0).transpose().mul_mat(&rt0),
            };
            let source_sole_points = sole_points(ms, &rs, source, b.source);
            let sole_points = sole_points(mt, &rt, target, b.target);
            let part = rs
                .parts
                .bodies
                .iter()
                .find(|(_, f)| *f == b.source)
                .map(|(p, _)| *p);
            let rigid = key_parent
                .is_some_and(|k| matches!(pairs[k].part, Some(Part::Pelvis | Part::Torso)));
            let rest_segment = key_parent.map_or(Vec3::ZERO, |k: usize| {
                rt.frames[b.target].translation - rt.frames[pairs[k].pair.target].translation
            });
            pairs.push(PairPlan {
                pair: b.clone(),
                key_parent,
                scale,
                offset,
                source_sole_points,
                sole_points,
                source_rest_rotation: rs0,
                source_up_local: rs0.tr_mul_vec(up_s),
                target_up_local: rt0.tr_mul_vec(up_t),
                part,
                rigid,
                rest_segment,
                source_name: ms.frames()[b.source].name.clone(),
            });
        }
        if mode == Mode::Character {
            bind_corrections(&mut pairs, &rs, &rt, &align);
        }
        let hip = |side| {
            pairs
                .iter()
                .position(|p| p.part == Some(Part::Hip(side)) && p.key_parent == Some(0) && p.rigid)
        };
        let hips = match (mode, hip(Side::Left), hip(Side::Right)) {
            (Mode::Robot, Some(l), Some(r)) => Some([l, r]),
            _ => None,
        };
        Ok(Plan {
            mode,
            pairs,
            align,
            up_s,
            up_t,
            root_scale,
            source_leg: rs.leg_length,
            target_size: rt.size,
            ground: options.ground,
            hips,
        })
    }

    /// A key body's turn since rest, in the target's world, from the
    /// source's rotation of it now.
    fn turn_since_rest(&self, now: &Mat3, p: &PairPlan) -> Mat3 {
        self.align
            .mul_mat(now)
            .mul_mat(&p.source_rest_rotation.transpose())
            .mul_mat(&self.align.transpose())
    }

    /// Every frame's key-body targets (before contacts are held).
    pub fn key_targets(&self, source: &Body, frames: &[Real]) -> Keys {
        let model = source.model;
        let nq = model.nq();
        let n = frames.len() / nq;
        let np = self.pairs.len();
        let mut data = Data::new(model);
        let mut sp = vec![Vec3::ZERO; n * np];
        let mut sr = vec![Mat3::IDENTITY; n * np];
        for (f, q) in frames.chunks_exact(nq).enumerate() {
            crate::kinematics::place_joints(model, &mut data, q);
            for (k, p) in self.pairs.iter().enumerate() {
                let fr = &model.frames()[p.pair.source];
                let pose = data.world_from_joint[fr.parent_joint].compose(&fr.placement);
                sp[f * np + k] = pose.translation;
                sr[f * np + k] = pose.rotation;
            }
        }
        // The floor: the lowest a contact body's sole comes, else the lowest key body.
        let contact: Vec<usize> = (0..np).filter(|&k| self.pairs[k].pair.contact).collect();
        let mut floor = Real::INFINITY;
        for f in 0..n {
            for &k in &contact {
                let i = f * np + k;
                let sole = lowest(&self.pairs[k].source_sole_points, &sr[i], self.up_s);
                floor = floor.min(sp[i].dot(self.up_s) + sole);
            }
        }
        if !floor.is_finite() {
            floor = sp
                .iter()
                .map(|p| p.dot(self.up_s))
                .fold(Real::INFINITY, Real::min);
        }
        let ground = self.ground.unwrap_or(match self.mode {
            Mode::Character => floor * self.root_scale,
            _ => 0.0,
        });
        let mut position = vec![Vec3::ZERO; n * np];
        let mut rotation = vec![Mat3::IDENTITY; n * np];
        for f in 0..n {
            for (k, p) in self.pairs.iter().enumerate() {
                let i = f * np + k;
                let rot = self.align.mul_mat(&sr[i]).mul_mat(&p.offset);
                let scaled = |at: Vec3| {
                    self.align.mul_vec(at - self.up_s * floor) * self.root_scale
                        + self.up_t * ground
                };
                let pos = match (p.key_parent, self.hips) {
                    // Robots: the point between the hips goes where the
                    // source's does, scaled by the legs, and the root sits
                    // above it as on the robot. (A pelvis link can stand far
                    // above its hip joints, Talos's 0.27 m: placed as the
                    // source's pelvis, the legs would crouch by as much.)
                    (None, Some([l, r])) => {
                        let j = f * np;
                        let between = scaled((sp[j + l] + sp[j + r]) * 0.5);
                        let turn = self.turn_since_rest(&sr[i], p);
                        let rest = (self.pairs[l].rest_segment + self.pairs[r].rest_segment) * 0.5;
                        between - turn.mul_vec(rest)
                    }
                    (None, None) => scaled(sp[i]),
                    // Characters: the source scaled as one about its root.
                    (Some(_), _) if self.mode == Mode::Character => {
                        let j = f * np;
                        position[j] + self.align.mul_vec(sp[i] - sp[j]) * self.root_scale
                    }
                    (Some(kp), _) if p.rigid => {
                        let j = f * np + kp;
                        let parent = &self.pairs[kp];
                        // The key parent's turn since rest, in the target's world.
                        let turn = self.turn_since_rest(&sr[j], parent);
                        position[j] + turn.mul_vec(p.rest_segment)
                    }
                    (Some(kp), _) => {
                        let j = f * np + kp;
                        position[j] + self.align.mul_vec(sp[i] - sp[j]) * p.scale
                    }
                };
                position[i] = pos;
                rotation[i] = rot;
            }
            // Offsets after chaining, so that they do not carry down the limb.
            for (k, p) in self.pairs.iter().enumerate() {
                let i = f * np + k;
                position[i] += rotation[i].mul_vec(p.pair.position_offset);
            }
        }
        Keys {
            frames: n,
            pairs: np,
            position,
            rotation,
            source_position: sp,
            source_rotation: sr,
            floor,
            ground,
            lowered: 0.0,
        }
    }
}

/// Character mode: a bone with one paired bone below it is turned at rest
/// so that it points where the source's does (a T pose onto an A pose).
fn bind_corrections(pairs: &mut [PairPlan], rs: &Rest, rt: &Rest, align: &Mat3) {
    for i in 0..pairs.len() {
        if pairs[i].pair.rotation_offset.is_some() {
            continue;
        }
        let children: Vec<usize> = (0..pairs.len())
            .filter(|&c| pairs[c].key_parent == Some(i))
            .collect();
        let [c] = children[..] else { continue };
        let (b, k) = (&pairs[i].pair, &pairs[c].pair);
        let dt = rt.frames[k.target].translation - rt.frames[b.target].translation;
        let ds = align.mul_vec(rs.frames[k.source].translation - rs.frames[b.source].translation);
        if dt.norm() < SHORT_SEGMENT * rt.size || ds.norm() < SHORT_SEGMENT * rs.size {
            continue;
        }
        let (Some(dt), Some(ds)) = (dt.normalized(), ds.normalized()) else {
            continue;
        };
        let rs0 = rs.frames[b.source].rotation;
        let rt0 = rt.frames[b.target].rotation;
        pairs[i].offset = align
            .mul_mat(&rs0)
            .transpose()
            .mul_mat(&swing(dt, ds))
            .mul_mat(&rt0);
        // Flat is then the source's flat, as copied: a foot whose bone is
        // turned at rest is held turned, not back at the target's own rest.
        pairs[i].target_up_local = pairs[i].offset.tr_mul_vec(pairs[i].source_up_local);
    }
}

fn check_options(o: &RetargetOptions) -> Result<(), RetargetError> {
    let positive = |x: Real| x.is_finite() && x > 0.0;
    if let Scale::Uniform(s) = o.scale {
        if !positive(s) {
            return Err(RetargetError::BadOption {
                name: "scale",
                expected: "`auto` or a positive number",
            });
        }
    }
    for (name, x) in [
        ("contact_height", o.contact_height),
        ("contact_speed", o.contact_speed),
        ("max_joint_speed", o.max_joint_speed),
    ] {
        if !positive(x) {
            return Err(RetargetError::BadOption {
                name,
                expected: "a positive number",
            });
        }
    }
    for (name, x) in [("blend_time", o.blend_time), ("rest_weight", o.rest_weight)] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(RetargetError::BadOption {
                name,
                expected: "a number at least 0",
            });
        }
    }
    if o.ground.is_some_and(|g| !g.is_finite()) {
        return Err(RetargetError::BadOption {
            name: "ground",
            expected: "a finite height",
        });
    }
    if o.first_iterations == 0 || o.iterations == 0 {
        return Err(RetargetError::BadOption {
            name: "iterations",
            expected: "at least 1",
        });
    }
    Ok(())
}

/// Points below frame `f` at rest, in the frame's axes: the frames of its
/// subtree and the lowest points of its shapes, straight down and tilted
/// four ways (heel, toe, both edges).
fn sole_points(model: &Model, rest: &Rest, body: &Body, f: FrameId) -> Vec<Vec3> {
    let up = rest.up;
    let j = joint_of(model, f);
    let frame = rest.frames[f];
    let mut world = Vec::new();
    for (i, fr) in model.frames().iter().enumerate() {
        if fr.parent_joint != 0 && is_ancestor(model, j, fr.parent_joint) {
            world.push(rest.frames[i].translation);
        }
    }
    if let Some(g) = body.geometry {
        let (fwd, left) = (rest.facing.col(0), rest.facing.col(1));
        let down = -up;
        let dirs = [
            down,
            down + fwd * 0.7,
            down - fwd * 0.7,
            down + left * 0.7,
            down - left * 0.7,
        ];
        for c in &g.colliders {
            if c.joint < rest.joints.len() && is_ancestor(model, j, c.joint) {
                let pose = rest.joints[c.joint].compose(&c.placement);
                for d in dirs {
                    if let Some(d) = d.normalized() {
                        world.push(lowest_point(&c.shape, &pose, d));
                    }
                }
            }
        }
    }
    world
        .iter()
        .map(|p| frame.rotation.tr_mul_vec(*p - frame.translation))
        .collect()
}

/// The lowest of `points` (frame axes) with the frame at `rotation`: its height over the frame.
pub(crate) fn lowest(points: &[Vec3], rotation: &Mat3, up: Vec3) -> Real {
    points
        .iter()
        .map(|p| rotation.mul_vec(*p).dot(up))
        .fold(0.0, Real::min)
}

/// The smallest rotation taking unit `a` to unit `b`.
pub(crate) fn swing(a: Vec3, b: Vec3) -> Mat3 {
    let axis = a.cross(b);
    let s = axis.norm();
    let c = a.dot(b);
    if s < NORM_EPSILON {
        if c > 0.0 {
            return Mat3::IDENTITY;
        }
        // Half a turn about any axis normal to `a`.
        let other = if a.x().abs() < 0.9 { Vec3::X } else { Vec3::Y };
        let n = a.cross(other).normalized().unwrap_or(Vec3::Z);
        return Mat3::from_axis_angle(n, std::f64::consts::PI);
    }
    Mat3::from_axis_sin_cos(axis * (1.0 / s), s, c)
}
