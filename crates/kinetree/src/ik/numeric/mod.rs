//! The numerical (resolved-rate) IK solvers, sharing one loop: evaluate the
//! goals' errors and Jacobian rows, take a step by the chosen rule, keep it
//! within the joint limits (freezing joints that push against a limit, and
//! wrapping angles whose range allows), restart when an attempt stalls (from
//! the configurations of a sample whose poses lie nearest the target, then
//! from random ones), and keep the best configuration seen.

use std::time::Instant;

mod attempt;
mod checks;
mod closed_form;
mod evaluate;
mod redundancy;
mod restart_pool;
mod restarts;
mod steps;

use super::{Goal, GoalList, IkInputError, IkOptions, IkReport, IkStatus, Solver};
use crate::data::Data;
use crate::kinematics::{forward_kinematics_support, Jacobian};
use crate::math::Real;
use crate::model::{configuration, FrameId, JointKind, Model};
use crate::random::Rng;
use crate::spatial::Pose;
use checks::check_goals;
use evaluate::goal_error;
use restart_pool::RestartPool;
use steps::factor_normal_equations;

/// An attempt may run past its cap while its cost keeps falling below this
/// share of what it was four iterations before...
const CLOSING_IN: Real = 0.7;

/// ...up to this many times the cap. Near-singular solutions (a limb almost
/// straight) converge linearly: measured on human.urdf's leg, 99.8 % solved
/// with (0.1, 2) and 99.95 % with (0.7, 8), the corpus arms unchanged or better;
/// it also lets the default cap be short (6) without cutting converging attempts.
const ATTEMPT_EXTENSION: usize = 8;

/// A reusable solver for one model: sized once, it allocates nothing per
/// iteration (buffers only grow when a problem is larger than any before).
pub struct IkSolver<'m> {
    model: &'m Model,
    data: Data,
    jac: Jacobian,
    /// The frame whose link, and everything above it, stays put.
    base: Option<FrameId>,
    /// Entries of `v` the solver moves.
    dofs: Vec<usize>,
    /// Whether an entry of `v` is moved (by index in `v`).
    active: Vec<bool>,
    /// Joints whose DOFs are active, in joint order.
    joints: Vec<usize>,
    /// The column (index in `dofs`) of each of `joints`' first DOF.
    joint_cols: Vec<usize>,
    frozen: Vec<bool>,
    q: Vec<Real>,
    q_try: Vec<Real>,
    q_best: Vec<Real>,
    step: Vec<Real>,
    rows: usize,
    jm: Vec<Real>,
    e: Vec<Real>,
    jm_try: Vec<Real>,
    e_try: Vec<Real>,
    a: Vec<Real>,
    g: Vec<Real>,
    z: Vec<Real>,
    svd_w: Vec<Real>,
    svd_v: Vec<Real>,
    sigma: Vec<Real>,
    /// Row groups (start, len) for SDLS: each goal's position rows and rotation rows.
    groups: Vec<(usize, usize)>,
    /// Per-goal errors at the last evaluation: (position norm, rotation angle).
    goal_errors: Vec<(Real, Real)>,
    /// `jm` with frozen columns zeroed: what a step is computed from.
    jm_work: Vec<Real>,
    /// Mimic joints whose column folds into an active one: (mimic's v index, column, multiplier).
    mimic_cols: Vec<(usize, usize, Real)>,
    /// Set while a converged solution is moved towards the rest pose.
    refining: bool,
    scratch_rows: Vec<Real>,
    scratch_n: Vec<Real>,
    /// Restart configurations of this chain, drawn once.
    pool: RestartPool,
    /// Secondary goals: Jacobian rows (each over the active DOFs), residuals,
    /// rows projected into the primary null space, what the primary correction
    /// leaves of the residuals, and the projected task matrix.
    sec_j: Vec<Real>,
    sec_e: Vec<Real>,
    sec_p: Vec<Real>,
    sec_r: Vec<Real>,
    sec_g: Vec<Real>,
    /// The closed form of the last chain asked for, and its answer's buffer.
    kept_arm: Option<closed_form::KeptArm>,
    arm_out: crate::ik::closed_form::ArmSolutions,
}

