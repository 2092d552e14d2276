//! Floating-point operations per configuration of each batch algorithm,
//! counted by running its kernel on a lane type that counts instead of
//! vectorising: the exact work the lanes do, for GFLOP/s against the peak.
//!
//! Convention: an addition, subtraction, multiplication, division or square
//! root is one operation, a fused multiply-add two; negation, comparisons,
//! copies and the quadrant selection of a sine are free (they round nothing).

use std::cell::Cell;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

use super::driver::Kernel;
use super::dynamics::{Aba, Crba, Rnea, Terms};
use super::kinematics::{CentersOfMass, FrameJacobians, Placed, Placements};
use super::lanes::Lane;
use super::{check_frame, BatchError};
use crate::kinematics::Reference;
use crate::math::Real;
use crate::model::{configuration, FrameId, Model};

thread_local! {
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn count(n: u64) {
    COUNT.with(|c| c.set(c.get() + n));
}

/// One number whose arithmetic is counted.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Counted(Real);

macro_rules! counted {
    ($op:ident, $f:ident, $sym:tt) => {
        impl $op for Counted {
            type Output = Self;
            fn $f(self, o: Self) -> Self {
                count(1);
                Counted(self.0 $sym o.0)
            }
        }
    };
}
counted!(Add, add, +);
counted!(Sub, sub, -);
counted!(Mul, mul, *);
counted!(Div, div, /);
impl Neg for Counted {
    type Output = Self;
    fn neg(self) -> Self {
        Counted(-self.0)
    }
}
impl AddAssign for Counted {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl SubAssign for Counted {
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl Lane for Counted {
    const WIDTH: usize = 1;
    fn splat(x: Real) -> Self {
        Counted(x)
    }
    fn set(&mut self, _: usize, x: Real) {
        self.0 = x;
    }
    fn lane(self, _: usize) -> Real {
        self.0
    }
    fn mul_add(self, a: Self, b: Self) -> Self {
        count(2);
        Counted(self.0.mul_add(a.0, b.0))
    }
    fn sqrt(self) -> Self {
        count(1);
        Counted(self.0.sqrt())
    }
    fn sin_cos(self) -> (Self, Self) {
        use crate::math::trig::{quadrant, reduce, sin_cos_polynomials};
        // The quadrant (a multiply and an add), the three-part reduction,
        // then the polynomials counted as they run.
        count(2 + 6);
        let r = reduce(self.0, quadrant(self.0));
        let _ = sin_cos_polynomials(Counted(r), Counted);
        let (s, c) = crate::math::sin_cos(self.0);
        (Counted(s), Counted(c))
    }
    fn transpose4(_: super::lanes::Shuffles, xs: [&Self; 4]) -> [[Real; 4]; 4] {
        let mut rows = [[0.0; 4]; 4];
        rows[0] = [xs[0].0, xs[1].0, xs[2].0, xs[3].0];
        rows
    }
}

/// Operations per configuration of each batch algorithm on one model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlopCounts {
    /// Every frame's placement ([`super::frames_forward_kinematics`]).
    pub fk_frames: u64,
    /// One frame's Jacobian in world-aligned axes ([`super::frame_jacobians`]).
    pub frame_jacobian: u64,
    /// The centre of mass ([`super::centers_of_mass`]).
    pub com: u64,
    /// Inverse dynamics ([`super::rnea`]).
    pub rnea: u64,
    /// Forward dynamics ([`super::aba`]).
    pub aba: u64,
    /// The mass matrix ([`super::crba`]).
    pub crba: u64,
}

/// Runs one configuration of `kernel` on counting lanes.
fn operations<K: Kernel>(kernel: &K, zero: K::Out) -> u64 {
    let mut out = vec![zero; kernel.stride()];
    let mut scratch = kernel.scratch::<Counted>();
    COUNT.with(|c| c.set(0));
    // A massless model stops ABA: the operations up to there are counted.
    let _ = kernel.block(&mut scratch, 0, &mut out);
    COUNT.with(Cell::get)
}

/// Counts the operations of each batch algorithm for one configuration of
/// `model` (the neutral one: the counts depend on the model only), with
/// `frame` for the Jacobian.
///
/// # Errors
/// `frame` is not one of the model's.
pub fn flop_counts(model: &Model, frame: FrameId) -> Result<FlopCounts, BatchError> {
    check_frame(model, frame)?;
    let q = configuration::neutral(model);
    let v: Vec<Real> = (0..model.nv).map(|i| 0.1 + 0.01 * i as Real).collect();
    let zero_pose = crate::spatial::Pose::IDENTITY;
    let rnea = Rnea {
        model,
        qs: &q,
        vs: &v,
        accs: &v,
        terms: Terms::Full,
    };
    let jacobian = FrameJacobians {
        model,
        qs: &q,
        frame,
        reference: Reference::LocalWorldAligned,
    };
    let com = CentersOfMass {
        model,
        qs: &q,
        joints: (1..model.njoints()).collect(),
    };
    let aba = Aba {
        model,
        qs: &q,
        vs: &v,
        taus: &v,
    };
    Ok(FlopCounts {
        fk_frames: operations(&Placements::new(model, &q, Placed::Frames), zero_pose),
        frame_jacobian: operations(&jacobian, 0.0),
        com: operations(&com, crate::math::Vec3::ZERO),
        rnea: operations(&rnea, 0.0),
        aba: operations(&aba, 0.0),
        crba: operations(&Crba { model, qs: &q }, 0.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::builtin;

    #[test]
    fn counts_grow_with_the_chain_and_order_as_the_algorithms_costs() {
        let model = builtin::planar2();
        let tip = model.frames.len() - 1;
        let c = flop_counts(&model, tip).unwrap();
        // Forward dynamics costs more than inverse dynamics and the mass matrix.
        assert!(c.fk_frames > 0 && c.com > 0 && c.frame_jacobian > 0);
        assert!(c.crba < c.aba && c.rnea < c.aba, "{c:?}");
        // Doubling the chain at least doubles inverse dynamics.
        let arm6 = builtin::arm6();
        let c6 = flop_counts(&arm6, arm6.frames.len() - 1).unwrap();
        assert!(c6.rnea > 2 * c.rnea, "{c6:?} {c:?}");
        assert_eq!(
            flop_counts(&model, 10_000),
            Err(BatchError::NoSuchFrame {
                frame: 10_000,
                frames: model.frames.len()
            })
        );
    }
}
