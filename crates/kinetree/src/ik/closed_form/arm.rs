//! Every solution of a 6-axis arm's pose in closed form (and of a 7-axis
//! arm's, one joint held): the chain's family is found once from its axes;
//! each solve writes the family's branches, checks each by FK (polishing it
//! by Newton steps where rounding or a near-miss geometry left an error),
//! drops duplicates, keeps each within the joint limits (a joint whose range
//! exceeds a turn takes the copy ±2π nearest the seed, or every copy), and
//! sorts by distance to the seed.

use super::axes::{chain_axes, chain_joints, Axes, MAX_JOINTS};
use super::branches::{Branches, Singularities};
use super::check::Checker;
use super::structure::{
    classify, relations, Family, Prepared, Relation, SolverKind, StructureTolerance,
};
use super::subproblems::Turn;
use super::{planar, spherical_wrist, three_parallel};
use crate::math::tolerance::ROUNDING_SLACK;
use crate::math::{Real, Vec3};
use crate::model::{FrameId, JointId, Model};
use crate::spatial::Pose;
use std::f64::consts::{PI, TAU};

/// Two solutions whose angles all agree within this (rad, mod 2π) are one.
const DUPLICATE: Real = 1e-7;

/// A branch whose FK errors exceed this (m, rad) is polished...
const POLISH_ABOVE: Real = 1e-12;

/// ...when they are below this: what a structure tolerance of 1e-6 or a
/// near-singular subproblem can leave.
const POLISH_WITHIN: Real = 1e-4;

/// The angles at which a free joint is tried when deciding that holding it
/// leaves a closed-form family (any angle must).
const FREE_PROBES: [Real; 3] = [0.0, 1.1, -2.3];

/// A nearest-solution search of a free joint that finds nothing on its grid
/// tries again on a grid this many times finer.
const REFINE: usize = 4;

/// Which joint of a 7-axis chain is tried as the free one first: the last
/// (panda's flange joint), then the first, then the others.
const FREE_ORDER: [usize; 7] = [6, 0, 2, 4, 1, 3, 5];

/// Why a chain has no closed form here.
#[derive(Clone, Debug, PartialEq)]
pub struct NotClosedForm(pub String);

impl std::fmt::Display for NotClosedForm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "not closed-form: {}", self.0)
    }
}

impl std::error::Error for NotClosedForm {}

/// How to solve.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmOptions {
    /// A solution counts when FK puts the tip within this of the target
    /// (m and rad). Default 1e-9.
    pub tolerance: Real,
    /// List every copy ±2π of joints whose range exceeds a turn, not just
    /// the one nearest the seed (joints without limits keep that one).
    /// Default false.
    pub all_turns: bool,
    /// A 7-axis arm: how many values of the free joint a full sweep tries,
    /// spread over its range. Default 32.
    pub free_samples: usize,
    /// A 7-axis arm: solve at this value of the free joint only.
    pub free_value: Option<Real>,
}

impl Default for ArmOptions {
    fn default() -> Self {
        ArmOptions {
            tolerance: 1e-9,
            all_turns: false,
            free_samples: 32,
            free_value: None,
        }
    }
}

/// One solution: the chain's joint angles (chain order) and its FK errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmSolution {
    angles: [Real; MAX_JOINTS],
    n: usize,
    /// Distance from the target (m).
    pub position_error: Real,
    /// Rotation angle from the target (rad).
    pub rotation_error: Real,
}

impl ArmSolution {
    /// The chain's joint angles, base to tip (rad).
    pub fn angles(&self) -> &[Real] {
        &self.angles[..self.n]
    }
}

/// The answer of [`ArmChain::solve`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ArmSolutions {
    /// Every distinct solution within limits, nearest the seed first.
    pub solutions: Vec<ArmSolution>,
    /// Singularities met on the way.
    pub singular: Singularities,
    /// Solutions of the pose dropped because a joint's limits exclude them.
    pub outside_limits: usize,
    /// Whether any branch reached the pose (within limits or not).
    pub reachable: bool,
    /// Where nothing reached: the branch that came closest.
    pub closest: Option<ArmSolution>,
}

