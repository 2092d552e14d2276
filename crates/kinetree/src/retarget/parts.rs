//! Key bodies by name: which link or bone of a skeleton or robot is the
//! pelvis, a hip, a knee… From the naming conventions of motion capture
//! (CMU/cgspeed, Mixamo, LAFAN1, Unreal's mannequin, SMPL, DAZ) and robot
//! keywords, with the kinematic tree filling what names leave open.

use crate::math::{Real, Vec3};
use crate::model::{FrameId, FrameKind, JointId, Model};

/// Left or right.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Side {
    /// The body's left (+y of a robot facing +x).
    Left,
    /// The body's right.
    Right,
}

/// A key body of a humanoid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    /// Where the legs branch.
    Pelvis,
    /// Where the arms branch (the chest).
    Torso,
    /// The neck's lowest bone.
    Neck,
    /// The head.
    Head,
    /// Collar bone (between torso and shoulder), where the skeleton has one.
    Clavicle(Side),
    /// Shoulder joint (the upper arm's bone).
    Shoulder(Side),
    /// Elbow (the forearm's bone).
    Elbow(Side),
    /// Wrist (the hand's bone).
    Hand(Side),
    /// Hip joint (the thigh's bone).
    Hip(Side),
    /// Knee (the shin's bone).
    Knee(Side),
    /// Ankle (the foot's bone).
    Foot(Side),
    /// Ball of the foot (the toes' bone).
    Toe(Side),
}

impl Part {
    /// Every part, trunk first, then left and right limbs.
    pub const ALL: [Part; 20] = [
        Part::Pelvis,
        Part::Torso,
        Part::Neck,
        Part::Head,
        Part::Hip(Side::Left),
        Part::Knee(Side::Left),
        Part::Foot(Side::Left),
        Part::Toe(Side::Left),
        Part::Hip(Side::Right),
        Part::Knee(Side::Right),
        Part::Foot(Side::Right),
        Part::Toe(Side::Right),
        Part::Clavicle(Side::Left),
        Part::Shoulder(Side::Left),
        Part::Elbow(Side::Left),
        Part::Hand(Side::Left),
        Part::Clavicle(Side::Right),
        Part::Shoulder(Side::Right),
        Part::Elbow(Side::Right),
        Part::Hand(Side::Right),
    ];

    /// The part's name in reports and maps (`left_knee`).
    pub fn name(self) -> String {
        let side = |s: Side| match s {
            Side::Left => "left",
            Side::Right => "right",
        };
        match self {
            Part::Pelvis => "pelvis".into(),
            Part::Torso => "torso".into(),
            Part::Neck => "neck".into(),
            Part::Head => "head".into(),
            Part::Clavicle(s) => format!("{}_clavicle", side(s)),
            Part::Shoulder(s) => format!("{}_shoulder", side(s)),
            Part::Elbow(s) => format!("{}_elbow", side(s)),
            Part::Hand(s) => format!("{}_hand", side(s)),
            Part::Hip(s) => format!("{}_hip", side(s)),
            Part::Knee(s) => format!("{}_knee", side(s)),
            Part::Foot(s) => format!("{}_foot", side(s)),
            Part::Toe(s) => format!("{}_toe", side(s)),
        }
    }

    /// The side of a limb's part.
    pub fn side(self) -> Option<Side> {
        match self {
            Part::Clavicle(s)
            | Part::Shoulder(s)
            | Part::Elbow(s)
            | Part::Hand(s)
            | Part::Hip(s)
            | Part::Knee(s)
            | Part::Foot(s)
            | Part::Toe(s) => Some(s),
            _ => None,
        }
    }

    /// Whether the part is a foot (a body that stands on the ground).
    pub fn is_foot(self) -> bool {
        matches!(self, Part::Foot(_))
    }
}

