//! The numerical (resolved-rate) IK solvers, sharing one loop: evaluate the
//! goals' errors and Jacobian rows, take a step by the chosen rule, keep it
//! within the joint limits (freezing joints that push against a limit, and
//! wrapping angles whose range allows), restart when an attempt stalls (from
//! the configurations of a sample whose poses lie nearest the target, then
//! from random ones), and keep the best configuration seen.

use std::time::Instant;

mod redundancy;
mod restart_pool;
mod restarts;

use super::{finite_norm, Goal, GoalList, IkInputError, IkOptions, IkReport, IkStatus, Solver};
use crate::data::Data;
use crate::kinematics::{
    fill_frame_jacobian, forward_kinematics_support, place_support, Jacobian, Reference,
};
use crate::linalg::{cholesky_factor, cholesky_substitute, jacobi_svd, row_space_step};
use crate::math::Real;
use crate::model::{configuration, FrameId, JointKind, Model};
use crate::random::Rng;
use crate::spatial::Pose;
use restart_pool::RestartPool;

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
}

/// Errors of one configuration.
#[derive(Clone, Copy, Debug)]
struct Eval {
    cost: Real,
    position: Real,
    rotation: Real,
}

impl<'m> IkSolver<'m> {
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

    fn check(
        &self,
        goals: &[Goal],
        seed: &[Real],
        options: &IkOptions,
    ) -> Result<(), IkInputError> {
        let m = self.model;
        m.check_q(seed)?;
        if let Some(index) = seed.iter().position(|x| !x.is_finite()) {
            return Err(IkInputError::NotFinite {
                what: "seed",
                index,
            });
        }
        if goals.is_empty() {
            return Err(IkInputError::NoGoal);
        }
        if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
            return Err(IkInputError::Tolerance(options.tolerance));
        }
        if let Some(b) = self.base {
            if b >= m.frames.len() {
                return Err(IkInputError::NoSuchBase(b));
            }
        }
        check_goals(m, goals, GoalList::Primary)?;
        if let Some(r) = &options.rest_pose {
            m.check_q(r)?;
            if let Some(index) = r.iter().position(|x| !x.is_finite()) {
                return Err(IkInputError::NotFinite {
                    what: "rest pose",
                    index,
                });
            }
        }
        Ok(())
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

    /// Errors (and, into `jm_try`/`e_try`, Jacobian rows and residuals) at `q`.
    fn evaluate(&mut self, goals: &[Goal], q: &[Real], with_jacobian: bool) -> Eval {
        let m = self.model;
        let mut row = 0;
        let (mut cost, mut worst_p, mut worst_r): (Real, Real, Real) = (0.0, 0.0, 0.0);
        for (gi, g) in goals.iter().enumerate() {
            let f = &m.frames[g.frame];
            let row0 = row;
            if with_jacobian {
                // One call places the support and fills the Jacobian.
                place_support(m, &mut self.data, q, f.parent_joint);
                fill_frame_jacobian(
                    m,
                    &self.data,
                    g.frame,
                    Reference::LocalWorldAligned,
                    &mut self.jac,
                );
            } else {
                place_support(m, &mut self.data, q, f.parent_joint);
            }
            let pose = self.data.world_from_joint[f.parent_joint].compose(&f.placement);
            let (err, np, nr) = goal_error(g, &pose);
            for (&x, _) in err.iter().zip(&g.mask).filter(|(_, m)| **m) {
                let w = g.weight;
                self.e_try[row] = w * x;
                cost += 0.5 * (w * x) * (w * x);
                row += 1;
            }
            if with_jacobian {
                self.fill_goal_rows(row0, g);
            }
            let np = finite_norm(np, &err[..3]);
            let nr = nr.sqrt();
            self.goal_errors[gi] = (np, nr);
            worst_p = worst_p.max(np);
            worst_r = worst_r.max(nr);
        }
        Eval {
            cost,
            position: worst_p,
            rotation: worst_r,
        }
    }

