//! Simulation with contact: time stepping on velocities with impulses.
//!
//! Each step (semi-implicit Euler):
//! 1. find contacts at `q` (shapes within `margin` of touching count, so an
//!    approach is stopped at the surface instead of one step inside it: a
//!    speculative contact allows the closing speed `gap / dt` and no more);
//! 2. the free velocity `v* = v + dt M̃⁻¹ (τ - c - B v)` under gravity and
//!    pushes, with joint damping `B` taken implicitly (`M̃ = M + dt B`, as
//!    MuJoCo does), so that light bodies on damped joints stay stable; ABA
//!    when nothing is damped or constrained;
//! 3. impulses `λ` with `v⁺ = v* + M⁻¹ Jᵀ λ` such that every contact's normal
//!    speed is at least its target (0, the restitution bounce `e·u`, or a
//!    slow push-out of the depth beyond `slop`), the normal impulse is
//!    non-negative and complementary to that speed, and the friction impulse
//!    lies in the Coulomb disc `|λ_t| ≤ μ λ_n` opposing the sliding.
//!    Joint limits are one-sided rows of the same kind. Solved by projected
//!    Gauss–Seidel on `A = J M̃⁻¹ Jᵀ`, worked in velocity space with the
//!    tree-sparse factor of `M̃`, warm-started from the last step's impulses;
//! 4. `q ← q ⊕ dt v⁺`.
//!
//! Each Gauss–Seidel update minimises the kinetic energy of `v⁺` over one
//! impulse within its bounds, so without push-out and bounce the impulses
//! never add energy; the push-out adds at most `m g` times the depth beyond
//! `slop` that it removes.

use super::{aba, crba, mass_matrix_factor, mass_matrix_solve, nonlinear_effects, DynamicsError};
use crate::collision::{
    detect_contacts, Contact, Detector, Geometry, GeometryError, Obstacle, Other,
};
use crate::data::Data;
use crate::kinematics::for_each_point_column;
use crate::kinematics::forward_kinematics;
use crate::math::{DimError, Real, Vec3};
use crate::model::{configuration, JointId, Model};

/// How contacts and steps behave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactOptions {
    /// Time step (s).
    pub dt: Real,
    /// Coulomb friction coefficient μ (≥ 0).
    pub friction: Real,
    /// Coefficient of restitution e in [0, 1]: the ratio of separating to
    /// approaching normal speed at an impact.
    pub restitution: Real,
    /// Impacts slower than this (m/s) do not bounce, so that resting contacts rest.
    pub bounce_velocity: Real,
    /// Penetration (m) left alone; deeper is pushed out.
    pub slop: Real,
    /// Fraction of the depth beyond `slop` removed per step.
    pub correction: Real,
    /// Gaps (m) below which a pair is a (speculative) contact.
    pub margin: Real,
    /// Test the model's links against each other.
    pub self_collision: bool,
    /// Joint position limits as one-sided constraints.
    pub joint_limits: bool,
    /// Each joint's viscous damping (`Joint::damping`, on every entry of
    /// `v` of the joint but a floating base's), taken implicitly.
    pub damping: bool,
    /// Gauss–Seidel sweeps at most, and the impulse change (relative to the
    /// largest impulse) that ends them.
    pub iterations: usize,
    pub tolerance: Real,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            dt: 1e-3,
            friction: 0.8,
            restitution: 0.0,
            bounce_velocity: 0.2,
            slop: 5e-4,
            correction: 0.2,
            margin: 0.02,
            self_collision: false,
            joint_limits: true,
            damping: true,
            iterations: 100,
            tolerance: 1e-5,
        }
    }
}

impl ContactOptions {
    fn check(&self) -> Result<(), GeometryError> {
        let o = self;
        if !(o.dt.is_finite() && o.dt > 0.0) {
            return Err(GeometryError(format!(
                "the time step must be finite and positive, got {}",
                o.dt
            )));
        }
        for (what, v, lo, hi) in [
            ("the friction coefficient", o.friction, 0.0, Real::INFINITY),
            ("the restitution", o.restitution, 0.0, 1.0),
            (
                "the bounce velocity",
                o.bounce_velocity,
                0.0,
                Real::INFINITY,
            ),
            ("the slop", o.slop, 0.0, Real::INFINITY),
            ("the correction", o.correction, 0.0, 1.0),
            ("the margin", o.margin, 0.0, Real::INFINITY),
            ("the tolerance", o.tolerance, 0.0, Real::INFINITY),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(GeometryError(format!(
                    "{what} must be finite and within [{lo}, {hi}], got {v}"
                )));
            }
        }
        Ok(())
    }
}

