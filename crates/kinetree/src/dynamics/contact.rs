//! Simulation with contact: time stepping on velocities with impulses.
//!
//! Each step (semi-implicit Euler):
//! 1. find contacts at `q` (shapes within `margin` of touching count, so an
//!    approach is stopped at the surface instead of one step inside it: a
//!    speculative contact allows the closing speed `gap / dt` and no more);
//! 2. the free velocity `v* = v + dt M⁻¹ (τ - c)` (ABA) under gravity,
//!    pushes and joint damping;
//! 3. impulses `λ` with `v⁺ = v* + M⁻¹ Jᵀ λ` such that every contact's normal
//!    speed is at least its target (0, the restitution bounce `e·u`, or a
//!    slow push-out of the depth beyond `slop`), the normal impulse is
//!    non-negative and complementary to that speed, and the friction impulse
//!    lies in the Coulomb disc `|λ_t| ≤ μ λ_n` opposing the sliding.
//!    Joint limits are one-sided rows of the same kind. Solved by projected
//!    Gauss–Seidel on the Delassus matrix `A = J M⁻¹ Jᵀ`;
//! 4. `q ← q ⊕ dt v⁺`.
//!
//! Each Gauss–Seidel update minimises the kinetic energy of `v⁺` over one
//! impulse within its bounds, so without push-out and bounce the impulses
//! never add energy; the push-out adds at most `m g` times the depth beyond
//! `slop` that it removes.