    /// Rows `row0..` of `jm_try` from the rows of `self.jac` that `g` constrains, scaled by its weight.
    fn fill_goal_rows(&mut self, row0: usize, g: &Goal) {
        // By columns: entry (row, c) at c·rows + row.
        let (rows, w) = (self.rows, g.weight);
        let full = g.mask == [true; 6];
        for (c, &dof) in self.dofs.iter().enumerate() {
            let src = &self.jac.cols[dof];
            let dst = &mut self.jm_try[c * rows + row0..];
            if full {
                // The common full-pose goal: six rows straight across.
                for (d, x) in dst[..6].iter_mut().zip(src) {
                    *d = w * x;
                }
                continue;
            }
            let constrained = src.iter().zip(&g.mask).filter(|(_, m)| **m);
            for (d, (x, _)) in dst.iter_mut().zip(constrained) {
                *d = w * x;
            }
        }
        // A mimic joint moves with its source: fold its column in.
        for &(mimic, c, mult) in &self.mimic_cols {
            let src = &self.jac.cols[mimic];
            let constrained = src.iter().zip(&g.mask).filter(|(_, m)| **m);
            for (r, (x, _)) in (row0..).zip(constrained) {
                self.jm_try[c * rows + r] += w * mult * x;
            }
        }
    }

    /// `jm_try` from the placements the last [`Self::evaluate`] left in
    /// `data`: the Jacobian of an accepted trial, computed only once it is accepted.
    fn jacobian_rows(&mut self, goals: &[Goal]) {
        let mut row = 0;
        for g in goals {
            fill_frame_jacobian(
                self.model,
                &self.data,
                g.frame,
                Reference::LocalWorldAligned,
                &mut self.jac,
            );
            self.fill_goal_rows(row, g);
            row += g.mask.iter().filter(|x| **x).count();
        }
    }

    /// One attempt from `self.q`; leaves its best configuration in `self.q`.
    /// Returns its errors, whether it converged, whether time ran out.
    fn attempt(
        &mut self,
        goals: &[Goal],
        o: &IkOptions,
        solver: Solver,
        cap: usize,
        iterations: &mut usize,
        start: Instant,
    ) -> (Eval, bool, bool) {
        let n = self.dofs.len();
        let q = std::mem::take(&mut self.q);
        let mut cur = self.evaluate(goals, &q, true);
        self.q = q;
        std::mem::swap(&mut self.jm, &mut self.jm_try);
        std::mem::swap(&mut self.e, &mut self.e_try);
        let tol = o.tolerance;
        let met = |e: &Eval| e.position <= tol && e.rotation <= tol;
        if met(&cur) {
            return (cur, true, false);
        }
        // Levenberg–Marquardt state.
        let mut lambda = {
            let mut d: Real = 0.0;
            for c in 0..n {
                let s: Real = self.jm[c * self.rows..(c + 1) * self.rows]
                    .iter()
                    .map(|x| x * x)
                    .sum();
                d = d.max(s);
            }
            1e-3 * d.max(1e-12)
        };
        let mut nu = 2.0;
        let mut stall = 0;
        // An attempt still closing in may run past the cap, up to ATTEMPT_EXTENSION times it.
        let mut it = 0;
        let mut last_cost = cur.cost;
        loop {
            if it >= ATTEMPT_EXTENSION * cap {
                break;
            }
            if it >= cap {
                let closing_in = cur.cost < CLOSING_IN * last_cost;
                if !closing_in {
                    break;
                }
            }
            if it % 4 == 0 {
                last_cost = cur.cost;
            }
            it += 1;
            *iterations += 1;
            // The clock every fourth iteration: reading it costs a few percent of one.
            if it % 4 == 1 && start.elapsed() >= o.max_time {
                return (cur, false, true);
            }
            self.frozen.iter_mut().for_each(|f| *f = false);
            let predicted = match self.compute_step(solver, lambda, o) {
                Some(p) => p,
                None => {
                    // The normal equations broke down: damp harder.
                    lambda *= 10.0;
                    continue;
                }
            };
            // Freeze joints that push against a limit, and step again once.
            if self.freeze_blocked() && self.compute_step(solver, lambda, o).is_none() {
                lambda *= 10.0;
                continue;
            }
            self.apply_step();
            let q_try = std::mem::take(&mut self.q_try);
            // Rejected trials (and the final one) need no Jacobian.
            let trial = self.evaluate(goals, &q_try, false);
            self.q_try = q_try;
            let accept_always = !matches!(solver, Solver::LevenbergMarquardt);
            if trial.cost < cur.cost || (accept_always && trial.cost.is_finite()) {
                if !met(&trial) {
                    self.jacobian_rows(goals);
                }
                let gain = cur.cost - trial.cost;
                if gain < 1e-14 * cur.cost.max(1e-300) || (accept_always && gain <= 0.0) {
                    stall += 1;
                } else {
                    stall = 0;
                }
                std::mem::swap(&mut self.q, &mut self.q_try);
                std::mem::swap(&mut self.jm, &mut self.jm_try);
                std::mem::swap(&mut self.e, &mut self.e_try);
                cur = trial;
                if met(&cur) {
                    return (cur, true, false);
                }
                if let Solver::LevenbergMarquardt = solver {
                    let rho = if predicted > 0.0 {
                        gain / predicted
                    } else {
                        0.0
                    };
                    lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                    nu = 2.0;
                }
            } else {
                lambda *= nu;
                nu *= 2.0;
                stall += 1;
            }
            if stall > 8 || lambda > 1e12 {
                break;
            }
        }
        (cur, false, start.elapsed() >= o.max_time)
    }