impl ArmSolutions {
    fn clear(&mut self) {
        self.solutions.clear();
        self.singular = Singularities::default();
        self.outside_limits = 0;
        self.reachable = false;
        self.closest = None;
    }
}

/// A chain with a closed form, analysed once, solved many times.
#[derive(Clone, Debug)]
pub struct ArmChain {
    joints: Vec<JointId>,
    q_index: Vec<usize>,
    lower: [Real; MAX_JOINTS],
    upper: [Real; MAX_JOINTS],
    /// The limits widened by the rounding slack an exact answer can miss by.
    lower_slack: [Real; MAX_JOINTS],
    upper_slack: [Real; MAX_JOINTS],
    axes: Axes,
    checker: Checker,
    family: Family,
    /// The prepared chain (none for a 7-axis arm, prepared per free value).
    prepared: Option<Prepared>,
    tolerance: StructureTolerance,
}

/// What `info --chain` reports: the chain's joints, axes, relations and family.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainReport {
    /// The moving joints, base to tip.
    pub joints: Vec<JointId>,
    /// Each joint's axis direction and a point on it, in the base frame at
    /// zero angles.
    pub axes: Vec<(Vec3, Vec3)>,
    /// Consecutive axes that meet or are parallel.
    pub relations: Vec<Relation>,
    /// The family, or why none applies.
    pub family: Result<Family, String>,
    /// The tolerance the decision used.
    pub tolerance: StructureTolerance,
}

/// The structure of the chain `base → tip` (`base` none: the world). A
/// chain that closed form cannot take (a prismatic joint, ten joints) is
/// reported with the reason as its family; the axes are then left empty.
///
/// # Errors
/// The frames do not form a chain (the tip is not below the base, or a
/// frame is not in the model).
pub fn analyse_chain(
    model: &Model,
    base: Option<FrameId>,
    tip: FrameId,
    tolerance: &StructureTolerance,
) -> Result<ChainReport, String> {
    let joints = chain_joints(model, base, tip)?;
    let axes = match chain_axes(model, base, tip, &joints) {
        Ok(axes) => axes,
        Err(why) => {
            return Ok(ChainReport {
                joints,
                axes: Vec::new(),
                relations: Vec::new(),
                family: Err(why),
                tolerance: *tolerance,
            })
        }
    };
    Ok(ChainReport {
        axes: (0..axes.n).map(|i| (axes.h[i], axes.p[i])).collect(),
        relations: relations(&axes, tolerance),
        family: family_of(&axes, tolerance).map(|(f, _)| f),
        joints,
        tolerance: *tolerance,
    })
}

/// The family of a chain of 2, 3, 6 or 7 axes, and its prepared chain (none for 7).
fn family_of(axes: &Axes, tol: &StructureTolerance) -> Result<(Family, Option<Prepared>), String> {
    if axes.n != 7 {
        return classify(axes, tol).map(|(f, p)| (f, Some(p)));
    }
    let mut first_reason = None;
    for &j in &FREE_ORDER {
        let mut name = None;
        let mut ok = true;
        for &t in &FREE_PROBES {
            match classify(&axes.holding(j, t), tol) {
                Ok((f, _)) if name.as_ref().is_none_or(|n: &Family| n.name() == f.name()) => {
                    name = Some(f)
                }
                Ok(_) => ok = false,
                Err(why) => {
                    first_reason.get_or_insert((j, why));
                    ok = false;
                }
            }
        }
        if let (true, Some(rest)) = (ok, name) {
            return Ok((
                Family::OneFreeJoint {
                    joint: j,
                    rest: Box::new(rest),
                },
                None,
            ));
        }
    }
    let (j, why) = first_reason.unwrap_or((6, "no family".into()));
    Err(format!(
        "7 joints, and holding any one of them leaves no closed-form six (holding joint {}: {why})",
        j + 1
    ))
}

impl ArmChain {
    /// The chain `base → tip` (`base` none: the world), with the default
    /// structure tolerance.
    ///
    /// # Errors
    /// The chain is not one of the closed-form families; the message says why.
    pub fn new(
        model: &Model,
        base: Option<FrameId>,
        tip: FrameId,
    ) -> Result<ArmChain, NotClosedForm> {
        Self::with_tolerance(model, base, tip, &StructureTolerance::default())
    }