use super::{aba, crba, mass_matrix_factor, mass_matrix_solve, DynamicsError};
use crate::collision::{
    detect_contacts, Contact, Detector, Geometry, GeometryError, Obstacle, Other,
};
use crate::data::Data;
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
    /// Each joint's viscous damping (`Joint::damping`).
    pub damping: bool,
    /// Gauss–Seidel sweeps at most, and the impulse change (N·s) that ends them.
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
            tolerance: 1e-10,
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
    /// The contact this row belongs to (None: a joint limit).
    contact: Option<usize>,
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
    detector: Detector,
    data: Data,
    contacts: Vec<Contact>,
    forces: Vec<ContactForce>,
    rows: Vec<Row>,
    jac: Vec<Real>,
    minv_jt: Vec<Real>,
    delassus: Vec<Real>,
    lambda: Vec<Real>,
    free_speed: Vec<Real>,
    tau: Vec<Real>,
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
            detector,
            data: Data::new(model),
            contacts: Vec::new(),
            forces: Vec::new(),
            rows: Vec::new(),
            jac: Vec::new(),
            minv_jt: Vec::new(),
            delassus: Vec::new(),
            lambda: Vec::new(),
            free_speed: Vec::new(),
            tau: z(),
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
        self.build_rows();
        let a = aba(model, &mut self.data, &self.q, &self.v, &self.tau, None)?;
        for ((free, v), a) in self.v_free.iter_mut().zip(&self.v).zip(a) {
            *free = v + dt * a;
        }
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
        if !(self.q.iter().chain(&self.v).all(|x| x.is_finite())) {
            return Err(DynamicsError::Diverged { t: self.t });
        }
        Ok(())
    }

    /// Pushes (`Jᵀ F`) and joint damping into `tau`, from the poses in `data`.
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
        if self.options.damping {
            for j in &model.joints[1..] {
                for k in j.idx_v..j.idx_v + j.nv {
                    if j.nv == 1 {
                        self.tau[k] -= j.damping * self.v[k];
                    }
                }
            }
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
            let model = self.model;
            // F · (J v), one column at a time.
            for &i in model.support(p.joint) {
                let j = &model.joints[i];
                let pose = &self.data.world_from_joint[i];
                for k in 0..j.nv {
                    let (lin, ang) = j.motion.world_column(pose, k);
                    let col = lin + ang.cross(point - pose.translation);
                    work += p.force.dot(col) * self.v[j.idx_v + k];
                }
            }
            self.push_work += work * dt;
        }
    }

    /// One normal row (and two friction rows) per contact, one row per joint at a limit.
    fn build_rows(&mut self) {
        let model = self.model;
        let o = self.options;
        let nv = model.nv;
        self.rows.clear();
        self.jac.clear();
        for (c_index, c) in self.contacts.iter().enumerate() {
            let (t1, t2) = tangents(c.normal);
            let ja = self.geometry.colliders[c.collider].joint;
            let jb = match c.other {
                Other::Collider(k) => Some(self.geometry.colliders[k].joint),
                Other::Obstacle(_) => None,
            };
            let dirs: &[Vec3] = if o.friction > 0.0 {
                &[c.normal, t1, t2]
            } else {
                &[c.normal]
            };
            let normal_row = self.rows.len();
            for (k, &d) in dirs.iter().enumerate() {
                let start = self.jac.len();
                self.jac.resize(start + nv, 0.0);
                let row = &mut self.jac[start..];
                point_row(model, &self.data, ja, c.point, d, 1.0, row);
                if let Some(jb) = jb {
                    point_row(model, &self.data, jb, c.point, d, -1.0, row);
                }
                let speed: Real = row.iter().zip(&self.v).map(|(a, b)| a * b).sum();
                let target = if k == 0 {
                    normal_target(&o, c.depth, -speed)
                } else {
                    0.0
                };
                self.rows.push(Row {
                    target,
                    friction_of: (k > 0).then_some(normal_row),
                    contact: Some(c_index),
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
                for (gap, sign) in [(self.q[iq] - lo, 1.0), (hi - self.q[iq], -1.0)] {
                    let reach = o.margin.max(self.v[iv].abs() * 2.0 * o.dt);
                    if !gap.is_finite() || gap > reach {
                        continue;
                    }
                    let start = self.jac.len();
                    self.jac.resize(start + nv, 0.0);
                    self.jac[start + iv] = sign;
                    let no_bounce = ContactOptions {
                        restitution: 0.0,
                        ..o
                    };
                    self.rows.push(Row {
                        target: normal_target(&no_bounce, -gap, -sign * self.v[iv]),
                        friction_of: None,
                        contact: None,
                    });
                }
            }
        }
    }

    /// Projected Gauss–Seidel on `A λ + J v* ≥ target`, then `v⁺ = v* + M⁻¹ Jᵀ λ`.
    fn solve_impulses(&mut self) -> Result<(), DynamicsError> {
        let model = self.model;
        let nv = model.nv;
        let m = self.rows.len();
        crba(model, &mut self.data, &self.q)?;
        mass_matrix_factor(model, &mut self.data)?;
        self.minv_jt.clear();
        self.minv_jt.extend_from_slice(&self.jac);
        for r in 0..m {
            mass_matrix_solve(model, &self.data, &mut self.minv_jt[r * nv..(r + 1) * nv])?;
        }
        self.delassus.resize(m * m, 0.0);
        self.free_speed.resize(m, 0.0);
        for r in 0..m {
            let jr = &self.jac[r * nv..(r + 1) * nv];
            self.free_speed[r] = dot(jr, &self.v_free);
            for c in r..m {
                let value = dot(jr, &self.minv_jt[c * nv..(c + 1) * nv]);
                self.delassus[r * m + c] = value;
                self.delassus[c * m + r] = value;
            }
        }
        self.lambda.clear();
        self.lambda.resize(m, 0.0);
        let a = &self.delassus;
        let lambda = &mut self.lambda;
        let speed = |lambda: &[Real], r: usize| -> Real {
            self.free_speed[r] + dot(&a[r * m..(r + 1) * m], lambda)
        };
        let mu = self.options.friction;
        for _ in 0..self.options.iterations {
            let mut change: Real = 0.0;
            let mut r = 0;
            while r < m {
                let row = self.rows[r];
                let friction = r + 2 < m && self.rows[r + 1].friction_of == Some(r);
                let d = a[r * m + r];
                if d > 1e-12 {
                    let new = (lambda[r] - (speed(lambda, r) - row.target) / d).max(0.0);
                    change = change.max((new - lambda[r]).abs());
                    lambda[r] = new;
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
                let (s1, s2) = (speed(lambda, t1), speed(lambda, t2));
                let (a11, a12, a22) = (a[t1 * m + t1], a[t1 * m + t2], a[t2 * m + t2]);
                let half = 0.5 * (a11 + a22);
                let largest = half + (0.25 * (a11 - a22) * (a11 - a22) + a12 * a12).sqrt();
                let (d1, d2) = if largest > 1e-12 {
                    (s1 / largest, s2 / largest)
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
                change = change
                    .max((n1 - lambda[t1]).abs())
                    .max((n2 - lambda[t2]).abs());
                lambda[t1] = n1;
                lambda[t2] = n2;
                r += 3;
            }
            if change <= self.options.tolerance {
                break;
            }
        }
        for (r, &l) in lambda.iter().enumerate() {
            if l != 0.0 {
                let y = &self.minv_jt[r * nv..(r + 1) * nv];
                self.v.iter_mut().zip(y).for_each(|(v, y)| *v += l * y);
            }
        }
        self.record_forces();
        Ok(())
    }

    fn record_forces(&mut self) {
        self.forces.clear();
        for c in &self.contacts {
            self.forces.push(ContactForce {
                contact: *c,
                force: Vec3::ZERO,
            });
        }
        let dt = self.options.dt;
        for (r, row) in self.rows.iter().enumerate() {
            let Some(ci) = row.contact else { continue };
            let c = &self.contacts[ci];
            let (t1, t2) = tangents(c.normal);
            let dir = match row.friction_of {
                None => c.normal,
                Some(n) if r == n + 1 => t1,
                Some(_) => t2,
            };
            self.forces[ci].force += dir.scale(self.lambda[r] / dt);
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

/// Adds `sign · dᵀ J_p` (the row of `d · ṗ` for a point `p` on `joint`'s body) to `row`.
fn point_row(
    model: &Model,
    data: &Data,
    joint: JointId,
    p: Vec3,
    d: Vec3,
    sign: Real,
    row: &mut [Real],
) {
    for &i in model.support(joint) {
        let j = &model.joints[i];
        let pose = &data.world_from_joint[i];
        let arm = p - pose.translation;
        for k in 0..j.nv {
            let (lin, ang) = j.motion.world_column(pose, k);
            row[j.idx_v + k] += sign * (d.dot(lin) + d.dot(ang.cross(arm)));
        }
    }
}

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Two unit vectors completing `n` to a right-handed frame.
fn tangents(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.0[0].abs() < 0.6 { Vec3::X } else { Vec3::Y };
    let t1 = helper.cross(n).normalized().unwrap_or(Vec3::Y);
    (t1, n.cross(t1))
}