    /// Fills `self.step` (over the active DOFs) by the solver's rule from
    /// `jm` and `e`; returns the predicted cost reduction (for LM).
    fn compute_step(&mut self, solver: Solver, lambda: Real, o: &IkOptions) -> Option<Real> {
        let (m, n) = (self.rows, self.dofs.len());
        // J by columns, frozen columns zeroed: column c is jm_work[c·m .. (c+1)·m].
        self.jm_work[..m * n].copy_from_slice(&self.jm[..m * n]);
        for (c, &dof) in self.dofs.iter().enumerate() {
            if self.frozen[dof] {
                self.jm_work[c * m..(c + 1) * m]
                    .iter_mut()
                    .for_each(|x| *x = 0.0);
            }
        }
        fn dot(a: &[Real], b: &[Real]) -> Real {
            a.iter().zip(b).map(|(x, y)| x * y).sum()
        }
        // g = Jᵀ e
        for c in 0..n {
            self.g[c] = dot(&self.jm_work[c * m..(c + 1) * m], &self.e[..m]);
        }
        let damped = |s: &mut Self, damping: Real| -> Option<()> {
            // One pose or position goal: solve in its fixed-size task space
            // (the null-space pull needs the joint-space factor instead).
            if !s.refining && (m == 6 || m == 3) {
                let ok = if m == 6 {
                    row_space_step::<6>(&s.jm_work, n, &s.e, damping, &mut s.step)
                } else {
                    row_space_step::<3>(&s.jm_work, n, &s.e, damping, &mut s.step)
                };
                return ok.then_some(());
            }
            if !factor_normal_equations(&s.jm_work, m, n, damping, &mut s.a) {
                return None;
            }
            s.step[..n].copy_from_slice(&s.g[..n]);
            cholesky_substitute(&s.a, n, &mut s.step);
            Some(())
        };
        let mut predicted = 0.0;
        match solver {
            Solver::Auto | Solver::LevenbergMarquardt => {
                damped(self, lambda)?;
                predicted = 0.5
                    * (0..n)
                        .map(|c| self.step[c] * (lambda * self.step[c] + self.g[c]))
                        .sum::<Real>();
            }
            Solver::DampedLeastSquares { damping } => damped(self, damping * damping)?,
            Solver::AdaptiveDampedLeastSquares => {
                let e2: Real = self.e[..m].iter().map(|x| x * x).sum();
                damped(self, 0.5 * e2 + 1e-6)?;
            }
            Solver::JacobianTranspose => {
                // α = |g|² / |J g|²
                let g2: Real = self.g[..n].iter().map(|x| x * x).sum();
                self.scratch_rows[..m].iter_mut().for_each(|x| *x = 0.0);
                for c in 0..n {
                    let gc = self.g[c];
                    for r in 0..m {
                        self.scratch_rows[r] += self.jm_work[c * m + r] * gc;
                    }
                }
                let jg2: Real = self.scratch_rows[..m].iter().map(|x| x * x).sum();
                let alpha = if jg2 > 0.0 { g2 / jg2 } else { 0.0 };
                for c in 0..n {
                    self.step[c] = alpha * self.g[c];
                }
            }
            Solver::PseudoInverse | Solver::SelectivelyDamped => {
                jacobi_svd(
                    &self.jm_work,
                    m,
                    n,
                    &mut self.svd_w,
                    &mut self.svd_v,
                    &mut self.sigma,
                );
                let smax = self.sigma[..n].iter().fold(0.0, |a: Real, b| a.max(*b));
                self.step[..n].iter_mut().for_each(|x| *x = 0.0);
                let gamma_max = o.max_step.min(std::f64::consts::FRAC_PI_4);
                for i in 0..n {
                    let s = self.sigma[i];
                    if s <= 1e-9 * smax.max(1e-300) {
                        continue;
                    }
                    let wi = &self.svd_w[i * m..(i + 1) * m];
                    let vi = &self.svd_v[i * n..(i + 1) * n];
                    // u_iᵀ e with u_i = w_i / σ_i.
                    let alpha = dot(wi, &self.e[..m]) / s;
                    let mut scale = alpha / s;
                    if solver == Solver::SelectivelyDamped {
                        // N_i: how far u_i moves the effectors; M_i: how far v_i, scaled by 1/σ_i, moves them.
                        let mut big_n = 0.0;
                        for &(r0, len) in &self.groups {
                            big_n +=
                                (wi[r0..r0 + len].iter().map(|x| x * x).sum::<Real>()).sqrt() / s;
                        }
                        let mut big_m = 0.0;
                        for (j, vj) in vi.iter().enumerate() {
                            let cj = &self.jm_work[j * m..(j + 1) * m];
                            let rho: Real = self
                                .groups
                                .iter()
                                .map(|&(r0, len)| {
                                    cj[r0..r0 + len].iter().map(|x| x * x).sum::<Real>().sqrt()
                                })
                                .sum();
                            big_m += vj.abs() * rho;
                        }
                        big_m /= s;
                        let gamma = if big_m > 0.0 {
                            (big_n / big_m).min(1.0) * gamma_max
                        } else {
                            gamma_max
                        };
                        let largest = vi.iter().map(|x| (scale * x).abs()).fold(0.0, Real::max);
                        if largest > gamma {
                            scale *= gamma / largest;
                        }
                    }
                    for (j, vj) in vi.iter().enumerate() {
                        self.step[j] += scale * vj;
                    }
                }
            }
        }
        // Redundancy: pull towards the rest pose within the goals' null space
        // (once the goals are met, see `refine_towards_rest`).
        if let (Some(rest), true) = (&o.rest_pose, self.refining) {
            self.null_space_pull(rest, o.rest_weight);
        }
        // Cap the step.
        let largest = self.step[..n].iter().fold(0.0, |a: Real, b| a.max(b.abs()));
        if largest > o.max_step {
            let k = o.max_step / largest;
            self.step[..n].iter_mut().for_each(|x| *x *= k);
            predicted *= k;
        }
        if self.step[..n].iter().any(|x| !x.is_finite()) {
            return None;
        }
        Some(predicted)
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

/// `a = JᵀJ + damping·I` (J `m × n`, stored by columns), Cholesky-factored
/// in place; false if it is not positive definite.
fn factor_normal_equations(j: &[Real], m: usize, n: usize, damping: Real, a: &mut [Real]) -> bool {
    for r in 0..n {
        for c in 0..=r {
            let x: Real = j[r * m..(r + 1) * m]
                .iter()
                .zip(&j[c * m..(c + 1) * m])
                .map(|(p, q)| p * q)
                .sum();
            a[r * n + c] = x;
            a[c * n + r] = x;
        }
        a[r * n + r] += damping;
    }
    cholesky_factor(a, n)
}

/// Goal `g`'s error with its frame at `pose` (target minus pose: position,
/// then rotation vector, in world axes), and the squared norms of the parts
/// its mask constrains.
fn goal_error(g: &Goal, pose: &Pose) -> ([Real; 6], Real, Real) {
    let ep = g.target.translation - pose.translation;
    let er = g.target.rotation.mul_mat(&pose.rotation.transpose()).log();
    let err = [ep.0[0], ep.0[1], ep.0[2], er.0[0], er.0[1], er.0[2]];
    let (mut np, mut nr) = (0.0, 0.0);
    for (k, &x) in err.iter().enumerate() {
        if g.mask[k] {
            if k < 3 {
                np += x * x;
            } else {
                nr += x * x;
            }
        }
    }
    (err, np, nr)
}

/// Each goal names a frame of `m`, has a finite target and positive weight,
/// and a rotation matrix where it constrains rotation.
fn check_goals(m: &Model, goals: &[Goal], list: GoalList) -> Result<(), IkInputError> {
    for (goal, g) in goals.iter().enumerate() {
        if g.frame >= m.frames.len() {
            return Err(IkInputError::NoSuchFrame {
                list,
                goal,
                frame: g.frame,
            });
        }
        if !g.target.is_finite() || !g.weight.is_finite() || g.weight <= 0.0 {
            return Err(IkInputError::BadTarget { list, goal });
        }
        if g.constrains_rotation() && !is_rotation(&g.target.rotation) {
            return Err(IkInputError::NotARotation { list, goal });
        }
    }
    Ok(())
}

fn is_rotation(r: &crate::math::Mat3) -> bool {
    let should_be_identity = r.transpose().mul_mat(r);
    let det = r.col(0).dot(r.col(1).cross(r.col(2)));
    should_be_identity.max_abs_diff(&crate::math::Mat3::IDENTITY) < 1e-6 && (det - 1.0).abs() < 1e-6
}