/// A force (N, world axes) on a point of a body (in the joint's frame), from `start` to `end` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    pub joint: JointId,
    pub point: Vec3,
    pub force: Vec3,
    pub start: Real,
    pub end: Real,
}

/// A contact of the last step and the force (N, world axes) it exerted on `collider`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    pub contact: Contact,
    pub force: Vec3,
}

/// One constraint row: `J v⁺ ≥ target` with `λ ≥ 0`, or a friction row.
#[derive(Clone, Copy, Debug)]
struct Row {
    target: Real,
    /// Friction rows follow their normal row: Some(index of the normal row).
    friction_of: Option<usize>,
    /// What the row holds: a contact's index, or a joint limit.
    source: Source,
    /// Its entries of `v` that can be non-zero: `paths[path.0..path.1]`,
    /// ascending, closed under `Model::dof_parent` (the supports of its bodies).
    path: (usize, usize),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    Contact(usize),
    /// The entry of `v` and the side (+1 lower, -1 upper).
    Limit(usize, i8),
}

/// An impulse of the last step, kept to start the next step's solve from.
#[derive(Clone, Copy, Debug)]
enum Previous {
    Contact {
        collider: usize,
        other: Other,
        point: Vec3,
        impulse: Vec3,
    },
    Limit(usize, i8, Real),
}

/// A running simulation with contacts: state, shapes, obstacles and the
/// scratch to step without allocating once the contact count has peaked.
pub struct ContactSimulation<'m> {
    pub model: &'m Model,
    pub geometry: Geometry,
    pub obstacles: Vec<Obstacle>,
    pub options: ContactOptions,
    pub pushes: Vec<Push>,
    pub t: Real,
    pub steps: u64,
    pub q: Vec<Real>,
    pub v: Vec<Real>,
    /// Work (J) the pushes have done so far.
    pub push_work: Real,
    /// Gauss–Seidel sweeps of the last step (0 without constraints).
    pub sweeps: usize,
    detector: Detector,
    data: Data,
    contacts: Vec<Contact>,
    forces: Vec<ContactForce>,
    rows: Vec<Row>,
    paths: Vec<usize>,
    previous: Vec<Previous>,
    jac: Vec<Real>,
    /// `Z = D^(-1/2) L⁻ᵀ Jᵀ`, row by row (nv each).
    minv_jt: Vec<Real>,
    diagonal: Vec<Real>,
    coupling: Vec<Real>,
    /// `D^(-1/2)` of the factor, per entry of `v`.
    inv_sqrt_d: Vec<Real>,
    ends: Vec<usize>,
    lambda: Vec<Real>,
    free_speed: Vec<Real>,
    tau: Vec<Real>,
    /// `B`, the damping per entry of `v`, and whether any is non-zero.
    damping: Vec<Real>,
    damped: bool,
    v_free: Vec<Real>,
    step: Vec<Real>,
    q_next: Vec<Real>,
}

