//! Dynamics: inverse dynamics (RNEA), the mass matrix (CRBA) and its sparse
//! factorization, forward dynamics (ABA), energy and momentum, and
//! simulation over time.
//!
//! All quantities follow the model's conventions: SI units, gravity from
//! `Model::gravity`, velocity-sized vectors in joint order (`Model::v_labels`),
//! external forces per joint in the joint's own frame.

mod aba;
mod crba;
mod energy;
mod rnea;
pub mod simulation;
pub mod trajectory;

pub use aba::{aba, forward_dynamics};
pub use crba::{crba, mass_matrix, mass_matrix_factor, mass_matrix_solve};
pub use energy::{center_of_mass_jacobian, kinetic_energy, momentum, potential_energy};
pub use rnea::{gravity_torque, inverse_dynamics, nonlinear_effects, rnea};

use std::fmt;

use crate::math::DimError;

/// Why a dynamics algorithm could not answer.
#[derive(Clone, Debug, PartialEq)]
pub enum DynamicsError {
    /// An input has the wrong size.
    Dim(DimError),
    /// The articulated inertia of a joint is singular: the bodies it moves
    /// carry no mass (or no inertia about its axis), so no acceleration follows
    /// from a torque.
    Singular {
        /// The joint, by name.
        joint: String,
    },
    /// A simulation's state stopped being finite: the step is too large for
    /// the stiffness of the model or its controller.
    Diverged {
        /// The time it diverged at (s).
        t: crate::math::Real,
    },
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DynamicsError::Dim(e) => e.fmt(f),
            DynamicsError::Diverged { t } => write!(
                f,
                "the simulation diverged at t = {t} s (the state is no longer finite, or runs away): use a smaller time step, softer gains or some joint damping"
            ),
            DynamicsError::Singular { joint } => write!(
                f,
                "forward dynamics is singular at joint `{joint}`: the bodies it moves carry no mass or inertia about its axis"
            ),
        }
    }
}

impl std::error::Error for DynamicsError {}

impl From<DimError> for DynamicsError {
    fn from(e: DimError) -> Self {
        DynamicsError::Dim(e)
    }
}