/// Lower-case words of a name: split at separators, at lower-to-upper
/// changes (`LeftUpLeg`), before the last capital of a run that starts a
/// word (`LHipJoint`: `l hip joint`) and between letters and digits.
pub fn words(name: &str) -> Vec<String> {
    let name = name.rsplit(':').next().unwrap_or(name);
    let chars: Vec<char> = name.chars().collect();
    let mut out = Vec::new();
    let mut word = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if !c.is_alphanumeric() {
            if !word.is_empty() {
                out.push(std::mem::take(&mut word));
            }
            continue;
        }
        if let Some(&p) = i.checked_sub(1).and_then(|k| chars.get(k)) {
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_lowercase());
            let split = (p.is_lowercase() && c.is_uppercase())
                || (p.is_uppercase() && c.is_uppercase() && next_lower)
                || (p.is_alphabetic() != c.is_alphabetic() && p.is_alphanumeric());
            if split && !word.is_empty() {
                out.push(std::mem::take(&mut word));
            }
        }
        word.extend(c.to_lowercase());
    }
    if !word.is_empty() {
        out.push(word);
    }
    out
}

/// What a name says: its side and the limb or part its words name.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Said {
    Key(Part),
    /// A trunk part whose side is not said (pelvis, torso, neck, head).
    Trunk(Part),
    /// A limb's bone the name does not place (`leg_left_3_link`).
    Limb {
        leg: bool,
        side: Side,
    },
}

/// Words that mark a digit, a finger, an end or a helper: never a key body.
const EXCLUDED: [&str; 12] = [
    "finger", "fingers", "thumb", "index", "middle", "ring", "pinky", "end", "eye", "jaw", "twist",
    "site",
];

fn side_of(words: &[String]) -> Option<Side> {
    for (i, w) in words.iter().enumerate() {
        match w.as_str() {
            "left" | "lf" => return Some(Side::Left),
            "right" | "rt" => return Some(Side::Right),
            // `l`/`r` as a word of their own (`LHip`, `thigh_l`, `L_Knee`).
            "l" if words.len() > 1 || i > 0 => return Some(Side::Left),
            "r" if words.len() > 1 || i > 0 => return Some(Side::Right),
            _ => {}
        }
    }
    None
}

/// Reads one name. `style` says whether the skeleton names upper limbs
/// `Arm`/`UpLeg` beside `ForeArm`/`Leg` (CMU, Mixamo): then `Leg` is the
/// shin and `Arm` the upper arm; otherwise they mark the limb only.
fn read(name: &str, style: Style) -> Option<Said> {
    let w = words(name);
    let has = |s: &str| w.iter().any(|x| x == s);
    let any = |list: &[&str]| w.iter().any(|x| list.contains(&x.as_str()));
    let side = side_of(&w);
    if w.iter().any(|x| EXCLUDED.contains(&x.as_str())) {
        return None;
    }
    let limb = |part: fn(Side) -> Part| side.map(|s| Said::Key(part(s)));
    if any(&["toe", "toes", "toebase", "ball"]) {
        return limb(Part::Toe);
    }
    if any(&["foot", "ankle", "sole"]) {
        return limb(Part::Foot);
    }
    if any(&["knee", "shin", "calf", "shank", "tibia", "lowerleg"])
        || (has("leg") && any(&["lower", "low"]))
        || (style.upper_words && has("leg") && !any(&["up", "upper"]))
    {
        return limb(Part::Knee);
    }
    if any(&["upleg", "thigh", "femur", "upperleg"])
        || (has("leg") && any(&["up", "upper"]))
        || (has("hip") && side.is_some())
    {
        return limb(Part::Hip);
    }
    if any(&["hand", "wrist", "palm"]) {
        return limb(Part::Hand);
    }
    if any(&["elbow", "forearm", "lowerarm", "radius", "ulna"])
        || (has("arm") && any(&["fore", "lower", "low"]))
    {
        return limb(Part::Elbow);
    }
    if any(&["upperarm", "shldr", "humerus"])
        || (has("arm") && any(&["up", "upper"]))
        || (style.upper_words && has("arm"))
    {
        return limb(Part::Shoulder);
    }
    if any(&["clavicle", "collar", "scapula"]) {
        return limb(Part::Clavicle);
    }
    if has("shoulder") {
        // CMU and Mixamo call the collar bone `Shoulder`.
        return if style.upper_words {
            limb(Part::Clavicle)
        } else {
            limb(Part::Shoulder)
        };
    }
    if has("leg") || has("arm") {
        return side.map(|side| Said::Limb {
            leg: has("leg"),
            side,
        });
    }
    if side.is_some() {
        return None;
    }
    if any(&["head"]) {
        return Some(Said::Trunk(Part::Head));
    }
    if any(&["neck"]) {
        return Some(Said::Trunk(Part::Neck));
    }
    if any(&[
        "chest", "torso", "thorax", "spine", "abdomen", "back", "waist", "trunk",
    ]) {
        return Some(Said::Trunk(Part::Torso));
    }
    if any(&["pelvis", "hips", "hip", "root"]) {
        return Some(Said::Trunk(Part::Pelvis));
    }
    None
}