impl<'m> ContactSimulation<'m> {
    /// Starts at `(q0, v0)` at time 0, after checking every input.
    pub fn new(
        model: &'m Model,
        geometry: Geometry,
        obstacles: Vec<Obstacle>,
        options: ContactOptions,
        q0: Vec<Real>,
        v0: Vec<Real>,
    ) -> Result<Self, GeometryError> {
        options.check()?;
        geometry.check(model)?;
        let dim = |e: DimError| GeometryError(e.to_string());
        model.check_q(&q0).map_err(dim)?;
        model.check_v("v0", &v0).map_err(dim)?;
        if !q0.iter().chain(&v0).all(|x| x.is_finite()) {
            return Err(GeometryError("q0 and v0 must be finite".into()));
        }
        for (k, o) in obstacles.iter().enumerate() {
            let ok = match o {
                Obstacle::Plane { normal, offset } => {
                    (normal.norm() - 1.0).abs() < 1e-9 && offset.is_finite()
                }
                Obstacle::Box { pose, half_extents } => {
                    pose.translation.is_finite()
                        && pose.rotation.is_finite()
                        && half_extents.0.iter().all(|h| h.is_finite() && *h > 0.0)
                }
            };
            if !ok {
                return Err(GeometryError(format!(
                    "obstacle {k}: a plane needs a unit normal and a finite offset, a box a finite pose and positive half extents"
                )));
            }
        }
        let detector = Detector::new(model, &geometry, options.self_collision);
        let mut damping = vec![0.0; model.nv];
        if options.damping {
            for j in &model.joints[1..] {
                if j.kind != crate::model::JointKind::Floating && j.damping.is_finite() {
                    damping[j.idx_v..j.idx_v + j.nv]
                        .iter_mut()
                        .for_each(|b| *b = j.damping.max(0.0));
                }
            }
        }
        let damped = damping.iter().any(|b| *b > 0.0);
        let z = || vec![0.0; model.nv];
        Ok(ContactSimulation {
            model,
            geometry,
            obstacles,
            options,
            pushes: Vec::new(),
            t: 0.0,
            steps: 0,
            q: q0,
            v: v0,
            push_work: 0.0,
            sweeps: 0,
            detector,
            data: Data::new(model),
            contacts: Vec::new(),
            forces: Vec::new(),
            rows: Vec::new(),
            paths: Vec::new(),
            previous: Vec::new(),
            jac: Vec::new(),
            minv_jt: Vec::new(),
            diagonal: Vec::new(),
            coupling: Vec::new(),
            inv_sqrt_d: vec![0.0; model.nv],
            ends: Vec::new(),
            lambda: Vec::new(),
            free_speed: Vec::new(),
            tau: z(),
            damping,
            damped,
            v_free: z(),
            step: z(),
            q_next: vec![0.0; model.nq],
        })
    }

    /// Adds a push after checking it.
    pub fn add_push(&mut self, push: Push) -> Result<(), GeometryError> {
        if push.joint == 0 || push.joint >= self.model.njoints() {
            return Err(GeometryError(format!(
                "a push needs a moving joint, got joint {}",
                push.joint
            )));
        }
        if !(push.point.is_finite()
            && push.force.is_finite()
            && push.start.is_finite()
            && push.end.is_finite()
            && push.start <= push.end)
        {
            return Err(GeometryError(
                "a push needs a finite point and force and a time interval start ≤ end".into(),
            ));
        }
        self.pushes.push(push);
        Ok(())
    }

    /// Leaves out the self-collision pairs that overlap at the current `q`.
    pub fn drop_overlapping_pairs(&mut self) -> Result<(), DimError> {
        forward_kinematics(self.model, &mut self.data, &self.q)?;
        self.detector.drop_overlapping(&self.data, &self.geometry);
        Ok(())
    }

    /// The self-collision pairs tested.
    pub fn pair_count(&self) -> usize {
        self.detector.pairs.len()
    }

    /// The contacts of the last step with their forces.
    pub fn contacts(&self) -> &[ContactForce] {
        &self.forces
    }

    /// The workspace, e.g. to evaluate the poses of the current state.
    pub fn data(&mut self) -> &mut Data {
        &mut self.data
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&mut self) -> Result<Real, DimError> {
        super::kinetic_energy(self.model, &mut self.data, &self.q, &self.v)
    }

    /// Kinetic plus potential energy (J).
    pub fn energy(&mut self) -> Result<Real, DimError> {
        let ke = super::kinetic_energy(self.model, &mut self.data, &self.q, &self.v)?;
        let pe = super::potential_energy(self.model, &mut self.data, &self.q)?;
        Ok(ke + pe)
    }

