//! The candidate solutions a family's solver writes, before they are checked
//! by FK, kept within limits and sorted; and the singularities met.

use super::axes::MAX_JOINTS;
use super::subproblems::Turn;
use crate::math::Real;

/// The most branches a family writes (8 for a 6-axis arm).
pub(super) const MAX_BRANCHES: usize = 8;

/// A root gap (rad) or a leverage (share of its scale) below this marks a
/// singularity: two solutions merging, or an angle the pose barely fixes.
pub(super) const NEAR_SINGULAR: Real = 1e-6;

/// Where an arm is singular (several may hold at once).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Singularities {
    /// The wrist centre on (or at the edge of the reach about) the first axis.
    pub shoulder: bool,
    /// The arm stretched or folded: the wrist centre at the edge of the reach.
    pub elbow: bool,
    /// Wrist axes aligned: two joints turn the tool about one line.
    pub wrist: bool,
    /// Some angle was free (every value answers); the solutions hold a
    /// representative (the seed's value where there is a seed).
    pub continuum: bool,
}

impl Singularities {
    /// Whether any singularity was met.
    pub fn any(&self) -> bool {
        self.shoulder || self.elbow || self.wrist
    }
    /// The names of those met (`shoulder`, `elbow`, `wrist`).
    pub fn names(&self) -> Vec<&'static str> {
        let mut out = Vec::new();
        for (on, name) in [
            (self.shoulder, "shoulder"),
            (self.elbow, "elbow"),
            (self.wrist, "wrist"),
        ] {
            if on {
                out.push(name);
            }
        }
        out
    }
    /// Both sets.
    pub fn union(&mut self, o: &Singularities) {
        self.shoulder |= o.shoulder;
        self.elbow |= o.elbow;
        self.wrist |= o.wrist;
        self.continuum |= o.continuum;
    }
}

/// Candidate solutions: each joint's turn as the family's solver found it,
/// and the angles taken from them when they are checked.
#[derive(Clone, Copy, Debug)]
pub(super) struct Branches {
    pub turns: [[Turn; MAX_JOINTS]; MAX_BRANCHES],
    pub theta: [[Real; MAX_JOINTS]; MAX_BRANCHES],
    pub count: usize,
    pub singular: Singularities,
}

impl Branches {
    pub fn new() -> Branches {
        Branches {
            turns: [[Turn::ZERO; MAX_JOINTS]; MAX_BRANCHES],
            theta: [[0.0; MAX_JOINTS]; MAX_BRANCHES],
            count: 0,
            singular: Singularities::default(),
        }
    }
    /// No branches, no singularities (the arrays are left as they are).
    pub fn clear(&mut self) {
        self.count = 0;
        self.singular = Singularities::default();
    }
    pub fn push(&mut self, turns: [Turn; MAX_JOINTS]) {
        if self.count < MAX_BRANCHES {
            self.turns[self.count] = turns;
            self.count += 1;
        }
    }
}

/// Whether roots of a subproblem lie at a singularity.
pub(super) fn near_singular(roots: &super::subproblems::Roots) -> bool {
    roots.continuum || roots.leverage < NEAR_SINGULAR || (roots.exact && roots.gap < NEAR_SINGULAR)
}
