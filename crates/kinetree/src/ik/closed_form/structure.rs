//! Which closed-form family a chain belongs to, decided from its axes in the
//! zero configuration: axes that meet in a point, axes that are parallel,
//! each within a tolerance in metres and radians. The answer is either the
//! family with the chain prepared for its solver (points slid along their
//! axes to the meeting points, parallel axes turned one way), or the reason
//! no family applies.

use super::axes::{Axes, MAX_JOINTS};
use crate::math::{Mat3, Real, Vec3};

/// How close axes must come to count as meeting (m) or parallel (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StructureTolerance {
    /// Largest distance (m) from the meeting point to each axis.
    pub length: Real,
    /// Largest angle (rad) between axes taken as parallel.
    pub angle: Real,
}

impl Default for StructureTolerance {
    /// 1e-6 m and 1e-6 rad: far above the rounding of a URDF's decimals,
    /// far below any offset a designer means.
    fn default() -> Self {
        StructureTolerance {
            length: 1e-6,
            angle: 1e-6,
        }
    }
}

/// How a spherical wrist's (or shoulder's) centre is placed by the other
/// three joints. "Near" is the pair of those axes next to the wrist (axes 2
/// and 3 of a wrist on 4–6), "far" the pair away from it (axes 1 and 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Positioning {
    /// The two positioning axes next to the wrist are parallel (PUMA, KUKA,
    /// ABB, Fanuc): a projection fixes the outer one, a distance the middle.
    NearPairParallel,
    /// The two positioning axes away from the wrist meet (an offset-free
    /// shoulder): a distance fixes the joint next to the wrist, then two rotations.
    FarPairMeet,
    /// The two positioning axes next to the wrist meet.
    NearPairMeet,
    /// The two positioning axes away from the wrist are parallel.
    FarPairParallel,
}

/// A closed-form family.
#[derive(Clone, Debug, PartialEq)]
pub enum Family {
    /// Axes 4, 5 and 6 meet in one point; `Positioning` places that point.
    SphericalWrist(Positioning),
    /// Axes 1, 2 and 3 meet in one point (solved as the reversed chain).
    SphericalShoulder(Positioning),
    /// Axes 2, 3 and 4 are parallel and axes 5 and 6 meet (Universal
    /// Robots); `reversed`: axes 3, 4, 5 parallel and axes 1, 2 meet.
    ThreeParallel {
        /// The mirrored arrangement.
        reversed: bool,
    },
    /// Two or three parallel axes: a planar arm.
    Planar {
        /// 2 or 3.
        joints: usize,
    },
    /// Seven joints: holding `joint` (0-based in the chain) at any angle
    /// leaves the 6-joint family `rest`.
    OneFreeJoint {
        /// The joint held (index in the chain).
        joint: usize,
        /// The family of the other six.
        rest: Box<Family>,
    },
}

impl Family {
    /// The family as reports name it.
    pub fn name(&self) -> &'static str {
        match self {
            Family::SphericalWrist(_) => "spherical_wrist",
            Family::SphericalShoulder(_) => "spherical_shoulder",
            Family::ThreeParallel { .. } => "three_parallel",
            Family::Planar { .. } => "planar",
            Family::OneFreeJoint { .. } => "one_free_joint",
        }
    }

    /// The most distinct solutions (mod 2π) a pose has, generically.
    pub fn max_solutions(&self) -> usize {
        match self {
            Family::Planar { .. } => 2,
            _ => 8,
        }
    }

    /// A sentence for `info --chain`.
    pub fn describe(&self) -> String {
        let positioning = |p: &Positioning, wrist_first: bool| {
            // Joint numbers of the inner and outer positioning pairs.
            let (far, near) = if wrist_first {
                ("6 and 5", "5 and 4")
            } else {
                ("1 and 2", "2 and 3")
            };
            match p {
                Positioning::NearPairParallel => format!("axes {near} parallel"),
                Positioning::FarPairMeet => format!("axes {far} meet"),
                Positioning::NearPairMeet => format!("axes {near} meet"),
                Positioning::FarPairParallel => format!("axes {far} parallel"),
            }
        };
        match self {
            Family::SphericalWrist(p) => format!(
                "spherical wrist (axes 4, 5, 6 meet in one point), its centre placed with {}: up to 8 solutions",
                positioning(p, false)
            ),
            Family::SphericalShoulder(p) => format!(
                "spherical shoulder (axes 1, 2, 3 meet in one point), solved from the tip with {}: up to 8 solutions",
                positioning(p, true)
            ),
            Family::ThreeParallel { reversed: false } => "three parallel axes (2, 3, 4) with axes 5 and 6 meeting (UR type): up to 8 solutions".into(),
            Family::ThreeParallel { reversed: true } => "three parallel axes (3, 4, 5) with axes 1 and 2 meeting (UR type, mirrored): up to 8 solutions".into(),
            Family::Planar { joints } => format!("planar {joints}R chain (all axes parallel): up to 2 solutions, for poses in its plane"),
            Family::OneFreeJoint { joint, rest } => format!(
                "7 joints: with joint {} held at any angle, the other six are a {}",
                joint + 1,
                rest.describe()
            ),
        }
    }
}