    /// Advances by `options.dt`.
    pub fn step(&mut self) -> Result<(), DynamicsError> {
        let model = self.model;
        let o = self.options;
        let dt = o.dt;
        let nv = model.nv;
        forward_kinematics(model, &mut self.data, &self.q)?;
        detect_contacts(
            &mut self.detector,
            &self.data,
            &self.geometry,
            &self.obstacles,
            o.margin,
            &mut self.contacts,
        );
        self.applied_torque();
        if self.contacts.is_empty() && !self.damped && !self.near_limit() {
            let a = aba(model, &mut self.data, &self.q, &self.v, &self.tau, None)?;
            for ((free, v), a) in self.v_free.iter_mut().zip(&self.v).zip(a) {
                *free = v + dt * a;
            }
        } else {
            // The impulses need M̃'s factor: with it, M̃⁻¹ (τ - c - B v) is cheaper than ABA.
            crba(model, &mut self.data, &self.q)?;
            for (k, b) in self.damping.iter().enumerate() {
                self.data.mass_matrix[k * nv + k] += dt * b;
            }
            mass_matrix_factor(model, &mut self.data)?;
            let c = nonlinear_effects(model, &mut self.data, &self.q, &self.v)?;
            for ((free, tau), c) in self.v_free.iter_mut().zip(&self.tau).zip(c) {
                *free = tau - c;
            }
            mass_matrix_solve(model, &self.data, &mut self.v_free)?;
            for (free, v) in self.v_free.iter_mut().zip(&self.v) {
                *free = v + dt * *free;
            }
        }
        self.build_rows();
        self.v.copy_from_slice(&self.v_free);
        if !self.rows.is_empty() {
            self.solve_impulses()?;
        }
        self.record_push_work();
        for i in 0..nv {
            self.step[i] = dt * self.v[i];
        }
        configuration::integrate(model, &self.q, &self.step, &mut self.q_next)?;
        std::mem::swap(&mut self.q, &mut self.q_next);
        self.steps += 1;
        self.t = self.steps as Real * dt;
        // 1e5 m/s or rad/s is no motion a body makes: the step has blown up
        // (said now, before the next factorization fails on its numbers).
        if !(self.q.iter().all(|x| x.is_finite()) && self.v.iter().all(|x| x.abs() < 1e5)) {
            return Err(DynamicsError::Diverged { t: self.t });
        }
        Ok(())
    }

    /// Pushes (`Jᵀ F`) and the damping torque `-B v` into `tau`, from the poses in `data`.
    fn applied_torque(&mut self) {
        let model = self.model;
        self.tau.iter_mut().for_each(|x| *x = 0.0);
        for p in &self.pushes {
            if self.t < p.start || self.t >= p.end {
                continue;
            }
            let point = self.data.world_from_joint[p.joint].transform_point(p.point);
            point_row(
                model,
                &self.data,
                p.joint,
                point,
                p.force,
                1.0,
                &mut self.tau,
            );
        }
        for (t, (b, v)) in self.tau.iter_mut().zip(self.damping.iter().zip(&self.v)) {
            *t -= b * v;
        }
    }

    fn record_push_work(&mut self) {
        let dt = self.options.dt;
        for p in &self.pushes {
            if self.t < p.start || self.t >= p.end {
                continue;
            }
            let point = self.data.world_from_joint[p.joint].transform_point(p.point);
            let mut work = 0.0;
            // F · (J v), one column at a time.
            for_each_point_column(self.model, &self.data, p.joint, point, |iv, col, _| {
                work += p.force.dot(col) * self.v[iv];
            });
            self.push_work += work * dt;
        }
    }

    /// How close to a limit a joint gets a row: the margin, or twice what it
    /// can travel in a step.
    fn limit_reach(&self, iv: usize) -> Real {
        let o = &self.options;
        o.margin.max(self.v[iv].abs() * 2.0 * o.dt)
    }

    /// Whether a joint limit row may be needed this step.
    fn near_limit(&self) -> bool {
        let model = self.model;
        let o = &self.options;
        o.joint_limits
            && model.joints[1..].iter().any(|j| {
                if j.nv != 1 || j.nq != 1 {
                    return false;
                }
                let (iq, iv) = (j.idx_q, j.idx_v);
                let reach = self.limit_reach(iv);
                self.q[iq] - model.lower[iq] <= reach || model.upper[iq] - self.q[iq] <= reach
            })
    }