/// Errors of one configuration.
#[derive(Clone, Copy, Debug)]
struct Eval {
    cost: Real,
    position: Real,
    rotation: Real,
}

impl<'m> IkSolver<'m> {
    /// A solver for `model`, its buffers sized for it.
    pub fn new(model: &'m Model) -> IkSolver<'m> {
        IkSolver {
            model,
            data: Data::new(model),
            jac: Jacobian::zeros(model.nv),
            base: None,
            dofs: Vec::new(),
            active: vec![false; model.nv],
            joints: Vec::new(),
            joint_cols: Vec::new(),
            frozen: vec![false; model.nv],
            q: vec![0.0; model.nq],
            q_try: vec![0.0; model.nq],
            q_best: vec![0.0; model.nq],
            step: Vec::new(),
            rows: 0,
            jm: Vec::new(),
            e: Vec::new(),
            jm_try: Vec::new(),
            e_try: Vec::new(),
            a: Vec::new(),
            g: Vec::new(),
            z: Vec::new(),
            svd_w: Vec::new(),
            svd_v: Vec::new(),
            sigma: Vec::new(),
            groups: Vec::new(),
            goal_errors: Vec::new(),
            jm_work: Vec::new(),
            mimic_cols: Vec::new(),
            refining: false,
            scratch_rows: Vec::new(),
            scratch_n: Vec::new(),
            pool: RestartPool::default(),
            sec_j: Vec::new(),
            sec_e: Vec::new(),
            sec_p: Vec::new(),
            sec_r: Vec::new(),
            sec_g: Vec::new(),
            kept_arm: None,
            arm_out: Default::default(),
        }
    }

    /// Solve for the chain below `base` only: joints on the base's own path
    /// to the world keep their seed values. Targets are still world poses;
    /// see [`IkSolver::world_from_base`] to express them from the base.
    pub fn set_base(&mut self, base: Option<FrameId>) {
        self.base = base;
    }

    /// The base frame's world pose at `q` (identity without a base).
    pub fn world_from_base(&mut self, q: &[Real]) -> Pose {
        match self.base {
            Some(b)
                if b < self.model.frames.len()
                    && forward_kinematics_support(
                        self.model,
                        &mut self.data,
                        q,
                        self.model.frames[b].parent_joint,
                    )
                    .is_ok() =>
            {
                let f = &self.model.frames[b];
                self.data.world_from_joint[f.parent_joint].compose(&f.placement)
            }
            _ => Pose::IDENTITY,
        }
    }

    /// Solves for `goals` from `seed`.
    pub fn solve(&mut self, goals: &[Goal], seed: &[Real], options: &IkOptions) -> IkReport {
        self.solve_prioritized(goals, &[], seed, options)
    }

    /// Solves for `goals` from `seed`, then, with every goal met, moves in
    /// their null space towards the `secondary` goals (which never cost the
    /// primary ones their tolerance). The secondary task takes the place of
    /// the rest pose's pull, which applies only without secondary goals.
    pub fn solve_prioritized(
        &mut self,
        goals: &[Goal],
        secondary: &[Goal],
        seed: &[Real],
        options: &IkOptions,
    ) -> IkReport {
        let start = Instant::now();
        let checked = self
            .check(goals, seed, options)
            .and_then(|()| check_goals(self.model, secondary, GoalList::Secondary));
        if let Err(e) = checked {
            return IkReport::invalid(self.model, seed, e, start);
        }
        if let Some(report) = self.try_closed_form(goals, secondary, seed, options, start) {
            return report;
        }
        self.setup(goals, secondary);
        if self.dofs.is_empty() {
            return IkReport::invalid(self.model, seed, IkInputError::NothingMoves, start);
        }
        let solver = match options.solver {
            Solver::Auto => Solver::LevenbergMarquardt,
            s => s,
        };
        let mut rng = Rng::new(options.seed);
        self.q.copy_from_slice(seed);
        self.clamp_into_limits_all();
        self.q_best.copy_from_slice(&self.q);
        let mut best = Eval {
            cost: Real::INFINITY,
            position: Real::INFINITY,
            rotation: Real::INFINITY,
        };
        let (mut iterations, mut restarts) = (0usize, 0usize);
        let mut status;
        // Known only once the first attempt fails (most do not).
        let mut unreachable = false;
        let mut max_restarts = options.max_restarts;
        'attempts: loop {
            // Short attempts (6 iterations by default) and restarts from the pool:
            // an attempt still closing in runs on (see CLOSING_IN).
            let cap = options.max_iterations.max(1);
            let done = self.attempt(goals, options, solver, cap, &mut iterations, start);
            let (eval, converged, timed_out) = done;
            if eval.cost < best.cost {
                best = eval;
                self.q_best.copy_from_slice(&self.q);
            }
            if converged {
                status = IkStatus::Converged;
                break 'attempts;
            }
            if timed_out {
                status = IkStatus::TimeBudget;
                break 'attempts;
            }
            if restarts == 0 {
                unreachable = self.beyond_reach(goals, seed, options.tolerance);
                if unreachable {
                    max_restarts = max_restarts.min(2);
                }
            }
            if restarts >= max_restarts {
                status = IkStatus::IterationCap;
                break 'attempts;
            }
            restarts += 1;
            if restarts == 1 {
                self.rank_restarts(goals, secondary, seed, options, start);
            }
            self.q.copy_from_slice(seed);
            if !self.restart_from_pool(restarts - 1) {
                self.randomize(&mut rng);
            }
        }
        if unreachable && status != IkStatus::Converged {
            status = IkStatus::Unreachable;
        }
        let q;
        let converged = status == IkStatus::Converged;
        let refine = converged && (!secondary.is_empty() || options.rest_pose.is_some());
        if converged && !secondary.is_empty() {
            self.refine_secondary(goals, secondary, options, start);
        } else if refine {
            self.refine_towards_rest(goals, options, start);
        }
        let measured = if refine || !best.cost.is_finite() {
            // Report the errors of the returned configuration, measured afresh.
            q = self.q_best.clone();
            self.evaluate(goals, &q, false)
        } else {
            // `best` was measured by FK of `q_best`.
            q = self.q_best.clone();
            best
        };
        let secondary_errors = (!secondary.is_empty()).then(|| {
            let e = self.secondary_rows(secondary, &q);
            (e.position, e.rotation)
        });
        IkReport {
            converged: status == IkStatus::Converged,
            status,
            q,
            position_error: measured.position,
            rotation_error: measured.rotation,
            iterations,
            restarts,
            time: start.elapsed(),
            secondary_errors,
        }
    }