/// A chain ready for its family's solver: meeting axes share one point,
/// parallel axes of a group point one way (`sign` says which were turned),
/// and a reversed family holds the reversed chain.
#[derive(Clone, Copy, Debug)]
pub(super) struct Prepared {
    /// The axes as the solver reads them.
    pub axes: Axes,
    /// +1 or −1 per joint: the solver's angle times this is the chain's.
    pub sign: [Real; MAX_JOINTS],
    /// Whether `axes` is the reversed chain (angles reversed and negated).
    pub reversed: bool,
    /// What the solver does.
    pub kind: SolverKind,
}

/// Which solver runs on a [`Prepared`] chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum SolverKind {
    /// Wrist centre from the last three axes, then its placing.
    Wrist(Positioning),
    /// Three parallel axes, the last two meeting.
    Parallel,
    /// A planar 2R or 3R arm.
    Planar,
}

/// How far two consecutive axes are from meeting (m; infinite when
/// parallel) and from parallel (rad).
fn pair(a: &Axes, i: usize, j: usize) -> (Real, Real) {
    let angle = parallel_angle(a.h[i], a.h[j]);
    let n = a.h[i].cross(a.h[j]);
    let miss = match n.normalized() {
        Some(n) if angle > 0.0 => (a.p[j] - a.p[i]).dot(n).abs(),
        _ => Real::INFINITY,
    };
    (miss, angle)
}

/// The angle between two axes' lines (0 for parallel or antiparallel).
fn parallel_angle(a: Vec3, b: Vec3) -> Real {
    a.cross(b).norm().atan2(a.dot(b).abs())
}

/// The point nearest to lines `idx` of `a` (least squares) and its largest
/// distance to them; infinite when the lines are (nearly) all parallel.
fn meeting_point(a: &Axes, idx: &[usize]) -> (Vec3, Real) {
    // Σ (I − h hᵀ) x = Σ (I − h hᵀ) p over the lines.
    let mut m = Mat3([[0.0; 3]; 3]);
    let mut rhs = Vec3::ZERO;
    for &i in idx {
        let (h, p) = (a.h[i], a.p[i]);
        let off_axis = Mat3::IDENTITY.0;
        let mut proj = Mat3(off_axis);
        for r in 0..3 {
            for c in 0..3 {
                proj.0[r][c] -= h[r] * h[c];
                m.0[r][c] += proj.0[r][c];
            }
        }
        rhs += proj.mul_vec(p);
    }
    let det = m.col(0).dot(m.col(1).cross(m.col(2)));
    if det.is_nan() || det.abs() <= 1e-12 {
        return (Vec3::ZERO, Real::INFINITY);
    }
    let inv = Mat3::from_cols(
        m.col(1).cross(m.col(2)),
        m.col(2).cross(m.col(0)),
        m.col(0).cross(m.col(1)),
    )
    .transpose()
    .scale(1.0 / det);
    let x = inv.mul_vec(rhs);
    let miss = idx
        .iter()
        .map(|&i| {
            let d = x - a.p[i];
            (d - a.h[i] * a.h[i].dot(d)).norm()
        })
        .fold(0.0, Real::max);
    (x, miss)
}

/// The largest pairwise angle among axes `idx`.
fn group_angle(a: &Axes, idx: &[usize]) -> Real {
    let mut worst: Real = 0.0;
    for (k, &i) in idx.iter().enumerate() {
        for &j in &idx[k + 1..] {
            worst = worst.max(parallel_angle(a.h[i], a.h[j]));
        }
    }
    worst
}