    /// One normal row (and two friction rows) per contact, one row per joint at a limit.
    fn build_rows(&mut self) {
        let model = self.model;
        let o = self.options;
        let nv = model.nv;
        self.rows.clear();
        self.jac.clear();
        self.paths.clear();
        for (c_index, c) in self.contacts.iter().enumerate() {
            let (t1, t2) = tangents(c.normal);
            let ja = self.geometry.colliders[c.collider].joint;
            let jb = match c.other {
                Other::Collider(k) => Some(self.geometry.colliders[k].joint),
                Other::Obstacle(_) => None,
            };
            let start = self.paths.len();
            push_support(model, ja, &mut self.paths);
            // One body's support is already ascending; two are merged.
            if let Some(jb) = jb {
                push_support(model, jb, &mut self.paths);
                self.paths[start..].sort_unstable();
                self.paths.dedup_from(start);
            }
            let end = self.paths.len();
            let path = (start, end);
            let frictionless = match c.other {
                Other::Collider(k) => {
                    self.geometry.colliders[k].frictionless
                        && self.geometry.colliders[c.collider].frictionless
                }
                Other::Obstacle(_) => false,
            };
            let dirs: &[Vec3] = if o.friction > 0.0 && !frictionless {
                &[c.normal, t1, t2]
            } else {
                &[c.normal]
            };
            let normal_row = self.rows.len();
            let jac_start = self.jac.len();
            self.jac.resize(jac_start + dirs.len() * nv, 0.0);
            let block = &mut self.jac[jac_start..];
            point_rows(model, &self.data, ja, c.point, dirs, 1.0, block);
            if let Some(jb) = jb {
                point_rows(model, &self.data, jb, c.point, dirs, -1.0, block);
            }
            let on_path = &self.paths[path.0..path.1];
            let normal = &block[..nv];
            // A gap that twice the free closing speed cannot close this step
            // is left out of the solve.
            let closing = -sparse_dot(normal, &self.v_free, on_path);
            if c.depth < 0.0 && -c.depth > 2.0 * o.dt * closing.max(0.0) + 1e-4 {
                self.jac.truncate(jac_start);
                self.paths.truncate(path.0);
                continue;
            }
            let target = normal_target(&o, c.depth, -sparse_dot(normal, &self.v, on_path));
            for k in 0..dirs.len() {
                self.rows.push(Row {
                    target: if k == 0 { target } else { 0.0 },
                    friction_of: (k > 0).then_some(normal_row),
                    source: Source::Contact(c_index),
                    path,
                });
            }
        }
        if o.joint_limits {
            for j in &model.joints[1..] {
                if j.nv != 1 || j.nq != 1 {
                    continue;
                }
                let (iq, iv) = (j.idx_q, j.idx_v);
                let (lo, hi) = (model.lower[iq], model.upper[iq]);
                for (gap, sign) in [(self.q[iq] - lo, 1i8), (hi - self.q[iq], -1)] {
                    let reach = self.limit_reach(iv);
                    if !gap.is_finite() || gap > reach {
                        continue;
                    }
                    let start = self.jac.len();
                    self.jac.resize(start + nv, 0.0);
                    self.jac[start + iv] = Real::from(sign);
                    let path_start = self.paths.len();
                    let mut k = iv;
                    while k != usize::MAX {
                        self.paths.push(k);
                        k = model.dof_parent[k];
                    }
                    self.paths[path_start..].reverse();
                    let no_bounce = ContactOptions {
                        restitution: 0.0,
                        ..o
                    };
                    self.rows.push(Row {
                        target: normal_target(&no_bounce, -gap, -Real::from(sign) * self.v[iv]),
                        friction_of: None,
                        source: Source::Limit(iv, sign),
                        path: (path_start, self.paths.len()),
                    });
                }
            }
        }
    }