    /// The active DOFs (those moving any goal, secondary ones included) and
    /// the buffer sizes for these goals.
    fn setup(&mut self, goals: &[Goal], secondary: &[Goal]) {
        let m = self.model;
        self.active.iter_mut().for_each(|a| *a = false);
        let held: &[usize] = match self.base {
            Some(b) => m.support(m.frames[b].parent_joint),
            None => &[],
        };
        for g in goals.iter().chain(secondary) {
            for &j in m.support(m.frames[g.frame].parent_joint) {
                let joint = &m.joints[j];
                if held.contains(&j) || joint.mimic.is_some() {
                    continue;
                }
                for k in joint.idx_v..joint.idx_v + joint.nv {
                    self.active[k] = true;
                }
            }
        }
        self.dofs.clear();
        self.dofs.extend((0..m.nv).filter(|&k| self.active[k]));
        self.joints.clear();
        self.joints.extend(
            (1..m.njoints()).filter(|&j| m.joints[j].nv > 0 && self.active[m.joints[j].idx_v]),
        );
        self.joint_cols.clear();
        for &j in &self.joints {
            let iv = m.joints[j].idx_v;
            self.joint_cols
                .push(self.dofs.iter().position(|&d| d == iv).unwrap_or(0));
        }
        let n = self.dofs.len();
        self.groups.clear();
        let mut rows = 0;
        for g in goals {
            let p = g.mask[..3].iter().filter(|x| **x).count();
            let r = g.mask[3..].iter().filter(|x| **x).count();
            if p > 0 {
                self.groups.push((rows, p));
            }
            if r > 0 {
                self.groups.push((rows + p, r));
            }
            rows += p + r;
        }
        self.rows = rows;
        let big = rows.max(n);
        for (buf, len) in [
            (&mut self.jm, rows * n),
            (&mut self.jm_try, rows * n),
            (&mut self.e, rows),
            (&mut self.e_try, rows),
            (&mut self.a, big * big),
            (&mut self.g, big),
            (&mut self.z, big),
            (&mut self.step, n),
            (&mut self.svd_w, rows * n),
            (&mut self.svd_v, n * n),
            (&mut self.sigma, n),
            (&mut self.jm_work, rows * n),
            (&mut self.scratch_rows, rows),
            (&mut self.scratch_n, n),
        ] {
            buf.resize(len, 0.0);
        }
        self.goal_errors.resize(goals.len(), (0.0, 0.0));
        self.mimic_cols.clear();
        for j in &m.joints[1..] {
            if let Some(mm) = j.mimic {
                let src = m.joints[mm.source].idx_v;
                if let Some(c) = self.dofs.iter().position(|&d| d == src) {
                    self.mimic_cols.push((j.idx_v, c, mm.multiplier));
                }
            }
        }
    }

