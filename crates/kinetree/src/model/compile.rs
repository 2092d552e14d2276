//! `ModelBuilder::build` in named stages: the links checked, the joints
//! checked into a tree, its one root found, the tree walked depth-first into
//! joints and frames (fixed joints merged), mimics resolved, and the caches
//! the recursions use filled.

use std::collections::HashMap;

use super::builder::{BuildError, BuildProblem, JointSpec, ModelBuilder};
use super::compiled::{Frame, FrameKind, Joint, Mimic, Model};
use super::joint::{JointKind, JointMotion};
use crate::math::{Real, Vec3};
use crate::spatial::{Inertia, Pose, SpatialInertia};

/// The joints as a tree over the builder's links.
struct Tree<'b> {
    /// Builder joint index by name.
    joint_names: HashMap<&'b str, usize>,
    /// The builder joint whose child each link is.
    parent_joint_of: Vec<Option<usize>>,
    /// The builder joints below each link, in visiting order.
    children_of: Vec<Vec<usize>>,
    /// Each builder joint's unit axis.
    axes: Vec<Vec3>,
}

impl ModelBuilder {
    /// Checks the tree and compiles it.
    ///
    /// # Errors
    /// The first problem found, with the builder's index of the joint or
    /// link that states it.
    pub fn build(&self) -> Result<Model, BuildError> {
        let link_index = self.check_links()?;
        let tree = self.check_joints(&link_index)?;
        let root = self.root_link(&tree)?;
        let mut model = self.empty_model();
        let model_joint_of = self.place_tree(&mut model, &link_index, &tree, root)?;
        self.resolve_mimics(&mut model, &tree, &model_joint_of)?;
        fill_caches(&mut model);
        Ok(model)
    }

    /// Link index by name, every link named once with a finite, non-negative inertia.
    fn check_links(&self) -> Result<HashMap<&str, usize>, BuildError> {
        if self.links.is_empty() {
            return Err(err(BuildProblem::NoLinks, None, None));
        }
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in self.links.iter().enumerate() {
            if link_index.insert(&l.name, i).is_some() {
                return Err(err(
                    BuildProblem::DuplicateLink(l.name.clone()),
                    None,
                    Some(i),
                ));
            }
            let m = &l.inertia;
            if !(m.mass.is_finite() && m.com.is_finite() && m.inertia_com.is_finite()) {
                return Err(err(
                    BuildProblem::NonFinite {
                        what: format!("the inertia of link `{}`", l.name),
                    },
                    None,
                    Some(i),
                ));
            }
            if m.mass < 0.0 {
                return Err(err(
                    BuildProblem::NegativeMass {
                        link: l.name.clone(),
                        mass: m.mass,
                    },
                    None,
                    Some(i),
                ));
            }
        }
        Ok(link_index)
    }

