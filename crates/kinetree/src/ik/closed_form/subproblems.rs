//! The canonical subproblems every closed-form arm reduces to (the names of
//! Paden and Kahan, as IK-Geo (Elias and Wen, 2022) states them), written for
//! rotations `rot(k, θ)` about unit axes through the origin:
//!
//! - [`align`] (subproblem 1): `rot(k, θ) p = q`, one angle.
//! - [`project`] (subproblem 4): `hᵀ rot(k, θ) p = d`, up to two angles.
//! - [`distance`] (subproblem 3): `|rot(k, θ) p − q| = d`, up to two angles.
//! - [`meet`] (subproblem 2): `rot(k1, a) p1 = rot(k2, b) p2`, up to two pairs.
//!
//! Where a subproblem has no exact answer each returns its least-squares
//! angle and says so; where every angle answers (a continuum) it returns the
//! caller's fallback and says so. Nothing here divides by a vanishing number.

use crate::math::{Mat3, Real, Vec3};

/// A continuum: the quantity that fixes the angle is below this share of its
/// scale, so every angle answers (to rounding).
pub(super) const CONTINUUM: Real = 1e-10;

/// An answer that misses by more than this share of its scale is not exact
/// (the target is out of reach of this branch).
const EXACT_SLACK: Real = 1e-9;

/// Leverages above this are reported as 1: only small ones mean anything
/// (a singularity), and the square root is spared.
pub(super) const LEVERAGE_KNOWN: Real = 1e-3;

/// The leverage from its square, exact only below [`LEVERAGE_KNOWN`].
#[inline]
fn leverage_of(squared: Real) -> Real {
    if squared > LEVERAGE_KNOWN * LEVERAGE_KNOWN {
        1.0
    } else {
        squared.sqrt()
    }
}

/// An angle as its sine and cosine: the solvers build rotations from these
/// and never call trigonometry; the angles themselves are taken once at the
/// end, for every branch together, in lanes (`check`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Turn {
    pub sin: Real,
    pub cos: Real,
}

impl Turn {
    /// No turn.
    pub const ZERO: Turn = Turn { sin: 0.0, cos: 1.0 };
    /// The turn by `angle`.
    pub fn of(angle: Real) -> Turn {
        let (sin, cos) = crate::math::sin_cos(angle);
        Turn { sin, cos }
    }
    /// The turn whose sine and cosine are proportional to `y` and `x` (not both zero).
    fn towards(y: Real, x: Real) -> Turn {
        let inv = 1.0 / (x * x + y * y).sqrt();
        Turn {
            sin: y * inv,
            cos: x * inv,
        }
    }
    /// The opposite turn.
    pub fn neg(self) -> Turn {
        Turn {
            sin: -self.sin,
            cos: self.cos,
        }
    }
    /// `self − o`.
    pub fn minus(self, o: Turn) -> Turn {
        Turn {
            sin: self.sin * o.cos - self.cos * o.sin,
            cos: self.cos * o.cos + self.sin * o.sin,
        }
    }
    /// The angle, in (−π, π] (for tests and the rare scalar use).
    #[cfg(test)]
    pub fn angle(self) -> Real {
        self.sin.atan2(self.cos)
    }
    /// The rotation by this turn about unit `k`.
    #[inline]
    pub fn about(self, k: Vec3) -> Mat3 {
        Mat3::from_axis_sin_cos(k, self.sin, self.cos)
    }
    /// `rot(k, self) p` (Rodrigues).
    #[inline]
    pub fn rotate(self, k: Vec3, p: Vec3) -> Vec3 {
        let along = k * k.dot(p);
        along + (p - along) * self.cos + k.cross(p) * self.sin
    }
}

/// The answer of [`project`] and [`distance`]: one or two angles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Roots {
    /// The angles; `count` of them are set.
    pub turns: [Turn; 2],
    /// 1 or 2.
    pub count: usize,
    /// The sine of half the gap between the two roots (0 for a double root
    /// or a continuum): small where two solutions merge.
    pub gap: Real,
    /// How strongly the data fix the angle: `√(A² + B²)` over its scale
    /// (0 for a continuum; 1 stands for any value above [`LEVERAGE_KNOWN`]).
    pub leverage: Real,
    /// Every angle answers; `turns[0]` is the fallback.
    pub continuum: bool,
    /// No angle answers exactly; `turns[0]` is the least-squares one.
    pub exact: bool,
}