    /// The impulses of the last step where the same contact (same pair,
    /// within 2 cm) or limit is active again: Gauss–Seidel then starts near
    /// its answer, which a resting contact barely changes.
    fn warm_start(&mut self) {
        let mu = self.options.friction;
        let m = self.rows.len();
        let mut r = 0;
        while r < m {
            let row = self.rows[r];
            let has_friction = r + 2 < m && self.rows[r + 1].friction_of == Some(r);
            match row.source {
                Source::Contact(ci) => {
                    let c = &self.contacts[ci];
                    let mut best: Option<(Real, Vec3)> = None;
                    for p in &self.previous {
                        if let Previous::Contact {
                            collider,
                            other,
                            point,
                            impulse,
                        } = *p
                        {
                            let d = (point - c.point).norm();
                            if collider == c.collider
                                && other == c.other
                                && d < 0.02
                                && best.is_none_or(|(bd, _)| d < bd)
                            {
                                best = Some((d, impulse));
                            }
                        }
                    }
                    let impulse = best.map_or(Vec3::ZERO, |(_, i)| i);
                    let n = impulse.dot(c.normal).max(0.0);
                    self.lambda[r] = n;
                    if has_friction {
                        let (t1, t2) = tangents(c.normal);
                        let (mut a, mut b) = (impulse.dot(t1), impulse.dot(t2));
                        let norm = (a * a + b * b).sqrt();
                        if norm > mu * n {
                            let k = if norm > 0.0 { mu * n / norm } else { 0.0 };
                            a *= k;
                            b *= k;
                        }
                        self.lambda[r + 1] = a;
                        self.lambda[r + 2] = b;
                    }
                }
                Source::Limit(dof, sign) => {
                    self.lambda[r] = self
                        .previous
                        .iter()
                        .find_map(|p| match *p {
                            Previous::Limit(d, s, l) if d == dof && s == sign => Some(l),
                            _ => None,
                        })
                        .unwrap_or(0.0);
                }
            }
            r += if has_friction { 3 } else { 1 };
        }
    }

    /// Projected Gauss–Seidel on `A λ + J v* ≥ target`, then `v⁺ = v* + M⁻¹ Jᵀ λ`
    /// (`M` factored by `step`).
    ///
    /// With `M = Lᵀ D L` (the tree-sparse factor), `A = Zᵀ D⁻¹ Z` where
    /// `Z = L⁻ᵀ Jᵀ`; a row's column of `Z` stays on its path (the supports of
    /// its bodies), so `A` costs the overlap of two paths per entry.
    fn solve_impulses(&mut self) -> Result<(), DynamicsError> {
        let model = self.model;
        let nv = model.nv;
        let m = self.rows.len();
        let factor = &self.data.dynamics.mass_factor;
        let parent = &model.dof_parent;
        // Z, row by row, in place of a copy of J.
        self.minv_jt.clear();
        self.minv_jt.extend_from_slice(&self.jac);
        for (k, x) in self.inv_sqrt_d.iter_mut().enumerate() {
            *x = 1.0 / factor[k * nv + k].sqrt();
        }
        for (r, row) in self.rows.iter().enumerate() {
            let z = &mut self.minv_jt[r * nv..(r + 1) * nv];
            let path = &self.paths[row.path.0..row.path.1];
            // L is zero between DOFs that are not ancestor and descendant,
            // so the ancestors of path[idx] may be taken as all of path[..idx].
            for (idx, &k) in path.iter().enumerate().rev() {
                let zk = z[k];
                if zk == 0.0 {
                    continue;
                }
                let lk = &factor[k * nv..(k + 1) * nv];
                for &i in &path[..idx] {
                    z[i] -= lk[i] * zk;
                }
            }
            // Scaled by D^(-1/2), so that A is a plain product of two rows.
            for &k in path {
                z[k] *= self.inv_sqrt_d[k];
            }
        }
        // Each row's extent, |z_r|² (A's diagonal) and, for friction pairs,
        // the coupling of the two tangents.
        self.free_speed.resize(m, 0.0);
        self.diagonal.resize(m, 0.0);
        self.coupling.resize(m, 0.0);
        self.ends.resize(m, 0);
        for r in 0..m {
            let path = &self.paths[self.rows[r].path.0..self.rows[r].path.1];
            let end = path.last().map_or(0, |&k| k + 1);
            self.ends[r] = end;
            let zr = &self.minv_jt[r * nv..r * nv + end];
            self.free_speed[r] = sparse_dot(&self.jac[r * nv..(r + 1) * nv], &self.v_free, path);
            self.diagonal[r] = dot(zr, zr);
            if self.rows[r].friction_of.is_some_and(|n| n + 1 == r) {
                self.coupling[r] = dot(zr, &self.minv_jt[(r + 1) * nv..(r + 1) * nv + end]);
            }
        }
        self.lambda.clear();
        self.lambda.resize(m, 0.0);
        self.warm_start();
        self.gauss_seidel();
        // v⁺ = v* + L⁻¹ D^(-1/2) Z λ (Z already holds one D^(-1/2));
        // Gauss–Seidel left Z λ in `step`.
        let factor = &self.data.dynamics.mass_factor;
        for k in 0..nv {
            self.step[k] *= self.inv_sqrt_d[k];
            let mut i = parent[k];
            let mut x = self.step[k];
            while i != usize::MAX {
                x -= factor[k * nv + i] * self.step[i];
                i = parent[i];
            }
            self.step[k] = x;
            self.v[k] += x;
        }
        self.record_forces();
        Ok(())
    }