/// What a body's names say: its link's, else its joint's. Where both name
/// a limb's key part and differ, the joint's wins: the body's frame sits
/// at its joint, so the joint says where the frame is (Booster T1's
/// `left_hand_link` hangs from `Left_Elbow_Yaw`: its frame is the elbow).
/// Joint names are read as robots write them (a shoulder is the shoulder,
/// not the capture files' collar bone).
fn said_of(link: &str, joint: &str, style: Style) -> Option<Said> {
    if words(link).iter().any(|x| EXCLUDED.contains(&x.as_str())) {
        return None;
    }
    let by_link = read(link, style);
    if link == joint {
        return by_link;
    }
    let by_joint = read(joint, Style { upper_words: false });
    match (by_link, by_joint) {
        (Some(Said::Key(a)), Some(Said::Key(b))) if a != b && a.side() == b.side() => by_joint,
        (None, _) => by_joint,
        _ => by_link,
    }
}

#[derive(Clone, Copy, Debug)]
struct Style {
    upper_words: bool,
}

/// The key bodies of one model: a body frame per part found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PartMap {
    /// `(part, body frame)`, in [`Part::ALL`]'s order.
    pub bodies: Vec<(Part, FrameId)>,
}

impl PartMap {
    /// The frame of `part`, where found.
    pub fn get(&self, part: Part) -> Option<FrameId> {
        self.bodies
            .iter()
            .find(|(p, _)| *p == part)
            .map(|(_, f)| *f)
    }
}

/// The model's body frames that carry a moving joint, and that joint.
/// MJCF's joint anchors (`pelvis/joint0`) give way to the file's body
/// welded on them (`pelvis`).
pub(crate) fn moving_bodies(model: &Model) -> Vec<(FrameId, JointId)> {
    let mut pick: Vec<Option<FrameId>> = vec![None; model.njoints()];
    for (i, f) in model.frames().iter().enumerate() {
        if f.kind != FrameKind::Body || f.parent_joint == 0 {
            continue;
        }
        let slot = &mut pick[f.parent_joint];
        let anchor = |k: FrameId| model.frames()[k].name.contains('/');
        match *slot {
            None => *slot = Some(i),
            Some(k) if anchor(k) && !anchor(i) => *slot = Some(i),
            _ => {}
        }
    }
    let mut out: Vec<(FrameId, JointId)> = pick
        .iter()
        .enumerate()
        .filter_map(|(j, f)| f.map(|f| (f, j)))
        .collect();
    out.sort();
    out
}

/// Whether joint `a` is `b` or above it.
pub(crate) fn is_ancestor(model: &Model, a: JointId, b: JointId) -> bool {
    model.support(b).contains(&a)
}

/// The lowest joint above (or at) both.
fn common_ancestor(model: &Model, a: JointId, b: JointId) -> JointId {
    let (sa, sb) = (model.support(a), model.support(b));
    let mut last = 0;
    for (x, y) in sa.iter().zip(sb) {
        if x != y {
            break;
        }
        last = *x;
    }
    last
}