/// Slides point `i` of `a` to `x` (which lies on its axis within tolerance)
/// and turns axes `group` to point along the first one.
fn align_group(a: &mut Axes, sign: &mut [Real; MAX_JOINTS], group: &[usize]) {
    let first = a.h[group[0]];
    for &i in &group[1..] {
        if a.h[i].dot(first) < 0.0 {
            a.h[i] = -a.h[i];
            sign[i] = -sign[i];
        }
        // Exactly parallel within the tolerance: take the first's direction.
        a.h[i] = first;
    }
}

/// The family of a 2-, 3- or 6-joint chain and the chain prepared for it,
/// or why none applies.
pub(super) fn classify(a: &Axes, tol: &StructureTolerance) -> Result<(Family, Prepared), String> {
    match a.n {
        2 | 3 => planar(a, tol),
        6 => six(a, tol),
        n => Err(format!(
            "{n} joints move the tip: closed form covers 6 joints, 7 with one held, and planar 2–3"
        )),
    }
}

fn planar(a: &Axes, tol: &StructureTolerance) -> Result<(Family, Prepared), String> {
    let idx: Vec<usize> = (0..a.n).collect();
    let angle = group_angle(a, &idx);
    if angle > tol.angle {
        return Err(format!(
            "{} joints whose axes are not all parallel ({:.3}° apart): not a planar arm, and too few joints for a pose",
            a.n,
            angle.to_degrees()
        ));
    }
    let mut prepared = Prepared {
        axes: *a,
        sign: [1.0; MAX_JOINTS],
        reversed: false,
        kind: SolverKind::Planar,
    };
    align_group(&mut prepared.axes, &mut prepared.sign, &idx);
    Ok((Family::Planar { joints: a.n }, prepared))
}

fn six(a: &Axes, tol: &StructureTolerance) -> Result<(Family, Prepared), String> {
    let reversed = a.reversed();
    let mut notes = Vec::new();
    for (chain, is_reversed) in [(a, false), (&reversed, true)] {
        match wrist(chain, tol) {
            Ok(Some((positioning, prepared))) => {
                let family = if is_reversed {
                    Family::SphericalShoulder(positioning)
                } else {
                    Family::SphericalWrist(positioning)
                };
                return Ok((
                    family,
                    Prepared {
                        reversed: is_reversed,
                        ..prepared
                    },
                ));
            }
            Ok(None) => {}
            Err(why) => notes.push(why),
        }
        if let Some(prepared) = parallel(chain, tol) {
            return Ok((
                Family::ThreeParallel {
                    reversed: is_reversed,
                },
                Prepared {
                    reversed: is_reversed,
                    ..prepared
                },
            ));
        }
    }
    // No family: say how near each came.
    let mut nearest_meet = (Real::INFINITY, 0);
    let mut nearest_parallel = (Real::INFINITY, 0);
    for i in 0..4 {
        let (_, miss) = meeting_point(a, &[i, i + 1, i + 2]);
        if miss < nearest_meet.0 {
            nearest_meet = (miss, i);
        }
        let angle = group_angle(a, &[i, i + 1, i + 2]);
        if angle < nearest_parallel.0 {
            nearest_parallel = (angle, i);
        }
    }
    let triple = |i: usize| format!("{}, {}, {}", i + 1, i + 2, i + 3);
    let mut why = format!(
        "no three consecutive axes meet within {} m (nearest: axes {} miss by {:.4} m) and none are parallel within {} rad (nearest: axes {} at {:.1}°)",
        tol.length,
        triple(nearest_meet.1),
        nearest_meet.0,
        tol.angle,
        triple(nearest_parallel.1),
        nearest_parallel.0.to_degrees()
    );
    for n in notes {
        why.push_str("; ");
        why.push_str(&n);
    }
    Err(why)
}