    /// Sweeps until no impulse changes by more than the tolerance (relative
    /// to the largest impulse) or the sweeps run out. It works in velocity
    /// space: `u = Z λ` (in `step`) is kept up to date, so a row's speed is
    /// `J v* + z_r · u`, a product over its path instead of over all rows.
    fn gauss_seidel(&mut self) {
        let m = self.rows.len();
        let nv = self.model.nv;
        let z = &self.minv_jt;
        let u = &mut self.step;
        u.iter_mut().for_each(|x| *x = 0.0);
        for r in 0..m {
            let l = self.lambda[r];
            if l != 0.0 {
                axpy(l, &z[r * nv..r * nv + self.ends[r]], u);
            }
        }
        let lambda = &mut self.lambda;
        let mu = self.options.friction;
        self.sweeps = 0;
        for _ in 0..self.options.iterations {
            self.sweeps += 1;
            let mut change: Real = 0.0;
            let mut largest: Real = 0.0;
            let mut r = 0;
            while r < m {
                let friction = r + 2 < m && self.rows[r + 1].friction_of == Some(r);
                let end = self.ends[r];
                let zr = &z[r * nv..r * nv + end];
                let d = self.diagonal[r];
                if d > 1e-12 {
                    let speed = self.free_speed[r] + dot(zr, &u[..end]);
                    let new = (lambda[r] - (speed - self.rows[r].target) / d).max(0.0);
                    let delta = new - lambda[r];
                    if delta != 0.0 {
                        axpy(delta, zr, u);
                        lambda[r] = new;
                    }
                    change = change.max(delta.abs());
                    largest = largest.max(new);
                }
                if !friction {
                    r += 1;
                    continue;
                }
                // The two tangent impulses together: a projected gradient step
                // of length 1 / (the block's largest eigenvalue) into the disc.
                // A scalar step makes the fixed point oppose the slip exactly
                // (a full 2 × 2 solve skews it on anisotropic blocks), and it
                // never raises the energy.
                let (t1, t2) = (r + 1, r + 2);
                let (z1, z2) = (&z[t1 * nv..t1 * nv + end], &z[t2 * nv..t2 * nv + end]);
                let s1 = self.free_speed[t1] + dot(z1, &u[..end]);
                let s2 = self.free_speed[t2] + dot(z2, &u[..end]);
                let (a11, a12, a22) = (self.diagonal[t1], self.coupling[t1], self.diagonal[t2]);
                let half = 0.5 * (a11 + a22);
                let top = half + (0.25 * (a11 - a22) * (a11 - a22) + a12 * a12).sqrt();
                let (d1, d2) = if top > 1e-12 {
                    (s1 / top, s2 / top)
                } else {
                    (0.0, 0.0)
                };
                let (mut n1, mut n2) = (lambda[t1] - d1, lambda[t2] - d2);
                let limit = mu * lambda[r];
                let norm = (n1 * n1 + n2 * n2).sqrt();
                if norm > limit {
                    let k = if norm > 0.0 { limit / norm } else { 0.0 };
                    n1 *= k;
                    n2 *= k;
                }
                let (e1, e2) = (n1 - lambda[t1], n2 - lambda[t2]);
                if e1 != 0.0 {
                    axpy(e1, z1, u);
                }
                if e2 != 0.0 {
                    axpy(e2, z2, u);
                }
                change = change.max(e1.abs()).max(e2.abs());
                lambda[t1] = n1;
                lambda[t2] = n2;
                r += 3;
            }
            if change <= self.options.tolerance * largest.max(1e-12) {
                break;
            }
        }
    }