    /// The joints checked (names, links, limits, axes) into a tree.
    fn check_joints<'b>(
        &'b self,
        link_index: &HashMap<&str, usize>,
    ) -> Result<Tree<'b>, BuildError> {
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        // parent_joint_of[link] = the joint whose child the link is.
        let mut parent_joint_of: Vec<Option<usize>> = vec![None; self.links.len()];
        let mut children_of: Vec<Vec<usize>> = vec![Vec::new(); self.links.len()];
        let mut axes = Vec::with_capacity(self.joints.len());
        for (i, j) in self.joints.iter().enumerate() {
            let e = |p| err(p, Some(i), None);
            if joint_names.insert(&j.name, i).is_some() {
                return Err(e(BuildProblem::DuplicateJoint(j.name.clone())));
            }
            let parent = *link_index.get(j.parent.as_str()).ok_or_else(|| {
                e(BuildProblem::UnknownParentLink {
                    joint: j.name.clone(),
                    link: j.parent.clone(),
                })
            })?;
            let child = *link_index.get(j.child.as_str()).ok_or_else(|| {
                e(BuildProblem::UnknownChildLink {
                    joint: j.name.clone(),
                    link: j.child.clone(),
                })
            })?;
            if parent == child {
                return Err(e(BuildProblem::JointToItself {
                    joint: j.name.clone(),
                }));
            }
            if let Some(first) = parent_joint_of[child] {
                return Err(e(BuildProblem::LinkWithTwoParents {
                    link: j.child.clone(),
                    first: self.joints[first].name.clone(),
                    second: j.name.clone(),
                }));
            }
            if !j.origin.is_finite() || !j.axis.is_finite() {
                return Err(e(BuildProblem::NonFinite {
                    what: format!("the origin or axis of joint `{}`", j.name),
                }));
            }
            let l = &j.limits;
            if l.lower.is_nan() || l.upper.is_nan() || l.velocity.is_nan() || l.effort.is_nan() {
                return Err(e(BuildProblem::NonFinite {
                    what: format!("a limit of joint `{}`", j.name),
                }));
            }
            if l.lower > l.upper {
                return Err(e(BuildProblem::InvertedLimits {
                    joint: j.name.clone(),
                    lower: l.lower,
                    upper: l.upper,
                }));
            }
            let axis = if j.kind.uses_axis() {
                j.axis.normalized().ok_or_else(|| {
                    e(BuildProblem::ZeroAxis {
                        joint: j.name.clone(),
                    })
                })?
            } else {
                Vec3::X
            };
            axes.push(axis);
            parent_joint_of[child] = Some(i);
            children_of[parent].push(i);
        }
        if self.children_by_name {
            for c in &mut children_of {
                c.sort_by(|&a, &b| {
                    self.joints[a]
                        .name
                        .as_bytes()
                        .cmp(self.joints[b].name.as_bytes())
                });
            }
        }
        Ok(Tree {
            joint_names,
            parent_joint_of,
            children_of,
            axes,
        })
    }

    /// The one link without a parent joint.
    fn root_link(&self, tree: &Tree) -> Result<usize, BuildError> {
        let parent_joint_of = &tree.parent_joint_of;
        let roots: Vec<usize> = (0..self.links.len())
            .filter(|&l| parent_joint_of[l].is_none())
            .collect();
        match roots.as_slice() {
            [] => Err(err(BuildProblem::NoRoot, None, Some(0))),
            [r] => Ok(*r),
            many => Err(err(
                BuildProblem::SeveralRoots(
                    many.iter().map(|&l| self.links[l].name.clone()).collect(),
                ),
                None,
                Some(many[1]),
            )),
        }
    }

    /// A model with the universe only.
    fn empty_model(&self) -> Model {
        Model {
            name: self.name.clone(),
            joints: vec![universe()],
            frames: Vec::with_capacity(self.links.len() + self.joints.len() + 1),
            inertias: vec![Inertia::ZERO],
            nq: 0,
            nv: 0,
            lower: Vec::new(),
            upper: Vec::new(),
            velocity_limit: Vec::new(),
            effort_limit: Vec::new(),
            armature: Vec::new(),
            gravity: self.gravity.unwrap_or(Vec3::new(0.0, 0.0, -9.81)),
            supports: vec![Vec::new()],
            body_inertias: Vec::new(),
            dof_parent: Vec::new(),
            subtree_nv: Vec::new(),
        }
    }

    /// The root joint (if any), then a depth-first walk from the root link:
    /// moving joints pushed, fixed ones merged as frames, each link's
    /// inertia added to its joint's body. Returns the model joint of each
    /// builder joint (None: fixed).
    fn place_tree(
        &self,
        model: &mut Model,
        link_index: &HashMap<&str, usize>,
        tree: &Tree,
        root: usize,
    ) -> Result<Vec<Option<usize>>, BuildError> {
        let (joint_names, parent_joint_of, children_of, axes) = (
            &tree.joint_names,
            &tree.parent_joint_of,
            &tree.children_of,
            &tree.axes,
        );
        // Joint index in the model of each builder joint (None: fixed).
        let mut model_joint_of: Vec<Option<usize>> = vec![None; self.joints.len()];
        // The root link, possibly on a root joint.
        let mut root_joint = 0;
        if let Some((name, kind)) = &self.root_joint {
            if let Some(&ji) = joint_names.get(name.as_str()) {
                return Err(err(
                    BuildProblem::DuplicateJoint(name.clone()),
                    Some(ji),
                    None,
                ));
            }
            if *kind != JointKind::Fixed {
                let spec = JointSpec::new(name, *kind, "", "", Pose::IDENTITY, Vec3::Z);
                root_joint = push_joint(model, &spec, Vec3::Z, 0, Pose::IDENTITY);
                model.frames.push(Frame {
                    name: name.clone(),
                    kind: FrameKind::Joint,
                    parent_joint: root_joint,
                    parent_frame: 0,
                    placement: Pose::IDENTITY,
                });
            }
        }
        // Depth-first from the root, children in the order they were stated, so
        // that joints are numbered as Pinocchio numbers them.
        let mut visited = vec![false; self.links.len()];
        let mut stack = vec![(root, Visit::Root)];
        while let Some((link, visit)) = stack.pop() {
            visited[link] = true;
            let (joint, joint_from_link, parent_frame) = match visit {
                Visit::Root => (root_joint, Pose::IDENTITY, (root_joint != 0).then_some(0)),
                Visit::Child {
                    spec: ji,
                    parent_frame,
                } => {
                    let spec = &self.joints[ji];
                    let pf = &model.frames[parent_frame];
                    let (pj, joint_from_origin) =
                        (pf.parent_joint, pf.placement.compose(&spec.origin));
                    if spec.kind == JointKind::Fixed {
                        model.frames.push(Frame {
                            name: spec.name.clone(),
                            kind: FrameKind::FixedJoint,
                            parent_joint: pj,
                            parent_frame,
                            placement: joint_from_origin,
                        });
                        (pj, joint_from_origin, Some(model.frames.len() - 1))
                    } else {
                        let id = push_joint(model, spec, axes[ji], pj, joint_from_origin);
                        model_joint_of[ji] = Some(id);
                        model.frames.push(Frame {
                            name: spec.name.clone(),
                            kind: FrameKind::Joint,
                            parent_joint: id,
                            parent_frame,
                            placement: Pose::IDENTITY,
                        });
                        (id, Pose::IDENTITY, Some(model.frames.len() - 1))
                    }
                }
            };
            let frame_id = model.frames.len();
            model.frames.push(Frame {
                name: self.links[link].name.clone(),
                kind: FrameKind::Body,
                parent_joint: joint,
                parent_frame: parent_frame.unwrap_or(frame_id),
                placement: joint_from_link,
            });
            let body = self.links[link].inertia.transformed(&joint_from_link);
            model.inertias[joint] = model.inertias[joint].combined(&body);
            // Reversed, so that the first child stated is visited first.
            for &ji in children_of[link].iter().rev() {
                let child = link_index[self.joints[ji].child.as_str()];
                stack.push((
                    child,
                    Visit::Child {
                        spec: ji,
                        parent_frame: frame_id,
                    },
                ));
            }
        }
        if let Some(l) = visited.iter().position(|v| !v) {
            let mut names = vec![self.links[l].name.clone()];
            let mut cur = l;
            while let Some(j) = parent_joint_of[cur] {
                cur = link_index[self.joints[j].parent.as_str()];
                if names.contains(&self.links[cur].name) {
                    break;
                }
                names.push(self.links[cur].name.clone());
            }
            return Err(err(BuildProblem::Cycle(names), parent_joint_of[l], Some(l)));
        }
        Ok(model_joint_of)
    }

    /// Mimic relations, resolved to a joint that is not itself a mimic.
    fn resolve_mimics(
        &self,
        model: &mut Model,
        tree: &Tree,
        model_joint_of: &[Option<usize>],
    ) -> Result<(), BuildError> {
        let joint_names = &tree.joint_names;
        // Mimic relations, resolved to a joint that is not itself a mimic.
        for (ji, spec) in self.joints.iter().enumerate() {
            let Some(mimic) = &spec.mimic else { continue };
            let e = |p| err(p, Some(ji), None);
            let scalar = |k: JointKind| k.nq() == 1 && k.nv() == 1;
            let Some(target) = model_joint_of[ji] else {
                return Err(e(BuildProblem::MimicNotScalar {
                    joint: spec.name.clone(),
                }));
            };
            let (mut mult, mut off) = (mimic.multiplier, mimic.offset);
            if !mult.is_finite() || !off.is_finite() {
                return Err(e(BuildProblem::NonFinite {
                    what: format!("the mimic multiplier or offset of joint `{}`", spec.name),
                }));
            }
            let mut source_name = mimic.joint.clone();
            let mut steps = 0;
            let source = loop {
                let Some(&si) = joint_names.get(source_name.as_str()) else {
                    return Err(e(BuildProblem::UnknownMimicJoint {
                        joint: spec.name.clone(),
                        source: source_name,
                    }));
                };
                let Some(source) = model_joint_of[si] else {
                    return Err(e(BuildProblem::UnknownMimicJoint {
                        joint: spec.name.clone(),
                        source: source_name,
                    }));
                };
                if !scalar(spec.kind) || !scalar(self.joints[si].kind) {
                    return Err(e(BuildProblem::MimicNotScalar {
                        joint: spec.name.clone(),
                    }));
                }
                steps += 1;
                if si == ji || steps > self.joints.len() {
                    return Err(e(BuildProblem::MimicCycle {
                        joint: spec.name.clone(),
                    }));
                }
                match &self.joints[si].mimic {
                    None => break source,
                    Some(next) => {
                        off += mult * next.offset;
                        mult *= next.multiplier;
                        source_name = next.joint.clone();
                    }
                }
            };
            model.joints[target].mimic = Some(Mimic {
                source,
                multiplier: mult,
                offset: off,
            });
        }
        Ok(())
    }
}