    /// Evaluates `q` into the current Jacobian and residual, and keeps it as `self.q`.
    /// (The callers compare secondary costs; the primary cost is not needed.)
    fn set_current(&mut self, goals: &[Goal], q: Vec<Real>) {
        self.evaluate(goals, &q, true);
        std::mem::swap(&mut self.jm, &mut self.jm_try);
        std::mem::swap(&mut self.e, &mut self.e_try);
        self.q = q;
    }

    /// Marks DOFs at a limit whose step pushes outwards; true if any is new.
    fn freeze_blocked(&mut self) -> bool {
        let m = self.model;
        let mut any = false;
        for (&j, &c) in self.joints.iter().zip(&self.joint_cols) {
            let joint = &m.joints[j];
            if joint.nv != 1 {
                continue;
            }
            let (iq, iv) = (joint.idx_q, joint.idx_v);
            let (lo, hi, x, s) = (m.lower[iq], m.upper[iq], self.q[iq], self.step[c]);
            let wraps = joint.kind == JointKind::Revolute && hi - lo >= std::f64::consts::TAU;
            if !wraps && !self.frozen[iv] && ((x <= lo && s < 0.0) || (x >= hi && s > 0.0)) {
                self.frozen[iv] = true;
                any = true;
            }
        }
        any
    }

    /// `q_try = q ⊕ step` over the active joints, then within limits
    /// (wrapping angles where the range spans a turn).
    fn apply_step(&mut self) {
        let m = self.model;
        self.q_try.copy_from_slice(&self.q);
        let mut c = 0;
        for &j in &self.joints {
            let joint = &m.joints[j];
            let qs = joint.idx_q..joint.idx_q + joint.nq;
            if joint.nq == 1 {
                self.q_try[joint.idx_q] += self.step[c];
            } else {
                joint.motion.integrate(
                    &self.q[qs.clone()],
                    &self.step[c..c + joint.nv],
                    &mut self.q_try[qs],
                );
            }
            c += joint.nv;
        }
        let q = std::mem::take(&mut self.q_try);
        self.q_try = self.limit(q);
        if !self.mimic_cols.is_empty() {
            configuration::apply_mimic(m, &mut self.q_try);
        }
    }

    fn limit(&self, mut q: Vec<Real>) -> Vec<Real> {
        use std::f64::consts::TAU;
        let m = self.model;
        for &j in &self.joints {
            let joint = &m.joints[j];
            if joint.nq != 1 {
                continue;
            }
            let i = joint.idx_q;
            let (lo, hi) = (m.lower[i], m.upper[i]);
            if joint.kind == JointKind::Revolute && hi - lo >= TAU {
                while q[i] > hi {
                    q[i] -= TAU;
                }
                while q[i] < lo {
                    q[i] += TAU;
                }
            }
            q[i] = q[i].clamp(lo, hi);
        }
        q
    }

    fn clamp_into_limits_all(&mut self) {
        let m = self.model;
        for i in 0..m.nq {
            self.q[i] = self.q[i].clamp(m.lower[i], m.upper[i]);
        }
        configuration::apply_mimic(m, &mut self.q);
    }
}
