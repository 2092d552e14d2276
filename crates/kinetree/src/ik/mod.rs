//! Inverse kinematics: joint values that put frames where they are wanted.
//!
//! - [`IkSolver`]: the numerical solvers (Jacobian transpose, pseudo-inverse,
//!   damped least squares with fixed or adaptive damping, selectively damped
//!   least squares, Levenberg–Marquardt) on any set of goals, with joint
//!   limits, step caps, random restarts within a time budget, a preferred
//!   pose, and a report for every solve.
//! - [`closed_form`]: the planar two-link arm, the 3D two-bone limb, and
//!   every solution of 6-axis arms (7 with one joint held) whose axes allow
//!   it; [`Solver::Auto`] takes it for such chains.
//! - [`ccd`] and [`fabrik`]: the character solvers, on chains and trees.
//!
//! Every solve returns an [`IkReport`] whose errors are measured by forward
//! kinematics of the returned `q`, which is always finite and within limits.

pub mod character;
pub mod closed_form;
mod input_error;
mod numeric;

pub use character::{ccd, fabrik};
pub use input_error::{GoalList, IkInputError};
pub use numeric::IkSolver;

/// Singular values and left singular vectors (by columns, `rows` long each)
/// of a `rows × n` matrix given as `Jᵀ` stored by columns (`n × rows`).
pub(crate) fn jacobian_svd(jt: &[Real], n: usize, rows: usize) -> (Vec<Real>, Vec<Real>) {
    let (mut w, mut v, mut s) = (vec![0.0; n * rows], vec![0.0; rows * rows], vec![0.0; rows]);
    crate::linalg::jacobi_svd(jt, n, rows, &mut w, &mut v, &mut s);
    (s, v)
}

use std::time::Duration;

/// Whether goal `g` asks for a position farther from the first joint that
/// moves it (`moving`) than the chain below can stretch, whatever q: the
/// frame's offsets and prismatic ranges summed. `data` holds the placements
/// of the frame's support. False where no bound is known (a floating or
/// planar joint moves it) or the goal leaves a position axis free.
pub(crate) fn beyond_reach(
    model: &crate::Model,
    data: &crate::Data,
    g: &Goal,
    tol: Real,
    moving: impl Fn(usize) -> bool,
) -> bool {
    use crate::model::JointKind;
    if !g.mask[..3].iter().all(|x| *x) {
        return false;
    }
    let f = &model.frames[g.frame];
    let path = model.support(f.parent_joint);
    let Some(first) = path.iter().position(|&j| moving(j)) else {
        return false;
    };
    let mut reach = f.placement.translation.norm();
    for &j in &path[first..] {
        let joint = &model.joints[j];
        match joint.kind {
            JointKind::Revolute
            | JointKind::Continuous
            | JointKind::Spherical
            | JointKind::Fixed => {}
            JointKind::Prismatic => {
                let i = joint.idx_q;
                reach += model.lower[i].abs().max(model.upper[i].abs());
            }
            JointKind::Floating | JointKind::Planar => return false,
        }
    }
    for &j in &path[first + 1..] {
        reach += model.joints[j].placement.translation.norm();
    }
    let origin = data.world_from_joint[path[first]].translation;
    (g.target.translation - origin).norm() > reach + tol
}

/// That `q` (a seed, a rest pose) has the model's size and finite entries.
pub(crate) fn check_configuration(
    model: &crate::Model,
    what: &'static str,
    q: &[Real],
) -> Result<(), IkInputError> {
    model.check_q(q)?;
    match q.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(IkInputError::NotFinite { what, index }),
        None => Ok(()),
    }
}

/// `sqrt(sum_of_squares)` of `v`'s entries, or where the squares overflowed
/// (a target at 1e300 m), the norm of `v` scaled first: reports stay finite.
pub(crate) fn finite_norm(sum_of_squares: Real, v: &[Real]) -> Real {
    if sum_of_squares.is_finite() {
        return sum_of_squares.sqrt();
    }
    let scale = v.iter().fold(0.0, |a: Real, b| a.max(b.abs()));
    scale
        * v.iter()
            .map(|x| (x / scale) * (x / scale))
            .sum::<Real>()
            .sqrt()
}

use crate::math::Real;
use crate::model::FrameId;
use crate::spatial::Pose;

