//! 7-axis arms with one joint held: which joint, holding it at any angle,
//! leaves a closed-form six (panda's flange joint, a talos arm's first); a
//! sweep of its range for solutions spread over the self-motion; and the
//! nearest solution by stepping out from the seed's value.

use super::arm::{branches, run_on_avx2, ArmChain, ArmOptions, ArmSolution, ArmSolutions, Work};
use super::axes::{Axes, MAX_JOINTS};
use super::branches::Branches;
use super::limits::distance;
use super::structure::{classify, Family, Prepared, StructureTolerance};
use super::subproblems::Turn;
use crate::math::Real;
use crate::spatial::Pose;
use std::f64::consts::PI;

/// The angles at which a free joint is tried when deciding that holding it
/// leaves a closed-form family (any angle must).
const FREE_PROBES: [Real; 3] = [0.0, 1.1, -2.3];

/// A nearest-solution search of a free joint that finds nothing on its grid
/// tries again on a grid this many times finer.
const REFINE: usize = 4;

/// Which joint of a 7-axis chain is tried as the free one first: the last
/// (panda's flange joint), then the first, then the others.
const FREE_ORDER: [usize; 7] = [6, 0, 2, 4, 1, 3, 5];

/// The family of a chain of 2, 3, 6 or 7 axes, and its prepared chain (none
/// for 7: it is prepared per value of the free joint).
pub(super) fn family_of(
    axes: &Axes,
    tol: &StructureTolerance,
) -> Result<(Family, Option<Prepared>), String> {
    if axes.n != 7 {
        return classify(axes, tol).map(|(f, p)| (f, Some(p)));
    }
    free_joint_family(axes, tol).map(|f| (f, None))
}

/// A 7-axis chain's family: the first joint (in [`FREE_ORDER`]) whose
/// holding at every probe angle leaves the same closed-form six.
fn free_joint_family(axes: &Axes, tol: &StructureTolerance) -> Result<Family, String> {
    let mut first_reason = None;
    for &j in &FREE_ORDER {
        let mut name = None;
        let mut ok = true;
        for &t in &FREE_PROBES {
            match classify(&axes.holding(j, t), tol) {
                Ok((f, _)) if name.as_ref().is_none_or(|n: &Family| n.name() == f.name()) => {
                    name = Some(f)
                }
                Ok(_) => ok = false,
                Err(why) => {
                    first_reason.get_or_insert((j, why));
                    ok = false;
                }
            }
        }
        if let (true, Some(rest)) = (ok, name) {
            return Ok(Family::OneFreeJoint {
                joint: j,
                rest: Box::new(rest),
            });
        }
    }
    let (j, why) = first_reason.unwrap_or((6, "no family".into()));
    Err(format!(
        "7 joints, and holding any one of them leaves no closed-form six (holding joint {}: {why})",
        j + 1
    ))
}

impl ArmChain {
    /// [`ArmChain::solve_nearest`] on a 7-axis arm whose joint `j` is free:
    /// the seed's value, then one step either side, two steps, …; where a
    /// whole pass finds nothing (the self-motion within limits can be
    /// narrower than a step), again with steps [`REFINE`] times finer,
    /// between the values already tried.
    pub(super) fn nearest_over_free_joint(
        &self,
        j: usize,
        target: &Pose,
        seed: &[Real],
        options: &ArmOptions,
        out: &mut ArmSolutions,
    ) -> Option<ArmSolution> {
        out.clear();
        let chain_seed = self.chain_seed(Some(seed));
        let (lo, hi) = self.free_range(j);
        let start = chain_seed[j].clamp(lo, hi);
        let mut samples = options.free_samples.max(1);
        let mut stride = 1;
        'passes: for _ in 0..2 {
            let step = (hi - lo) / samples as Real;
            for k in 0..=2 * samples {
                let m = k.div_ceil(2);
                if stride > 1 && m % stride == 0 {
                    continue;
                }
                let offset = m as Real * step;
                let t = if k % 2 == 1 {
                    start + offset
                } else {
                    start - offset
                };
                if t < lo || t > hi {
                    continue;
                }
                self.solve_held(j, t, target, &chain_seed, true, options, out);
                if !out.solutions.is_empty() {
                    break 'passes;
                }
            }
            samples *= REFINE;
            stride = REFINE;
        }
        let d = |s: &ArmSolution| distance(s.angles(), &chain_seed[..self.axes.n]);
        out.solutions
            .iter()
            .copied()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
    }

    /// The free joint's range for a sweep: its limits, or one turn.
    pub(super) fn free_range(&self, j: usize) -> (Real, Real) {
        let (lo, hi) = (self.lower[j], self.upper[j]);
        if lo.is_finite() && hi.is_finite() && hi >= lo {
            (lo, hi)
        } else {
            (-PI, PI)
        }
    }

    /// `samples` values spread over the free joint's range (cell centres).
    pub(super) fn free_values(&self, j: usize, samples: usize) -> impl Iterator<Item = Real> {
        let (lo, hi) = self.free_range(j);
        (0..samples).map(move |k| lo + (hi - lo) * (k as Real + 0.5) / samples as Real)
    }

    /// The branches with free joint `j` held at `t`, collected into `out`
    /// (appended; the structure may fail at a singular value of `t`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn solve_held(
        &self,
        j: usize,
        t: Real,
        target: &Pose,
        chain_seed: &[Real; MAX_JOINTS],
        seeded: bool,
        options: &ArmOptions,
        out: &mut ArmSolutions,
    ) {
        let held = self.axes.holding(j, t);
        let Ok((_, prepared)) = classify(&held, &self.tolerance) else {
            return;
        };
        let mut seed6 = [0.0; MAX_JOINTS];
        for i in 0..6 {
            seed6[i] = chain_seed[if i < j { i } else { i + 1 }];
        }
        run_on_avx2(HeldJob {
            chain: self,
            prepared: &prepared,
            j,
            t,
            target,
            seed6: &seed6,
            chain_seed: seeded.then_some(chain_seed),
            options,
            out,
        });
    }
}

/// One solve with the free joint held: the 6-axis branches, the held
/// joint put back among them, then their check.
struct HeldJob<'a> {
    chain: &'a ArmChain,
    prepared: &'a Prepared,
    j: usize,
    t: Real,
    target: &'a Pose,
    seed6: &'a [Real; MAX_JOINTS],
    chain_seed: Option<&'a [Real; MAX_JOINTS]>,
    options: &'a ArmOptions,
    out: &'a mut ArmSolutions,
}

impl Work for HeldJob<'_> {
    #[inline(always)]
    fn run(self) {
        let j = self.j;
        let mut six = Branches::new();
        branches(self.prepared, 6, self.target, self.seed6, &mut six);
        let mut b = Branches::new();
        b.singular = six.singular;
        let held_turn = Turn::of(self.t);
        for k in 0..six.count {
            let mut turns = [Turn::ZERO; MAX_JOINTS];
            for (i, turn) in turns.iter_mut().enumerate() {
                *turn = match i.cmp(&j) {
                    std::cmp::Ordering::Less => six.turns[k][i],
                    std::cmp::Ordering::Equal => held_turn,
                    std::cmp::Ordering::Greater => six.turns[k][i - 1],
                };
            }
            b.push(turns);
        }
        self.chain
            .collect(&mut b, self.target, self.chain_seed, self.options, self.out);
    }
}