/// Finds the key bodies of `model` from its names, with `rest` (world
/// positions of every joint at the rest pose) to place what the names do not.
pub fn find_parts(model: &Model, rest: &[Vec3]) -> PartMap {
    let bodies = moving_bodies(model);
    let name = |f: FrameId| model.frames()[f].name.as_str();
    let upper_words = bodies.iter().any(|&(f, _)| {
        let w = words(name(f));
        let has = |s: &str| w.iter().any(|x| x == s);
        (has("fore") && has("arm")) || has("forearm") || has("upleg") || (has("up") && has("leg"))
    });
    let style = Style { upper_words };
    let mut said: Vec<(FrameId, JointId, Said)> = Vec::new();
    for &(f, j) in &bodies {
        if let Some(s) = said_of(name(f), &model.joints()[j].name, style) {
            said.push((f, j, s));
        }
    }
    let mut found: Vec<(Part, FrameId)> = Vec::new();
    let joint_of = |f: FrameId| model.frames()[f].parent_joint;
    // Limb parts: several bodies may say the same (hip yaw, roll, pitch
    // links): the deepest stands for the joint's centre, except the
    // shoulder's, where the chain's first sits at the joint.
    for part in &Part::ALL {
        let cands: Vec<FrameId> = said
            .iter()
            .filter(|(_, _, s)| *s == Said::Key(*part))
            .map(|(f, _, _)| *f)
            .collect();
        if cands.is_empty() {
            continue;
        }
        let depth = |f: FrameId| model.support(joint_of(f)).len();
        let pick = match part {
            Part::Shoulder(_) | Part::Hand(_) | Part::Toe(_) => {
                cands.iter().copied().min_by_key(|&f| depth(f))
            }
            _ => cands.iter().copied().max_by_key(|&f| depth(f)),
        };
        if let Some(f) = pick {
            found.push((*part, f));
        }
    }
    // Limbs named only as `leg`/`arm` with a side: first bone, middle, last.
    for side in [Side::Left, Side::Right] {
        for leg in [true, false] {
            let mut chain: Vec<FrameId> = said
                .iter()
                .filter(|(_, _, s)| *s == Said::Limb { leg, side })
                .map(|(f, _, _)| *f)
                .collect();
            if chain.len() < 2 {
                continue;
            }
            chain.sort_by_key(|&f| model.support(joint_of(f)).len());
            let (root, end) = if leg {
                (Part::Hip(side), Part::Foot(side))
            } else {
                (Part::Shoulder(side), Part::Hand(side))
            };
            let have = |p: Part, found: &Vec<(Part, FrameId)>| found.iter().any(|(q, _)| *q == p);
            if !have(root, &found) {
                found.push((root, chain[0]));
            }
            if !have(end, &found) {
                found.push((end, chain[chain.len() - 1]));
            }
        }
    }
    let mut map = PartMap { bodies: found };
    fill_by_structure(model, rest, &bodies, &said, &mut map);
    map.bodies
        .sort_by_key(|(p, _)| Part::ALL.iter().position(|q| q == p));
    map
}

