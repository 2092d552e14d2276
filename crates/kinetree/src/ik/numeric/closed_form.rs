//! Where the solver takes the closed form: one pose goal on a chain that has
//! one (found once per base and frame, then kept), the solution nearest the
//! seed, its errors measured by the model's own FK.

use std::time::Instant;

use super::IkSolver;
use crate::ik::closed_form::{ArmChain, ArmOptions, Family, NotClosedForm};
use crate::ik::{Goal, IkInputError, IkOptions, IkReport, IkStatus, Solver};
use crate::math::Real;
use crate::model::{configuration, FrameId};

/// The closed form of one chain, kept between solves.
pub(super) struct KeptArm {
    base: Option<FrameId>,
    frame: FrameId,
    arm: Result<ArmChain, NotClosedForm>,
}

impl IkSolver<'_> {
    /// The report of the closed form when it applies: always for
    /// [`Solver::ClosedForm`] (an input error where it cannot), for
    /// [`Solver::Auto`] when it finds a solution within limits.
    pub(super) fn try_closed_form(
        &mut self,
        goals: &[Goal],
        secondary: &[Goal],
        seed: &[Real],
        options: &IkOptions,
        start: Instant,
    ) -> Option<IkReport> {
        let forced = match options.solver {
            Solver::ClosedForm => true,
            Solver::Auto => false,
            _ => return None,
        };
        let suitable = goals.len() == 1 && secondary.is_empty() && goals[0].mask == [true; 6];
        if !suitable || (!forced && options.rest_pose.is_some()) {
            return forced.then(|| {
                IkReport::invalid(self.model, seed, IkInputError::ClosedFormGoals, start)
            });
        }
        let goal = goals[0];
        let target = self.world_from_base(seed).inverse_compose(&goal.target);
        let kept = match &self.kept_arm {
            Some(k) if k.base == self.base && k.frame == goal.frame => k,
            _ => self.kept_arm.insert(KeptArm {
                base: self.base,
                frame: goal.frame,
                arm: ArmChain::new(self.model, self.base, goal.frame),
            }),
        };
        let arm = match &kept.arm {
            // A 7-axis arm's closed form searches its free joint: on panda's
            // TRAC-IK targets 21.9 µs mean against Levenberg–Marquardt's
            // 12.7 µs, so `auto` keeps the numerical solver there.
            Ok(arm) if !forced && matches!(arm.family(), Family::OneFreeJoint { .. }) => {
                return None
            }
            Ok(arm) => arm,
            Err(e) => {
                return forced.then(|| {
                    IkReport::invalid(
                        self.model,
                        seed,
                        IkInputError::NotClosedForm(e.0.clone()),
                        start,
                    )
                })
            }
        };
        let arm_options = ArmOptions {
            tolerance: options.tolerance,
            ..ArmOptions::default()
        };
        let found = arm.solve_nearest(&target, seed, &arm_options, &mut self.arm_out);
        let mut q = seed.to_vec();
        if let Some(solution) = found {
            // Its errors were measured by FK of the chain (base to frame),
            // which is all of the model that moves the frame from the base.
            arm.set_q(&solution, &mut q);
            configuration::apply_mimic(self.model, &mut q);
            return Some(IkReport {
                status: IkStatus::Converged,
                converged: true,
                q,
                position_error: solution.position_error,
                rotation_error: solution.rotation_error,
                iterations: 0,
                restarts: 0,
                time: start.elapsed(),
                secondary_errors: None,
            });
        }
        if !forced {
            return None;
        }
        let status = if self.arm_out.reachable {
            IkStatus::IterationCap
        } else {
            IkStatus::Unreachable
        };
        self.setup(goals, secondary);
        let measured = self.evaluate(goals, &q, false);
        let converged = false;
        Some(IkReport {
            status,
            converged,
            q,
            position_error: measured.position,
            rotation_error: measured.rotation,
            iterations: 0,
            restarts: 0,
            time: start.elapsed(),
            secondary_errors: None,
        })
    }
}
