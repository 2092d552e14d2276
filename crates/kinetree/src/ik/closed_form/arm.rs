//! Every solution of a 6-axis arm's pose in closed form (and of a 7-axis
//! arm's, one joint held): the chain's family is found once from its axes;
//! each solve writes the family's branches, checks each by FK (polishing it
//! by Newton steps where rounding or a near-miss geometry left an error),
//! drops duplicates, keeps each within the joint limits (a joint whose range
//! exceeds a turn takes the copy ±2π nearest the seed, or every copy), and
//! sorts by distance to the seed.

use super::axes::{chain_axes, chain_joints, Axes, MAX_JOINTS};
use super::branches::{Branches, Singularities, MAX_BRANCHES};
use super::check::Checker;
use super::free_joint::family_of;
use super::limits::{distance, same_angles};
use super::structure::{Family, Prepared, SolverKind, StructureTolerance};
use super::subproblems::Turn;
use super::{planar, spherical_wrist, three_parallel};
use crate::math::tolerance::ROUNDING_SLACK;
use crate::math::Real;
use crate::model::{FrameId, JointId, Model};
use crate::spatial::Pose;
use std::f64::consts::PI;

/// A branch whose FK errors exceed this (m, rad) is polished...
const POLISH_ABOVE: Real = 1e-12;