/// What the tree says where names are silent: the pelvis where the legs
/// branch, the torso where the arms do, knees and elbows halfway along
/// their limbs, a limb's first bone as its hip or shoulder.
fn fill_by_structure(
    model: &Model,
    rest: &[Vec3],
    bodies: &[(FrameId, JointId)],
    said: &[(FrameId, JointId, Said)],
    map: &mut PartMap,
) {
    let joint_of = |f: FrameId| model.frames()[f].parent_joint;
    let body_of = |j: JointId| bodies.iter().find(|(_, bj)| *bj == j).map(|(f, _)| *f);
    let set = |map: &mut PartMap, p: Part, f: FrameId| {
        if map.get(p).is_none() {
            map.bodies.push((p, f));
        }
    };
    let branch = |map: &PartMap, a: Part, b: Part| -> Option<JointId> {
        let (fa, fb) = (map.get(a)?, map.get(b)?);
        let c = common_ancestor(model, joint_of(fa), joint_of(fb));
        (c != 0).then_some(c)
    };
    let legs = [Part::Foot(Side::Left), Part::Foot(Side::Right)];
    let hips = [Part::Hip(Side::Left), Part::Hip(Side::Right)];
    let pelvis = branch(map, hips[0], hips[1])
        .or_else(|| branch(map, legs[0], legs[1]))
        .and_then(body_of);
    match (pelvis, map.get(Part::Pelvis)) {
        (Some(f), _) => {
            map.bodies.retain(|(p, _)| *p != Part::Pelvis);
            map.bodies.push((Part::Pelvis, f));
        }
        (None, None) => {
            if let Some(&(f, _)) = bodies.first() {
                map.bodies.push((Part::Pelvis, f));
            }
        }
        _ => {}
    }
    let arms = [Part::Hand(Side::Left), Part::Hand(Side::Right)];
    let shoulders = [Part::Shoulder(Side::Left), Part::Shoulder(Side::Right)];
    let torso = branch(map, shoulders[0], shoulders[1])
        .or_else(|| branch(map, arms[0], arms[1]))
        .and_then(body_of);
    if let Some(f) = torso {
        // A named chest below the branch (spine links) gives way to it.
        map.bodies.retain(|(p, _)| *p != Part::Torso);
        map.bodies.push((Part::Torso, f));
    } else if map.get(Part::Torso).is_none() {
        // The deepest trunk body said to be spine or chest.
        let t = said
            .iter()
            .filter(|(_, _, s)| *s == Said::Trunk(Part::Torso))
            .max_by_key(|(_, j, _)| model.support(*j).len());
        if let Some((f, _, _)) = t {
            map.bodies.push((Part::Torso, *f));
        }
    }
    for trunk in [Part::Neck, Part::Head] {
        if map.get(trunk).is_none() {
            let t = said
                .iter()
                .filter(|(_, _, s)| *s == Said::Trunk(trunk))
                .min_by_key(|(_, j, _)| model.support(*j).len());
            if let Some((f, _, _)) = t {
                map.bodies.push((trunk, *f));
            }
        }
    }
    // Limbs: the path from the branch to the end.
    for side in [Side::Left, Side::Right] {
        for (branch_part, root, mid, end) in [
            (
                Part::Pelvis,
                Part::Hip(side),
                Part::Knee(side),
                Part::Foot(side),
            ),
            (
                Part::Torso,
                Part::Shoulder(side),
                Part::Elbow(side),
                Part::Hand(side),
            ),
        ] {
            let (Some(top), Some(tip)) = (map.get(branch_part), map.get(end)) else {
                continue;
            };
            let (top, tip) = (joint_of(top), joint_of(tip));
            if !is_ancestor(model, top, tip) || top == tip {
                continue;
            }
            let path: Vec<JointId> = model
                .support(tip)
                .iter()
                .copied()
                .skip_while(|&j| j != top)
                .skip(1)
                .collect();
            if path.len() < 2 {
                continue;
            }
            if map.get(root).is_none() {
                if let Some(f) = body_of(path[0]) {
                    set(map, root, f);
                }
            }
            if map.get(mid).is_none() {
                let Some(r) = map.get(root).map(joint_of) else {
                    continue;
                };
                let a = rest[r];
                let b = rest[tip];
                let half = (a + b) * 0.5;
                let inner = path
                    .iter()
                    .copied()
                    .filter(|&j| j != r && j != tip && is_ancestor(model, r, j));
                let best = inner.min_by(|&x, &y| {
                    let dx: Real = (rest[x] - half).norm();
                    let dy: Real = (rest[y] - half).norm();
                    dx.total_cmp(&dy)
                });
                if let Some(f) = best.and_then(body_of) {
                    set(map, mid, f);
                }
            }
        }
    }
}