/// A neutral starting point: the middle of the limits for bounded joints,
/// the neutral value for the others.
pub fn default_seed(model: &crate::Model) -> Vec<Real> {
    let mut q = crate::model::configuration::neutral(model);
    for (i, x) in q.iter_mut().enumerate() {
        let (lo, hi) = (model.lower[i], model.upper[i]);
        if lo.is_finite() && hi.is_finite() {
            *x = 0.5 * (lo + hi);
        }
    }
    crate::model::configuration::apply_mimic(model, &mut q);
    q
}

/// Which method solves: closed form or a numerical step rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solver {
    /// Chosen per problem: for one pose goal on a 6-axis (or planar) chain
    /// with a closed form (and no rest pose), the closed-form solution
    /// nearest the seed; otherwise (7-axis arms included, where the numerical
    /// solver is faster than searching the free joint, or when no
    /// closed-form solution lies within limits) Levenberg–Marquardt.
    Auto,
    /// The closed form only ([`closed_form::ArmChain`]): the solution
    /// nearest the seed; an input error when the chain has none.
    ClosedForm,
    /// `Δq = α Jᵀ e` with the step length that minimises the linearised error.
    JacobianTranspose,
    /// `Δq = J⁺ e` by SVD, singular values below a threshold dropped.
    PseudoInverse,
    /// `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` with a fixed λ.
    DampedLeastSquares {
        /// λ.
        damping: Real,
    },
    /// Damped least squares with λ² = ½|e|² + ε (Sugihara's rule): little
    /// damping near the goal, much far away or near singularities.
    AdaptiveDampedLeastSquares,
    /// Buss and Kim's selectively damped least squares: each singular
    /// direction's step is clamped by how far it moves the effector.
    SelectivelyDamped,
    /// Levenberg–Marquardt with accept/reject and Nielsen's damping update.
    LevenbergMarquardt,
}

impl Solver {
    /// The names `from_name` accepts, as the CLI lists them.
    pub const NAMES: [&'static str; 8] = [
        "auto",
        "closed-form",
        "transpose",
        "pinv",
        "dls",
        "adaptive-dls",
        "sdls",
        "lm",
    ];

    /// The solver named as the CLI names it (`auto`, `closed-form`, `transpose`, `pinv`, `dls`, `adaptive-dls`, `sdls`, `lm`).
    pub fn from_name(s: &str) -> Option<Solver> {
        Some(match s {
            "auto" => Solver::Auto,
            "closed-form" | "analytic" => Solver::ClosedForm,
            "transpose" | "jacobian-transpose" => Solver::JacobianTranspose,
            "pinv" | "pseudo-inverse" => Solver::PseudoInverse,
            "dls" | "damped-least-squares" => Solver::DampedLeastSquares { damping: 0.05 },
            "adaptive-dls" => Solver::AdaptiveDampedLeastSquares,
            "sdls" | "selectively-damped" => Solver::SelectivelyDamped,
            "lm" | "levenberg-marquardt" => Solver::LevenbergMarquardt,
            _ => return None,
        })
    }

    /// Its CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Auto => "auto",
            Solver::ClosedForm => "closed-form",
            Solver::JacobianTranspose => "transpose",
            Solver::PseudoInverse => "pinv",
            Solver::DampedLeastSquares { .. } => "dls",
            Solver::AdaptiveDampedLeastSquares => "adaptive-dls",
            Solver::SelectivelyDamped => "sdls",
            Solver::LevenbergMarquardt => "lm",
        }
    }
}

/// Which components of a frame's pose a goal constrains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalKind {
    /// Position and orientation.
    Pose,
    /// Position only.
    Position,
    /// Orientation only.
    Orientation,
}

/// Where a frame should be. `mask` selects the rows `[x, y, z, rx, ry, rz]`
/// (world axes) that count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goal {
    /// The frame to place.
    pub frame: FrameId,
    /// The wanted world pose of the frame (only its translation for a
    /// position goal, only its rotation for an orientation goal).
    pub target: Pose,
    /// Which rows `[x, y, z, rx, ry, rz]` count.
    pub mask: [bool; 6],
    /// Relative importance among several goals (errors are scaled by it).
    pub weight: Real,
}

impl Goal {
    /// A goal on `frame` at `target`, of weight 1, with the mask of `kind`.
    pub fn new(frame: FrameId, target: Pose, kind: GoalKind) -> Goal {
        let mask = match kind {
            GoalKind::Pose => [true; 6],
            GoalKind::Position => [true, true, true, false, false, false],
            GoalKind::Orientation => [false, false, false, true, true, true],
        };
        Goal {
            frame,
            target,
            mask,
            weight: 1.0,
        }
    }
    /// Whether any position row counts.
    pub fn constrains_position(&self) -> bool {
        self.mask[..3].iter().any(|m| *m)
    }
    /// Whether any rotation row counts.
    pub fn constrains_rotation(&self) -> bool {
        self.mask[3..].iter().any(|m| *m)
    }
}