/// What the recursions use besides the joints: spatial inertias, the mass
/// matrix's sparsity, subtree sizes and supports.
fn fill_caches(model: &mut Model) {
    model.body_inertias = model.inertias.iter().map(SpatialInertia::from).collect();
    for j in &model.joints[1..] {
        for k in 0..j.nv {
            let parent = if k > 0 {
                j.idx_v + k - 1
            } else if j.parent == 0 {
                usize::MAX
            } else {
                let p = &model.joints[j.parent];
                p.idx_v + p.nv - 1
            };
            model.dof_parent.push(parent);
        }
    }
    model.subtree_nv = model.joints.iter().map(|j| j.nv).collect();
    for i in (1..model.joints.len()).rev() {
        let p = model.joints[i].parent;
        if p != 0 {
            model.subtree_nv[p] += model.subtree_nv[i];
        }
    }
    // Supports: ancestors and self, root first.
    for j in 1..model.joints.len() {
        let mut s = model.supports[model.joints[j].parent].clone();
        s.push(j);
        model.supports.push(s);
    }
}

fn err(problem: BuildProblem, joint: Option<usize>, link: Option<usize>) -> BuildError {
    BuildError {
        problem,
        joint,
        link,
    }
}

/// How the depth-first walk reached a link.
enum Visit {
    Root,
    /// Through builder joint `spec`, from the body frame `parent_frame`.
    Child {
        spec: usize,
        parent_frame: usize,
    },
}