    /// [`ArmChain::new`] deciding the structure within `tolerance`.
    ///
    /// # Errors
    /// See [`ArmChain::new`].
    pub fn with_tolerance(
        model: &Model,
        base: Option<FrameId>,
        tip: FrameId,
        tolerance: &StructureTolerance,
    ) -> Result<ArmChain, NotClosedForm> {
        let joints = chain_joints(model, base, tip).map_err(NotClosedForm)?;
        let axes = chain_axes(model, base, tip, &joints).map_err(NotClosedForm)?;
        let (family, prepared) = family_of(&axes, tolerance).map_err(NotClosedForm)?;
        let mut lower = [Real::NEG_INFINITY; MAX_JOINTS];
        let mut upper = [Real::INFINITY; MAX_JOINTS];
        let q_index: Vec<usize> = joints.iter().map(|&j| model.joints()[j].idx_q).collect();
        for (i, &qi) in q_index.iter().enumerate() {
            lower[i] = model.lower()[qi];
            upper[i] = model.upper()[qi];
        }
        let (mut lower_slack, mut upper_slack) = (lower, upper);
        for i in 0..MAX_JOINTS {
            let slack = ROUNDING_SLACK * (1.0 + lower[i].abs().max(upper[i].abs()).min(1e6));
            lower_slack[i] -= slack;
            upper_slack[i] += slack;
        }
        Ok(ArmChain {
            joints,
            q_index,
            lower,
            upper,
            lower_slack,
            upper_slack,
            checker: Checker::new(&axes),
            axes,
            family,
            prepared,
            tolerance: *tolerance,
        })
    }

    /// The family found.
    pub fn family(&self) -> &Family {
        &self.family
    }

    /// The chain's joints, base to tip.
    pub fn joints(&self) -> &[JointId] {
        &self.joints
    }

    /// Writes a solution's angles into a model configuration `q` (the other
    /// entries untouched).
    pub fn set_q(&self, solution: &ArmSolution, q: &mut [Real]) {
        for (&qi, &a) in self.q_index.iter().zip(solution.angles()) {
            q[qi] = a;
        }
    }

    /// The chain's angles in `q`.
    fn chain_seed(&self, seed: Option<&[Real]>) -> [Real; MAX_JOINTS] {
        let mut out = [0.0; MAX_JOINTS];
        if let Some(q) = seed {
            for (i, &qi) in self.q_index.iter().enumerate() {
                out[i] = q.get(qi).copied().filter(|x| x.is_finite()).unwrap_or(0.0);
            }
        }
        out
    }

    /// Every solution of `target` (`base_from_tip`) within limits into
    /// `out`, nearest `seed` (a model configuration) first when given. A
    /// 7-axis arm sweeps its free joint (`options.free_samples` values over
    /// its range) unless `options.free_value` fixes it.
    pub fn solve(
        &self,
        target: &Pose,
        seed: Option<&[Real]>,
        options: &ArmOptions,
        out: &mut ArmSolutions,
    ) {
        self.solve_unsorted(target, seed, options, out);
        if let Some(q) = seed {
            let chain_seed = self.chain_seed(Some(q));
            let d = |s: &ArmSolution| distance(s.angles(), &chain_seed[..self.axes.n]);
            out.solutions.sort_by(|a, b| d(a).total_cmp(&d(b)));
        }
    }

    /// [`ArmChain::solve`] without the final sort.
    fn solve_unsorted(
        &self,
        target: &Pose,
        seed: Option<&[Real]>,
        options: &ArmOptions,
        out: &mut ArmSolutions,
    ) {
        out.clear();
        if !target.is_finite() {
            return;
        }
        let chain_seed = self.chain_seed(seed);
        match (&self.prepared, &self.family) {
            (Some(prepared), _) => {
                let mut b = branches(prepared, self.axes.n, target, &chain_seed);
                self.collect(&mut b, target, seed.map(|_| &chain_seed), options, out);
            }
            (None, Family::OneFreeJoint { joint, .. }) => {
                let values: Vec<Real> = match options.free_value {
                    Some(v) => vec![v],
                    None => self
                        .free_values(*joint, options.free_samples.max(1))
                        .collect(),
                };
                for t in values {
                    self.solve_held(*joint, t, target, &chain_seed, seed.is_some(), options, out);
                }
            }
            _ => {}
        }
    }

