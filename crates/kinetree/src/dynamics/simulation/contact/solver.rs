//! Projected Gauss–Seidel on the rows of a step, in velocity space with
//! the tree-sparse factor of the mass matrix.

use super::{ContactForce, ContactStage, Previous, Source};
use crate::dynamics::simulation::Core;
use crate::dynamics::DynamicsError;
use crate::math::{Real, Vec3};

use super::rows::tangents;

/// Warm-start impulses are taken from the last step's contact between the
/// same pair within this distance (m).
const WARM_START_DISTANCE: Real = 0.02;

/// A row whose `A` diagonal is below this has no effect on the velocities.
const NEGLIGIBLE_DIAGONAL: Real = 1e-12;

impl ContactStage {
    /// The impulses of the last step where the same contact (same pair,
    /// within [`WARM_START_DISTANCE`]), limit or joint friction is active
    /// again: Gauss–Seidel then starts near its answer, which a resting
    /// contact barely changes.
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
                                && d < WARM_START_DISTANCE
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
                Source::JointFriction(dof, bound) => {
                    self.lambda[r] = self
                        .previous
                        .iter()
                        .find_map(|p| match *p {
                            Previous::JointFriction(d, l) if d == dof => {
                                Some(l.clamp(-bound, bound))
                            }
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
    pub(super) fn solve_impulses(&mut self, core: &mut Core) -> Result<(), DynamicsError> {
        let model = core.model;
        let nv = model.nv;
        let m = self.rows.len();
        let factor = &core.data.dynamics.mass_factor;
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
        self.gauss_seidel(nv);
        // v⁺ = v* + L⁻¹ D^(-1/2) Z λ (Z already holds one D^(-1/2));
        // Gauss–Seidel left Z λ in `step`.
        let factor = &core.data.dynamics.mass_factor;
        for k in 0..nv {
            self.step[k] *= self.inv_sqrt_d[k];
            let mut i = parent[k];
            let mut x = self.step[k];
            while i != usize::MAX {
                x -= factor[k * nv + i] * self.step[i];
                i = parent[i];
            }
            self.step[k] = x;
            core.v[k] += x;
        }
        self.record_forces(core.options.dt);
        Ok(())
    }

    /// Sweeps until no impulse changes by more than the tolerance (relative
    /// to the largest impulse) or the sweeps run out. It works in velocity
    /// space: `u = Z λ` (in `step`) is kept up to date, so a row's speed is
    /// `J v* + z_r · u`, a product over its path instead of over all rows.
    fn gauss_seidel(&mut self, nv: usize) {
        let m = self.rows.len();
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
                if d > NEGLIGIBLE_DIAGONAL {
                    let speed = self.free_speed[r] + dot(zr, &u[..end]);
                    let wanted = lambda[r] - (speed - self.rows[r].target) / d;
                    let new = match self.rows[r].source {
                        Source::JointFriction(_, bound) => wanted.clamp(-bound, bound),
                        _ => wanted.max(0.0),
                    };
                    let delta = new - lambda[r];
                    if delta != 0.0 {
                        axpy(delta, zr, u);
                        lambda[r] = new;
                    }
                    change = change.max(delta.abs());
                    largest = largest.max(new.abs());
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
                let (d1, d2) = if top > NEGLIGIBLE_DIAGONAL {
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
            if change <= self.options.tolerance * largest.max(NEGLIGIBLE_DIAGONAL) {
                break;
            }
        }
    }

    fn record_forces(&mut self, dt: Real) {
        self.forces.clear();
        for c in &self.contacts {
            self.forces.push(ContactForce {
                contact: *c,
                force: Vec3::ZERO,
            });
        }
        self.previous.clear();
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
                Source::JointFriction(dof, _) => self
                    .previous
                    .push(Previous::JointFriction(dof, self.lambda[r])),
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

pub(super) fn sparse_dot(a: &[Real], b: &[Real], path: &[usize]) -> Real {
    path.iter().map(|&k| a[k] * b[k]).sum()
}

/// `y[..x.len()] += a x`.
pub(super) fn axpy(a: Real, x: &[Real], y: &mut [Real]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
}

/// A dot product with four running sums: a plain sum waits on each addition.
pub(super) fn dot(a: &[Real], b: &[Real]) -> Real {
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
