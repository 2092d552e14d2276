//! Writing BVH: the hierarchy with tabs, the motion one frame per line.
//! Numbers are printed in Rust's shortest form that reads back to the same
//! value, so read → write → read is exact.

use std::fmt;

use kinetree::animation::euler::{angles_from_rotation, Axis};
use kinetree::animation::{AnimationError, Clip, Interpolation, Wrap};
use kinetree::kinematics;
use kinetree::math::{Real, Vec3};
use kinetree::model::{JointKind, Model};
use kinetree::Data;

use super::{Bvh, BvhJoint, Channel};

/// The BVH text of `bvh`.
pub fn write_bvh(bvh: &Bvh) -> String {
    BvhText(bvh).to_string()
}

/// A BVH as text: the hierarchy (one joint after its children's parent, in
/// file order), then the motion.
struct BvhText<'a>(&'a Bvh);

impl fmt::Display for BvhText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let bvh = self.0;
        writeln!(f, "HIERARCHY")?;
        for r in children(bvh, None) {
            write_joint(f, bvh, r, 0)?;
        }
        writeln!(f, "MOTION")?;
        writeln!(f, "Frames: {}", bvh.frame_count)?;
        writeln!(f, "Frame Time: {}", bvh.frame_time)?;
        if bvh.channel_count == 0 {
            for _ in 0..bvh.frame_count {
                writeln!(f)?;
            }
            return Ok(());
        }
        for row in bvh
            .motion
            .chunks_exact(bvh.channel_count)
            .take(bvh.frame_count)
        {
            for (k, v) in row.iter().enumerate() {
                let gap = if k > 0 { " " } else { "" };
                // `+ 0.0` turns -0 into 0.
                write!(f, "{gap}{}", v + 0.0)?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}

/// The joints whose parent is `parent`, in file order.
fn children(bvh: &Bvh, parent: Option<usize>) -> impl Iterator<Item = usize> + '_ {
    bvh.joints
        .iter()
        .enumerate()
        .filter(move |(_, j)| j.parent == parent)
        .map(|(i, _)| i)
}

/// Joint `i` and its subtree, indented by `depth` tabs.
fn write_joint(f: &mut fmt::Formatter<'_>, bvh: &Bvh, i: usize, depth: usize) -> fmt::Result {
    let j = &bvh.joints[i];
    let tabs = "\t".repeat(depth);
    let keyword = if j.parent.is_none() { "ROOT" } else { "JOINT" };
    writeln!(f, "{tabs}{keyword} {}", j.name)?;
    writeln!(f, "{tabs}{{")?;
    let o = j.offset.0;
    writeln!(f, "{tabs}\tOFFSET {} {} {}", o[0], o[1], o[2])?;
    if !j.channels.is_empty() {
        let names: Vec<String> = j.channels.iter().map(|c| c.name()).collect();
        writeln!(f, "{tabs}\tCHANNELS {} {}", names.len(), names.join(" "))?;
    }
    for k in children(bvh, Some(i)) {
        write_joint(f, bvh, k, depth + 1)?;
    }
    if let Some(e) = j.end_site {
        writeln!(f, "{tabs}\tEnd Site")?;
        writeln!(f, "{tabs}\t{{")?;
        writeln!(f, "{tabs}\t\tOFFSET {} {} {}", e.0[0], e.0[1], e.0[2])?;
        writeln!(f, "{tabs}\t}}")?;
    }
    writeln!(f, "{tabs}}}")
}

/// How a model's motion becomes BVH.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhFromModelOptions {
    /// Seconds between frames.
    pub frame_time: Real,
    /// How the clip is sampled at the frame times.
    pub interpolation: Interpolation,
    /// File units per model unit (100 writes centimetres from metres).
    pub scale: Real,
}

impl Bvh {
    /// Any model's clip as BVH: every moving joint becomes a BVH joint whose
    /// channels hold its whole local transform (the joint's placement and
    /// motion): `Zrotation Xrotation Yrotation`, after `X/Y/Zposition` for
    /// joints that translate. World positions of the joints are kept exactly;
    /// a leaf's farthest frame becomes its End Site.
    pub fn from_model(
        model: &Model,
        clip: &Clip,
        options: &BvhFromModelOptions,
    ) -> Result<Bvh, AnimationError> {
        if !(options.frame_time.is_finite() && options.frame_time > 0.0) {
            return Err(AnimationError::BadTimes {
                joint: "bvh".into(),
                reason: format!("need a positive frame time, not {}", options.frame_time),
            });
        }
        let order = [Axis::Z, Axis::X, Axis::Y];
        let mut joints = Vec::new();
        // BVH index of each model joint.
        let mut index = vec![None; model.njoints()];
        let mut start = 0;
        for (i, j) in model.joints().iter().enumerate().skip(1) {
            let translates = matches!(
                j.kind,
                JointKind::Prismatic | JointKind::Planar | JointKind::Floating
            );
            let mut channels = Vec::new();
            if translates {
                channels.extend([Axis::X, Axis::Y, Axis::Z].map(Channel::Position));
            }
            channels.extend(order.map(Channel::Rotation));
            let has_children = model.joints().iter().any(|c| c.parent == i);
            let end_site = if has_children {
                None
            } else {
                model
                    .frames()
                    .iter()
                    .filter(|f| f.parent_joint == i)
                    .map(|f| f.placement.translation)
                    .filter(|t| t.norm() > 0.0)
                    .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                    .map(|t| t.scale(options.scale))
            };
            index[i] = Some(joints.len());
            joints.push(BvhJoint {
                name: j.name.clone(),
                parent: index[j.parent],
                offset: j.placement.translation.scale(options.scale),
                channel_start: start,
                end_site,
                line: 0,
                channels,
            });
            start += joints.last().map_or(0, |j: &BvhJoint| j.channels.len());
        }
        let channel_count = start;
        let is_angle = super::rotation_mask(&joints);
        let count = super::frames_over(clip.duration(), options.frame_time);
        let mut motion = Vec::with_capacity(count * channel_count);
        let mut data = Data::new(model);
        let mut q = clip.rest().to_vec();
        let mut previous: Vec<Real> = Vec::new();
        for f in 0..count {
            let t = clip.start() + f as Real * options.frame_time;
            clip.sample(model, t, options.interpolation, Wrap::Clamp, &mut q)?;
            kinematics::forward_kinematics(model, &mut data, &q)?;
            let mut row = Vec::with_capacity(channel_count);
            // BVH joint i is model joint i + 1 (made in joint order above).
            for (i, bj) in joints.iter().enumerate() {
                let local = &data.parent_from_joint[i + 1];
                if bj.channels.len() == 6 {
                    let p: Vec3 = local.translation.scale(options.scale);
                    row.extend_from_slice(&p.0);
                }
                let a = angles_from_rotation(order, &local.rotation).unwrap_or([0.0; 3]);
                row.extend(a.map(|x| x.to_degrees()));
            }
            super::unwrap_angles(&mut row, &previous, &is_angle);
            motion.extend_from_slice(&row);
            previous = row;
        }
        Ok(Bvh {
            joints,
            channel_count,
            frame_time: options.frame_time,
            frame_count: count,
            motion,
        })
    }
}