/// A spherical wrist on axes 4–6 of `a`: `Ok(None)` when they do not meet,
/// an error when they meet but nothing places their centre in closed form.
fn wrist(a: &Axes, tol: &StructureTolerance) -> Result<Option<(Positioning, Prepared)>, String> {
    let (w, miss) = meeting_point(a, &[3, 4, 5]);
    if miss > tol.length {
        return Ok(None);
    }
    let par = |i: usize, j: usize| pair(a, i, j).1 <= tol.angle;
    let meets = |i: usize, j: usize| pair(a, i, j).0 <= tol.length;
    if par(3, 4) || par(4, 5) {
        return Err("axes of a spherical wrist are parallel: the wrist cannot orient".into());
    }
    let mut prepared = Prepared {
        axes: *a,
        sign: [1.0; MAX_JOINTS],
        reversed: false,
        kind: SolverKind::Wrist(Positioning::NearPairParallel),
    };
    for i in 3..6 {
        prepared.axes.p[i] = w;
    }
    let positioning = if par(1, 2) && !par(0, 1) {
        align_group(&mut prepared.axes, &mut prepared.sign, &[1, 2]);
        Positioning::NearPairParallel
    } else if meets(0, 1) {
        let (s, _) = meeting_point(a, &[0, 1]);
        prepared.axes.p[0] = s;
        prepared.axes.p[1] = s;
        Positioning::FarPairMeet
    } else if meets(1, 2) {
        let (e, _) = meeting_point(a, &[1, 2]);
        prepared.axes.p[1] = e;
        prepared.axes.p[2] = e;
        Positioning::NearPairMeet
    } else if par(0, 1) && !par(1, 2) {
        align_group(&mut prepared.axes, &mut prepared.sign, &[0, 1]);
        Positioning::FarPairParallel
    } else {
        return Err(
            "three axes meet in a wrist, but no pair of the other three meets or is parallel (the general case needs a quartic, not done here)"
                .into(),
        );
    };
    prepared.kind = SolverKind::Wrist(positioning);
    Ok(Some((positioning, prepared)))
}

/// Axes 2–4 parallel and axes 5, 6 meeting, with nothing degenerate.
fn parallel(a: &Axes, tol: &StructureTolerance) -> Option<Prepared> {
    if group_angle(a, &[1, 2, 3]) > tol.angle {
        return None;
    }
    let (miss, angle56) = pair(a, 4, 5);
    if miss > tol.length
        || angle56 <= tol.angle
        || pair(a, 0, 1).1 <= tol.angle
        || pair(a, 3, 4).1 <= tol.angle
    {
        return None;
    }
    let (w, _) = meeting_point(a, &[4, 5]);
    let mut prepared = Prepared {
        axes: *a,
        sign: [1.0; MAX_JOINTS],
        reversed: false,
        kind: SolverKind::Parallel,
    };
    prepared.axes.p[4] = w;
    prepared.axes.p[5] = w;
    align_group(&mut prepared.axes, &mut prepared.sign, &[1, 2, 3]);
    Some(prepared)
}

/// The meeting and parallel relations that hold between consecutive axes.
pub(super) fn relations(a: &Axes, tol: &StructureTolerance) -> Vec<Relation> {
    let mut out = Vec::new();
    for i in 0..a.n.saturating_sub(1) {
        let (miss, angle) = pair(a, i, i + 1);
        if angle <= tol.angle {
            out.push(Relation {
                joints: vec![i, i + 1],
                kind: RelationKind::Parallel,
                miss: angle,
            });
        } else if miss <= tol.length {
            out.push(Relation {
                joints: vec![i, i + 1],
                kind: RelationKind::Meet,
                miss,
            });
        }
    }
    for i in 0..a.n.saturating_sub(2) {
        let idx = [i, i + 1, i + 2];
        let (_, miss) = meeting_point(a, &idx);
        let angle = group_angle(a, &idx);
        if angle <= tol.angle {
            out.push(Relation {
                joints: idx.to_vec(),
                kind: RelationKind::Parallel,
                miss: angle,
            });
        } else if miss <= tol.length {
            out.push(Relation {
                joints: idx.to_vec(),
                kind: RelationKind::Meet,
                miss,
            });
        }
    }
    out
}

/// Consecutive axes that meet in a point or are parallel.
#[derive(Clone, Debug, PartialEq)]
pub struct Relation {
    /// The joints (indices in the chain).
    pub joints: Vec<usize>,
    /// Meeting or parallel.
    pub kind: RelationKind,
    /// How far from exact: metres for a meeting, radians for parallel.
    pub miss: Real,
}

/// What a [`Relation`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelationKind {
    /// The axes pass through one point.
    Meet,
    /// The axes are parallel (or antiparallel).
    Parallel,
}