fn universe() -> Joint {
    Joint {
        name: "universe".to_string(),
        kind: JointKind::Fixed,
        axis: Vec3::Z,
        parent: 0,
        placement: Pose::IDENTITY,
        idx_q: 0,
        nq: 0,
        idx_v: 0,
        nv: 0,
        mimic: None,
        damping: 0.0,
        friction: 0.0,
        motion: JointMotion::Universe,
        placement_columns: None,
    }
}

fn push_joint(
    model: &mut Model,
    spec: &JointSpec,
    axis: Vec3,
    parent: usize,
    placement: Pose,
) -> usize {
    let kind = spec.kind;
    let (nq, nv) = (kind.nq(), kind.nv());
    let joint = Joint {
        name: spec.name.clone(),
        kind,
        axis,
        parent,
        placement,
        idx_q: model.nq,
        nq,
        idx_v: model.nv,
        nv,
        mimic: None,
        damping: spec.damping,
        friction: spec.friction,
        motion: JointMotion::new(kind, axis),
        placement_columns: super::compiled::signed_permutation(&placement.rotation),
    };
    model.nq += nq;
    model.nv += nv;
    let limits = &spec.limits;
    let bounded = matches!(kind, JointKind::Revolute | JointKind::Prismatic);
    for _ in 0..nq {
        model.lower.push(if bounded {
            limits.lower
        } else {
            Real::NEG_INFINITY
        });
        model.upper.push(if bounded {
            limits.upper
        } else {
            Real::INFINITY
        });
    }
    for _ in 0..nv {
        model.velocity_limit.push(limits.velocity);
        model.effort_limit.push(limits.effort);
        model.armature.push(spec.armature);
    }
    model.joints.push(joint);
    model.inertias.push(Inertia::ZERO);
    model.joints.len() - 1
}