impl Roots {
    fn one(turn: Turn, exact: bool, leverage: Real) -> Roots {
        Roots {
            turns: [turn, turn],
            count: 1,
            gap: 0.0,
            leverage,
            continuum: leverage == 0.0,
            exact,
        }
    }
    /// The angles found.
    pub fn iter(&self) -> impl Iterator<Item = Turn> + '_ {
        self.turns[..self.count].iter().copied()
    }
}

/// Subproblem 1: the angle θ with `rot(k, θ) p = q` (least squares where the
/// two differ in length or in their component along `k`). Returns the angle
/// and its leverage: the smaller of `p`'s and `q`'s distances from the axis
/// over the larger length (1 for any above [`LEVERAGE_KNOWN`]). At a
/// leverage below [`CONTINUUM`] every angle answers (a vector lies on the
/// axis) and the angle is `fallback`.
#[inline(always)]
pub(super) fn align(k: Vec3, p: Vec3, q: Vec3, fallback: Real) -> (Turn, Real) {
    let pp = p - k * k.dot(p);
    let qp = q - k * k.dot(q);
    let scale2 = p.norm_squared().max(q.norm_squared());
    let near2 = pp.norm_squared().min(qp.norm_squared());
    if near2.is_nan() || near2 <= CONTINUUM * CONTINUUM * scale2 {
        return (Turn::of(fallback), 0.0);
    }
    (
        Turn::towards(k.dot(pp.cross(qp)), pp.dot(qp)),
        leverage_of(near2 / scale2),
    )
}

/// Subproblem 4: the angles θ with `hᵀ rot(k, θ) p = d`.
#[inline(always)]
pub(super) fn project(h: Vec3, k: Vec3, p: Vec3, d: Real, fallback: Real) -> Roots {
    // hᵀ rot(k, θ) p = A cos θ + B sin θ + (hᵀk)(kᵀp).
    let kp = k.dot(p);
    let a = h.dot(p) - kp * h.dot(k);
    let b = h.dot(k.cross(p));
    let c = d - h.dot(k) * kp;
    let r2 = a * a + b * b;
    let scale2 = h.norm_squared() * p.norm_squared();
    if r2.is_nan() || r2 <= CONTINUUM * CONTINUUM * scale2 {
        let exact = c * c <= EXACT_SLACK * EXACT_SLACK * scale2;
        return Roots::one(Turn::of(fallback), exact, 0.0);
    }
    let r = r2.sqrt();
    let leverage = leverage_of(r2 / scale2);
    // θ = φ ± α with cos φ = A/r, sin φ = B/r, cos α = C/r.
    let inv = 1.0 / r;
    let (cos_phi, sin_phi) = (a * inv, b * inv);
    let x = c * inv;
    if x.abs() >= 1.0 {
        // At (or past) the edge: the one angle, exact only within the slack.
        let exact = x.abs() - 1.0 <= EXACT_SLACK * scale2.sqrt() * inv;
        let turn = if x > 0.0 {
            Turn {
                sin: sin_phi,
                cos: cos_phi,
            }
        } else {
            Turn {
                sin: -sin_phi,
                cos: -cos_phi,
            }
        };
        return Roots::one(turn, exact, leverage);
    }
    let y = (1.0 - x * x).sqrt();
    Roots {
        turns: [
            Turn {
                sin: sin_phi * x + cos_phi * y,
                cos: cos_phi * x - sin_phi * y,
            },
            Turn {
                sin: sin_phi * x - cos_phi * y,
                cos: cos_phi * x + sin_phi * y,
            },
        ],
        count: 2,
        gap: y,
        leverage,
        continuum: false,
        exact: true,
    }
}

/// Subproblem 3: the angles θ with `|rot(k, θ) p − q| = d`, i.e.
/// `qᵀ rot(k, θ) p = (|p|² + |q|² − d²) / 2`.
#[inline(always)]
pub(super) fn distance(k: Vec3, p: Vec3, q: Vec3, d: Real, fallback: Real) -> Roots {
    let target = 0.5 * (p.norm_squared() + q.norm_squared() - d * d);
    project(q, k, p, target, fallback)
}