    fn record_forces(&mut self) {
        self.forces.clear();
        for c in &self.contacts {
            self.forces.push(ContactForce {
                contact: *c,
                force: Vec3::ZERO,
            });
        }
        self.previous.clear();
        let dt = self.options.dt;
        for (r, row) in self.rows.iter().enumerate() {
            match row.source {
                Source::Contact(ci) => {
                    let c = &self.contacts[ci];
                    let (t1, t2) = tangents(c.normal);
                    let dir = match row.friction_of {
                        None => c.normal,
                        Some(n) if r == n + 1 => t1,
                        Some(_) => t2,
                    };
                    self.forces[ci].force += dir.scale(self.lambda[r] / dt);
                }
                Source::Limit(dof, sign) => {
                    self.previous
                        .push(Previous::Limit(dof, sign, self.lambda[r]))
                }
            }
        }
        for f in &self.forces {
            self.previous.push(Previous::Contact {
                collider: f.contact.collider,
                other: f.contact.other,
                point: f.contact.point,
                impulse: f.force.scale(dt),
            });
        }
    }
}

/// The lowest normal speed allowed after the step: close a gap no faster
/// than it can be closed in one step, bounce fast impacts, push out slowly.
fn normal_target(o: &ContactOptions, depth: Real, approach: Real) -> Real {
    let mut target = if depth < 0.0 {
        depth / o.dt
    } else if depth > o.slop {
        o.correction * (depth - o.slop) / o.dt
    } else {
        0.0
    };
    if o.restitution > 0.0 && approach > o.bounce_velocity && approach * o.dt >= -depth {
        target = target.max(o.restitution * approach);
    }
    target
}

/// Adds `sign · dᵀ J_p` (the row of `d · ṗ` for a point `p` on `joint`'s
/// body) to `row`.
fn point_row(
    model: &Model,
    data: &Data,
    joint: JointId,
    p: Vec3,
    d: Vec3,
    sign: Real,
    row: &mut [Real],
) {
    point_rows(model, data, joint, p, &[d], sign, row);
}

/// [`point_row`] for several directions at once, into consecutive rows of `nv`.
fn point_rows(
    model: &Model,
    data: &Data,
    joint: JointId,
    p: Vec3,
    dirs: &[Vec3],
    sign: Real,
    rows: &mut [Real],
) {
    let nv = model.nv;
    for_each_point_column(model, data, joint, p, |iv, column, _| {
        for (r, d) in dirs.iter().enumerate() {
            rows[r * nv + iv] += sign * d.dot(column);
        }
    });
}

fn sparse_dot(a: &[Real], b: &[Real], path: &[usize]) -> Real {
    path.iter().map(|&k| a[k] * b[k]).sum()
}

/// Removing the repeats of a sorted tail of a vector.
trait DedupFrom {
    fn dedup_from(&mut self, start: usize);
}

impl DedupFrom for Vec<usize> {
    fn dedup_from(&mut self, start: usize) {
        let mut end = start;
        for k in start..self.len() {
            if k == start || self[k] != self[end - 1] {
                self[end] = self[k];
                end += 1;
            }
        }
        self.truncate(end);
    }
}

/// Appends the entries of `v` that move `joint`'s body.
fn push_support(model: &Model, joint: JointId, out: &mut Vec<usize>) {
    for &i in model.support(joint) {
        let j = &model.joints[i];
        out.extend(j.idx_v..j.idx_v + j.nv);
    }
}

/// `y[..x.len()] += a x`.
fn axpy(a: Real, x: &[Real], y: &mut [Real]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
}

/// A dot product with four running sums: a plain sum waits on each addition.
fn dot(a: &[Real], b: &[Real]) -> Real {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: Real = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Two unit vectors completing `n` to a right-handed frame.
fn tangents(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.0[0].abs() < 0.6 { Vec3::X } else { Vec3::Y };
    let t1 = helper.cross(n).normalized().unwrap_or(Vec3::Y);
    (t1, n.cross(t1))
}