/// How to solve.
#[derive(Clone, Debug, PartialEq)]
pub struct IkOptions {
    /// The step rule. Default [`Solver::Auto`].
    pub solver: Solver,
    /// Success: every goal's position error norm (m) and rotation angle (rad)
    /// at most this. Default 1e-5.
    pub tolerance: Real,
    /// Iterations of one attempt before it restarts (an attempt still
    /// closing in may run up to eight times this). Default 6.
    pub max_iterations: usize,
    /// The time budget of the whole solve, restarts included. Default 5 ms.
    pub max_time: Duration,
    /// Attempts after the first, from random configurations within limits.
    /// Default unbounded (the time budget ends the solve).
    pub max_restarts: usize,
    /// Seed of the restarts' random configurations: a solve is reproducible.
    /// Default 1.
    pub seed: u64,
    /// Largest change of one joint in one iteration (rad or m). Default 1.
    pub max_step: Real,
    /// A preferred configuration, pulled towards in the goals' null space
    /// (redundancy resolution); `rest_weight` scales the pull. Default none.
    pub rest_pose: Option<Vec<Real>>,
    /// How strongly the rest pose pulls (default 0.1).
    pub rest_weight: Real,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            solver: Solver::Auto,
            tolerance: 1e-5,
            max_iterations: 6,
            max_time: Duration::from_millis(5),
            max_restarts: usize::MAX,
            seed: 1,
            max_step: 1.0,
            rest_pose: None,
            rest_weight: 0.1,
        }
    }
}

impl IkReport {
    /// The report of a problem that could not be posed: `q` is the seed, or
    /// the neutral configuration where the seed itself is unusable.
    pub(crate) fn invalid(
        model: &crate::Model,
        seed: &[Real],
        error: IkInputError,
        start: std::time::Instant,
    ) -> IkReport {
        let usable = seed.len() == model.nq && seed.iter().all(|x| x.is_finite());
        IkReport {
            status: IkStatus::InvalidInput(error),
            converged: false,
            q: if usable {
                seed.to_vec()
            } else {
                crate::model::configuration::neutral(model)
            },
            position_error: Real::INFINITY,
            rotation_error: Real::INFINITY,
            iterations: 0,
            restarts: 0,
            time: start.elapsed(),
            secondary_errors: None,
        }
    }
}

/// Why a solve ended.
#[derive(Clone, Debug, PartialEq)]
pub enum IkStatus {
    /// Every goal within tolerance.
    Converged,
    /// The attempts ran out of iterations (`max_iterations × (max_restarts + 1)`).
    IterationCap,
    /// The time budget ran out.
    TimeBudget,
    /// A goal lies beyond the chain's reach: the closest configuration found is returned.
    Unreachable,
    /// The problem could not be posed (the error says why); `q` is the seed.
    InvalidInput(IkInputError),
}

impl IkStatus {
    /// The status as reports name it (`converged`, `iteration_cap`, `time_budget`, `unreachable`, `invalid_input`).
    pub fn name(&self) -> &'static str {
        match self {
            IkStatus::Converged => "converged",
            IkStatus::IterationCap => "iteration_cap",
            IkStatus::TimeBudget => "time_budget",
            IkStatus::Unreachable => "unreachable",
            IkStatus::InvalidInput(_) => "invalid_input",
        }
    }
}

/// The outcome of a solve. The errors are those of `q`, measured by FK.
#[derive(Clone, Debug, PartialEq)]
pub struct IkReport {
    /// Why the solve ended.
    pub status: IkStatus,
    /// Whether every goal is within tolerance.
    pub converged: bool,
    /// The configuration found (the best one seen; the seed for invalid input).
    pub q: Vec<Real>,
    /// Largest position error norm over the goals (m).
    pub position_error: Real,
    /// Largest rotation error angle over the goals (rad).
    pub rotation_error: Real,
    /// Iterations over every attempt.
    pub iterations: usize,
    /// Attempts after the first.
    pub restarts: usize,
    /// Wall-clock time of the solve.
    pub time: Duration,
    /// With secondary goals ([`IkSolver::solve_prioritized`]): their largest
    /// position and rotation errors at `q` (m, rad), measured by FK.
    pub secondary_errors: Option<(Real, Real)>,
}