/// Subproblem 2: the pairs (a, b) with `rot(k1, a) p1 = rot(k2, b) p2`
/// (`p1`, `p2` of one length). `a` comes from `k2ᵀ rot(k1, a) p1 = k2ᵀ p2`,
/// then `b` by subproblem 1. Returns the pairs, their count, the roots of
/// `a` (for their gap and exactness) and the smallest leverage of `b`.
#[inline(always)]
pub(super) fn meet(
    k1: Vec3,
    p1: Vec3,
    k2: Vec3,
    p2: Vec3,
    fallback: (Real, Real),
) -> ([(Turn, Turn); 2], usize, Roots, Real) {
    let roots = project(k2, k1, p1, k2.dot(p2), fallback.0);
    let mut pairs = [(roots.turns[0], roots.turns[0]); 2];
    let mut leverage = Real::INFINITY;
    for (i, a) in roots.iter().enumerate() {
        let (b, l) = align(k2, p2, a.rotate(k1, p1), fallback.1);
        leverage = leverage.min(l);
        pairs[i] = (a, b);
    }
    (pairs, roots.count, roots, leverage)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    fn rotate(k: Vec3, theta: Real, p: Vec3) -> Vec3 {
        Turn::of(theta).rotate(k, p)
    }

    fn unit(rng: &mut Rng) -> Vec3 {
        loop {
            let v = Vec3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            );
            if let Some(u) = v.normalized() {
                return u;
            }
        }
    }

    #[test]
    fn each_subproblem_recovers_the_angle_that_made_its_data() {
        let mut rng = Rng::new(7);
        for _ in 0..200 {
            let (k, h, p) = (unit(&mut rng), unit(&mut rng), unit(&mut rng) * 0.7);
            let theta = rng.uniform(-3.0, 3.0);
            let q = rotate(k, theta, p);
            let (t1, leverage) = align(k, p, q, 0.0);
            assert!(leverage > 0.0 && angle_diff(t1.angle(), theta) < 1e-12);
            let r4 = project(h, k, p, h.dot(q), 0.0);
            assert!(r4.exact && r4.iter().any(|t| angle_diff(t.angle(), theta) < 1e-9));
            for t in r4.iter() {
                assert!((h.dot(t.rotate(k, p)) - h.dot(q)).abs() < 1e-12);
            }
            for t in r4.iter().chain([t1]) {
                // The carried sine and cosine are the angle's.
                assert!((t.sin * t.sin + t.cos * t.cos - 1.0).abs() < 1e-14);
            }
            let far = unit(&mut rng);
            let r3 = distance(k, p, far, (q - far).norm(), 0.0);
            assert!(r3.iter().any(|t| angle_diff(t.angle(), theta) < 1e-9));
            // Subproblem 2 from two rotations of one vector.
            let (k1, k2) = (unit(&mut rng), unit(&mut rng));
            let (a, b) = (rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
            let v = unit(&mut rng);
            let (p1, p2) = (rotate(k1, -a, v), rotate(k2, -b, v));
            let (pairs, n, roots, _) = meet(k1, p1, k2, p2, (0.0, 0.0));
            assert!(roots.exact);
            assert!(pairs[..n]
                .iter()
                .any(|&(x, y)| angle_diff(x.angle(), a) < 1e-9 && angle_diff(y.angle(), b) < 1e-9));
            for &(x, y) in &pairs[..n] {
                assert!((x.rotate(k1, p1) - y.rotate(k2, p2)).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn edges_and_continua_are_said_and_finite() {
        // p on the axis: every angle, the fallback returned.
        let (t, leverage) = align(Vec3::Z, Vec3::Z, Vec3::Z, 0.25);
        assert!(leverage == 0.0 && (t.angle() - 0.25).abs() < 1e-15);
        // Beyond reach: least squares, not exact.
        let r = distance(Vec3::Z, Vec3::X, Vec3::X, 3.0, 0.0);
        assert!(!r.exact && r.count == 1 && r.turns[0].angle().is_finite());
        // Exactly at full reach: a double root.
        let r = distance(Vec3::Z, Vec3::X, -Vec3::X, 0.0, 0.0);
        assert!(r.exact && r.gap < 1e-7, "{r:?}");
        // h along k: every angle (when d matches) or none.
        let r = project(Vec3::Z, Vec3::Z, Vec3::X, 0.0, 0.5);
        assert!(r.continuum && r.exact && (r.turns[0].angle() - 0.5).abs() < 1e-15);
        let r = project(Vec3::Z, Vec3::Z, Vec3::X, 1.0, 0.5);
        assert!(r.continuum && !r.exact);
    }

    fn angle_diff(a: Real, b: Real) -> Real {
        let d = (a - b).rem_euclid(std::f64::consts::TAU);
        d.min(std::f64::consts::TAU - d)
    }
}