/// ...when they are below this: what a structure tolerance of 1e-6 or a
/// near-singular subproblem can leave.
const POLISH_WITHIN: Real = 1e-4;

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
    pub(super) angles: [Real; MAX_JOINTS],
    pub(super) n: usize,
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
    pub(super) fn clear(&mut self) {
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
    pub(super) joints: Vec<JointId>,
    pub(super) q_index: Vec<usize>,
    pub(super) lower: [Real; MAX_JOINTS],
    pub(super) upper: [Real; MAX_JOINTS],
    /// The limits widened by the rounding slack an exact answer can miss by.
    pub(super) lower_slack: [Real; MAX_JOINTS],
    pub(super) upper_slack: [Real; MAX_JOINTS],
    /// Every joint's limits hold the whole turn [−π, π]: an angle wrapped
    /// there is within them as it is.
    pub(super) whole_turn_within_limits: bool,
    pub(super) axes: Axes,
    pub(super) checker: Checker,
    pub(super) family: Family,
    /// The prepared chain (none for a 7-axis arm, prepared per free value).
    pub(super) prepared: Option<Prepared>,
    pub(super) tolerance: StructureTolerance,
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
            whole_turn_within_limits: (0..axes.n).all(|i| lower[i] <= -PI && upper[i] >= PI),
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
    pub(super) fn chain_seed(&self, seed: Option<&[Real]>) -> [Real; MAX_JOINTS] {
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
                let job = SolveJob {
                    chain: self,
                    prepared,
                    target,
                    chain_seed: &chain_seed,
                    seeded: seed.is_some(),
                    options,
                    out,
                };
                run_on_avx2(job);
            }
            (None, Family::OneFreeJoint { joint, .. }) => {
                let samples = options.free_samples.max(1);
                let sweep = options
                    .free_value
                    .is_none()
                    .then(|| self.free_values(*joint, samples));
                for t in options
                    .free_value
                    .into_iter()
                    .chain(sweep.into_iter().flatten())
                {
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
            return self.nearest_over_free_joint(*joint, target, seed, options, out);
        }
        self.solve_unsorted(target, Some(seed), options, out);
        let chain_seed = self.chain_seed(Some(seed));
        let d = |s: &ArmSolution| distance(s.angles(), &chain_seed[..self.axes.n]);
        out.solutions
            .iter()
            .copied()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
    }

    /// Checks the branches by FK, drops duplicates, keeps them within limits.
    #[inline(always)]
    pub(super) fn collect(
        &self,
        b: &mut Branches,
        target: &Pose,
        seed: Option<&[Real; MAX_JOINTS]>,
        options: &ArmOptions,
        out: &mut ArmSolutions,
    ) {
        // (Bounded, so that the arrays' indices need no checks.)
        let n = self.axes.n.min(MAX_JOINTS);
        out.singular.union(&b.singular);
        // The branches kept so far, by index.
        let mut kept = [0usize; MAX_BRANCHES];
        let mut nkept = 0;
        let errors = self.checker.angles_and_errors(target, b);
        for k in 0..b.count.min(MAX_BRANCHES) {
            let (mut ep, mut er) = errors[k];
            let theta = &mut b.theta[k];
            // A branch that nearly reaches is polished; one that misses by
            // more is another pose's answer (out of reach), not polished
            // into some neighbouring solution.
            if (ep > POLISH_ABOVE || er > POLISH_ABOVE) && ep.max(er) <= POLISH_WITHIN {
                (ep, er) = self.axes.polish(target, &mut theta[..n]);
                // A polish may leave [−π, π]; the check's arctangents are within it.
                for a in theta[..n].iter_mut() {
                    *a = crate::model::wrap_angle(*a);
                }
            }
            if !(ep <= options.tolerance && er <= options.tolerance) {
                let candidate = ArmSolution {
                    angles: *theta,
                    n,
                    position_error: ep,
                    rotation_error: er,
                };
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
            let theta = &b.theta[k];
            if kept[..nkept]
                .iter()
                .any(|&j| same_angles(&b.theta[j][..n], &theta[..n]))
            {
                continue;
            }
            kept[nkept] = k;
            nkept += 1;
            if !self.place_within_limits(theta, seed, ep, er, options.all_turns, out) {
                out.outside_limits += 1;
            }
        }
    }
}

/// The branches of a prepared chain in the chain's own angles, into `b`
/// (cleared first). Inlined into its caller: run it through [`run_on_avx2`].
#[inline(always)]
pub(super) fn branches(
    prepared: &Prepared,
    n: usize,
    target: &Pose,
    seed: &[Real; MAX_JOINTS],
    b: &mut Branches,
) {
    // θ ↦ sign·θ, and on the reversed chain θᵢ = −θ′ₙ₋₁₋ᵢ: chain joint `i`
    // is the solver's joint `source[i]`, its sine times `flip[i]`.
    let mut source = [0usize; MAX_JOINTS];
    let mut flip = [1.0; MAX_JOINTS];
    for i in 0..n {
        (source[i], flip[i]) = if prepared.reversed {
            (n - 1 - i, -prepared.sign[n - 1 - i])
        } else {
            (i, prepared.sign[i])
        };
    }
    let mut fallback = [0.0; MAX_JOINTS];
    for i in 0..n {
        fallback[source[i]] = flip[i] * seed[i];
    }
    let goal = if prepared.reversed {
        target.inverse()
    } else {
        *target
    };
    b.clear();
    match prepared.kind {
        SolverKind::Wrist(p) => spherical_wrist::solve(prepared, p, &goal, &fallback, b),
        SolverKind::Parallel => three_parallel::solve(prepared, &goal, &fallback, b),
        SolverKind::Planar => planar::solve(prepared, &goal, &fallback, b),
    }
    if prepared.reversed || flip[..n].iter().any(|&f| f < 0.0) {
        for k in 0..b.count {
            let solver = b.turns[k];
            for i in 0..n {
                let t = solver[source[i]];
                b.turns[k][i] = Turn {
                    sin: flip[i] * t.sin,
                    cos: t.cos,
                };
            }
        }
    }
}

/// Work that runs alike in AVX2's context or out of it.
pub(super) trait Work: Sized {
    fn run(self);
}

/// Runs `work` in AVX2's context where the CPU has it: the solvers' scalar
/// arithmetic then takes the three-operand forms, with the same numbers
/// (Rust fuses no multiply-add it is not told to).
#[inline(always)]
pub(super) fn run_on_avx2<W: Work>(work: W) {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        simd.vectorize(InContext(work));
        return;
    }
    work.run();
}

/// `W` as pulp's feature-enabled call.
#[cfg(target_arch = "x86_64")]
struct InContext<W>(W);

#[cfg(target_arch = "x86_64")]
impl<W: Work> pulp::NullaryFnOnce for InContext<W> {
    type Output = ();
    #[inline(always)]
    fn call(self) {
        self.0.run();
    }
}

/// One solve of a prepared chain: its branches, then their check.
struct SolveJob<'a> {
    chain: &'a ArmChain,
    prepared: &'a Prepared,
    target: &'a Pose,
    chain_seed: &'a [Real; MAX_JOINTS],
    seeded: bool,
    options: &'a ArmOptions,
    out: &'a mut ArmSolutions,
}

impl Work for SolveJob<'_> {
    #[inline(always)]
    fn run(self) {
        let n = self.chain.axes.n;
        let mut b = Branches::new();
        branches(self.prepared, n, self.target, self.chain_seed, &mut b);
        let seed = self.seeded.then_some(self.chain_seed);
        self.chain
            .collect(&mut b, self.target, seed, self.options, self.out);
    }
}