    /// The solution nearest `seed` (a model configuration), or none within
    /// limits. A 7-axis arm starts at the seed's value of its free joint and
    /// steps outward over its range until some value has a solution.
    pub fn solve_nearest(
        &self,
        target: &Pose,
        seed: &[Real],
        options: &ArmOptions,
        out: &mut ArmSolutions,
    ) -> Option<ArmSolution> {
        if let (None, Family::OneFreeJoint { joint, .. }) = (&self.prepared, &self.family) {
            out.clear();
            let chain_seed = self.chain_seed(Some(seed));
            let j = *joint;
            let (lo, hi) = self.free_range(j);
            let start = chain_seed[j].clamp(lo, hi);
            // The seed's value, then one step either side, two steps, …;
            // where a whole pass finds nothing (the self-motion within
            // limits can be narrower than a step), again with steps
            // REFINE times finer, between the values already tried.
            let mut samples = options.free_samples.max(1);
            let mut stride = 1;
            'passes: for _ in 0..2 {
                let step = (hi - lo) / samples as Real;
                for k in 0..=2 * samples {
                    let m = k.div_ceil(2);
                    if stride > 1 && m % stride == 0 {
                        continue;
                    }
                    let offset = m as Real * step;
                    let t = if k % 2 == 1 {
                        start + offset
                    } else {
                        start - offset
                    };
                    if t < lo || t > hi {
                        continue;
                    }
                    self.solve_held(j, t, target, &chain_seed, true, options, out);
                    if !out.solutions.is_empty() {
                        break 'passes;
                    }
                }
                samples *= REFINE;
                stride = REFINE;
            }
            let d = |s: &ArmSolution| distance(s.angles(), &chain_seed[..self.axes.n]);
            return out
                .solutions
                .iter()
                .copied()
                .min_by(|a, b| d(a).total_cmp(&d(b)));
        }
        self.solve_unsorted(target, Some(seed), options, out);
        let chain_seed = self.chain_seed(Some(seed));
        let d = |s: &ArmSolution| distance(s.angles(), &chain_seed[..self.axes.n]);
        out.solutions
            .iter()
            .copied()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
    }

    /// The free joint's range for a sweep: its limits, or one turn.
    fn free_range(&self, j: usize) -> (Real, Real) {
        let (lo, hi) = (self.lower[j], self.upper[j]);
        if lo.is_finite() && hi.is_finite() && hi >= lo {
            (lo, hi)
        } else {
            (-PI, PI)
        }
    }

    /// `samples` values spread over the free joint's range (cell centres).
    fn free_values(&self, j: usize, samples: usize) -> impl Iterator<Item = Real> {
        let (lo, hi) = self.free_range(j);
        (0..samples).map(move |k| lo + (hi - lo) * (k as Real + 0.5) / samples as Real)
    }

    /// The branches with free joint `j` held at `t`, collected into `out`
    /// (appended; the structure may fail at a singular value of `t`).
    #[allow(clippy::too_many_arguments)]
    fn solve_held(
        &self,
        j: usize,
        t: Real,
        target: &Pose,
        chain_seed: &[Real; MAX_JOINTS],
        seeded: bool,
        options: &ArmOptions,
        out: &mut ArmSolutions,
    ) {
        let held = self.axes.holding(j, t);
        let Ok((_, prepared)) = classify(&held, &self.tolerance) else {
            return;
        };
        let mut seed6 = [0.0; MAX_JOINTS];
        for i in 0..6 {
            seed6[i] = chain_seed[if i < j { i } else { i + 1 }];
        }
        let six = branches(&prepared, 6, target, &seed6);
        let mut b = Branches::new();
        b.singular = six.singular;
        let held_turn = Turn::of(t);
        for k in 0..six.count {
            let mut turns = [Turn::ZERO; MAX_JOINTS];
            for (i, turn) in turns.iter_mut().enumerate() {
                *turn = match i.cmp(&j) {
                    std::cmp::Ordering::Less => six.turns[k][i],
                    std::cmp::Ordering::Equal => held_turn,
                    std::cmp::Ordering::Greater => six.turns[k][i - 1],
                };
            }
            b.push(turns);
        }
        self.collect(&mut b, target, seeded.then_some(chain_seed), options, out);
    }

    /// Checks the branches by FK, drops duplicates, keeps them within limits.
    fn collect(
        &self,
        b: &mut Branches,
        target: &Pose,
        seed: Option<&[Real; MAX_JOINTS]>,
        options: &ArmOptions,
        out: &mut ArmSolutions,
    ) {
        let n = self.axes.n;
        out.singular.union(&b.singular);
        let mut kept: [[Real; MAX_JOINTS]; super::branches::MAX_BRANCHES] =
            [[0.0; MAX_JOINTS]; super::branches::MAX_BRANCHES];
        let mut nkept = 0;
        let errors = self.checker.angles_and_errors(target, b);
        for k in 0..b.count {
            let mut theta = b.theta[k];
            let (mut ep, mut er) = errors[k];
            // A branch that nearly reaches is polished; one that misses by
            // more is another pose's answer (out of reach), not polished
            // into some neighbouring solution.
            if (ep > POLISH_ABOVE || er > POLISH_ABOVE) && ep.max(er) <= POLISH_WITHIN {
                (ep, er) = self.axes.polish(target, &mut theta[..n]);
            }
            let candidate = ArmSolution {
                angles: theta,
                n,
                position_error: ep,
                rotation_error: er,
            };
            if !(ep <= options.tolerance && er <= options.tolerance) {
                let closer = out
                    .closest
                    .is_none_or(|c| ep + er < c.position_error + c.rotation_error);
                // (A pose so far away that its numbers overflow has no closest.)
                let finite = (ep + er).is_finite() && theta[..n].iter().all(|a| a.is_finite());
                if !out.reachable && closer && finite {
                    out.closest = Some(candidate);
                }
                continue;
            }
            out.reachable = true;
            out.closest = None;
            for a in theta[..n].iter_mut() {
                *a = wrap(*a);
            }
            if kept[..nkept]
                .iter()
                .any(|k| same_angles(&k[..n], &theta[..n]))
            {
                continue;
            }
            kept[nkept] = theta;
            nkept += 1;
            if !self.place_within_limits(&theta, seed, ep, er, options.all_turns, out) {
                out.outside_limits += 1;
            }
        }
    }

    /// Pushes the copies of `theta` (wrapped) that lie within limits: the
    /// one nearest the seed per joint (or the principal one), or all of
    /// them. False when some joint has no copy within its limits.
    fn place_within_limits(
        &self,
        theta: &[Real; MAX_JOINTS],
        seed: Option<&[Real; MAX_JOINTS]>,
        ep: Real,
        er: Real,
        all_turns: bool,
        out: &mut ArmSolutions,
    ) -> bool {
        let n = self.axes.n;
        if !all_turns {
            // Per joint, the copy nearest the seed (or zero), moved a turn
            // back within the limits where it lies past one.
            let mut angles = [0.0; MAX_JOINTS];
            for i in 0..n {
                let aim = seed.map_or(0.0, |s| s[i]);
                let mut v = theta[i] + TAU * whole_turns(aim - theta[i]);
                let (lo, hi) = (self.lower_slack[i], self.upper_slack[i]);
                if v > hi {
                    v -= TAU;
                } else if v < lo {
                    v += TAU;
                }
                if !(v >= lo && v <= hi) {
                    return false;
                }
                angles[i] = v.clamp(self.lower[i], self.upper[i]);
            }
            out.solutions.push(ArmSolution {
                angles,
                n,
                position_error: ep,
                rotation_error: er,
            });
            return true;
        }
        // Per joint: its copies within limits (at most three turns apart);
        // a joint without finite limits (continuous) has every copy, so it
        // keeps the one nearest the seed (or its principal value).
        let mut copies = [[0.0; 3]; MAX_JOINTS];
        let mut counts = [0usize; MAX_JOINTS];
        for i in 0..n {
            if !(self.lower[i].is_finite() && self.upper[i].is_finite()) {
                let aim = seed.map_or(0.0, |s| s[i]);
                copies[i][0] = theta[i] + TAU * whole_turns(aim - theta[i]);
                counts[i] = 1;
                continue;
            }
            for turns in [-1.0, 0.0, 1.0, -2.0, 2.0] {
                let v = theta[i] + TAU * turns;
                if v >= self.lower_slack[i] && v <= self.upper_slack[i] && counts[i] < 3 {
                    copies[i][counts[i]] = v.clamp(self.lower[i], self.upper[i]);
                    counts[i] += 1;
                }
            }
            if counts[i] == 0 {
                return false;
            }
        }
        let mut pick = [0usize; MAX_JOINTS];
        loop {
            let mut angles = [0.0; MAX_JOINTS];
            for i in 0..n {
                angles[i] = copies[i][pick[i]];
            }
            out.solutions.push(ArmSolution {
                angles,
                n,
                position_error: ep,
                rotation_error: er,
            });
            // Next combination (odometer).
            let mut i = 0;
            loop {
                if i == n {
                    return true;
                }
                pick[i] += 1;
                if pick[i] < counts[i] {
                    break;
                }
                pick[i] = 0;
                i += 1;
            }
        }
    }
}

