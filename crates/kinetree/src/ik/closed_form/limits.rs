//! Solutions kept within the joint limits (the copy ±2π nearest the seed, or
//! every copy), and the angle arithmetic that goes with it.

use super::arm::{ArmChain, ArmSolution, ArmSolutions};
use super::axes::MAX_JOINTS;
use crate::math::Real;
use crate::model::wrap_angle;
use std::f64::consts::{PI, TAU};

/// Two solutions whose angles all agree within this (rad, mod 2π) are one.
pub(super) const DUPLICATE: Real = 1e-7;

impl ArmChain {
    /// Pushes the copies of `theta` (wrapped) that lie within limits: the
    /// one nearest the seed per joint (or the principal one), or all of
    /// them. False when some joint has no copy within its limits.
    #[inline(always)]
    pub(super) fn place_within_limits(
        &self,
        theta: &[Real; MAX_JOINTS],
        seed: Option<&[Real; MAX_JOINTS]>,
        ep: Real,
        er: Real,
        all_turns: bool,
        out: &mut ArmSolutions,
    ) -> bool {
        // (Bounded, so that the arrays' indices need no checks.)
        let n = self.axes.n.min(MAX_JOINTS);
        if !all_turns && seed.is_none() && self.whole_turn_within_limits {
            out.solutions.push(ArmSolution {
                angles: *theta,
                n,
                position_error: ep,
                rotation_error: er,
            });
            return true;
        }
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
pub(super) fn same_angles(a: &[Real], b: &[Real]) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| wrap_angle(x - y).abs() <= DUPLICATE)
}

/// Euclidean distance between two angle lists.
pub(super) fn distance(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<Real>()
        .sqrt()
}