/// The branches of a prepared chain in the chain's own angles.
fn branches(prepared: &Prepared, n: usize, target: &Pose, seed: &[Real; MAX_JOINTS]) -> Branches {
    let mut fallback = [0.0; MAX_JOINTS];
    for k in 0..n {
        fallback[k] = if prepared.reversed {
            -prepared.sign[k] * seed[n - 1 - k]
        } else {
            prepared.sign[k] * seed[k]
        };
    }
    let goal = if prepared.reversed {
        target.inverse()
    } else {
        *target
    };
    let mut b = Branches::new();
    match prepared.kind {
        SolverKind::Wrist(p) => spherical_wrist::solve(prepared, p, &goal, &fallback, &mut b),
        SolverKind::Parallel => three_parallel::solve(prepared, &goal, &fallback, &mut b),
        SolverKind::Planar => planar::solve(prepared, &goal, &fallback, &mut b),
    }
    for k in 0..b.count {
        let solver = b.turns[k];
        for i in 0..n {
            // θ ↦ sign·θ, and on the reversed chain θᵢ = −θ′ₙ₋₁₋ᵢ.
            let (sign, turn) = if prepared.reversed {
                (-prepared.sign[n - 1 - i], solver[n - 1 - i])
            } else {
                (prepared.sign[i], solver[i])
            };
            b.turns[k][i] = if sign < 0.0 { turn.neg() } else { turn };
        }
    }
    b
}

/// `a` in (−π, π] (by floor, not the slow remainder: most angles already are).
#[inline]
fn wrap(a: Real) -> Real {
    if a > -PI && a <= PI {
        return a;
    }
    let w = a - TAU * whole_turns(a);
    if w <= -PI {
        w + TAU
    } else if w > PI {
        w - TAU
    } else {
        w
    }
}

/// The nearest whole number of turns in angle `a` (by truncation: `round`
/// and `floor` are library calls on the baseline x86-64 target).
#[inline]
fn whole_turns(a: Real) -> Real {
    // Most angles are within half a turn: no conversion then.
    if a.abs() <= PI {
        return 0.0;
    }
    let turns = a * (1.0 / TAU);
    (turns + if turns >= 0.0 { 0.5 } else { -0.5 }) as i64 as Real
}

/// Whether two angle lists agree mod 2π within [`DUPLICATE`].
fn same_angles(a: &[Real], b: &[Real]) -> bool {
    a.iter().zip(b).all(|(x, y)| wrap(x - y).abs() <= DUPLICATE)
}

/// Euclidean distance between two angle lists.
fn distance(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<Real>()
        .sqrt()
}
