//! Many configurations of one model at once: forward kinematics, frame
//! placements, frame Jacobians, centres of mass, RNEA, CRBA and ABA over a
//! batch, in SIMD lanes and on every core.
//!
//! Inputs and outputs are ordinary row-per-configuration slices: `qs` holds
//! `n · nq` numbers (configuration `c` at `qs[c·nq .. (c+1)·nq]`), velocity-
//! sized inputs `n · nv`, and each answer is written to `out` in the same
//! order. Inside, each block of configurations is transposed into lanes
//! (structure of arrays), run through the same recursion as the scalar
//! algorithm, and transposed back.
//!
//! Paths: on x86-64 CPUs with AVX2 and FMA (checked at run time) four
//! configurations share each instruction and products are fused, so answers
//! differ from the scalar algorithms' by rounding (within 1e-12 relative,
//! which the tests check); elsewhere two share SSE2 (or another target's
//! 128-bit) instructions, unfused. [`SimdPath::Sse2`] forces the second.
//! A batch's last `n mod width` configurations run one at a time with the
//! same rounding as the lanes.
//!
//! Threads: batches of at least [`BatchOptions::min_per_thread`] configurations
//! per thread are split into contiguous chunks, one per thread; each
//! configuration's answer is the same for every thread count.
//!
//! Each thread keeps its lanes' workspaces (a few kilobytes each, the last
//! 16 kinds and sizes) between calls: a call on a model of sizes it has seen
//! allocates nothing but its answer, and a call of one configuration costs
//! about what the scalar algorithm does.

mod algebra;
mod driver;
mod dynamics;
mod flops;
mod joints;
mod kinematics;
pub(crate) mod lanes;

use crate::kinematics::Reference;
use crate::math::{Real, Vec3};
use crate::model::{FrameId, Model};
use crate::spatial::Pose;

pub use flops::{flop_counts, FlopCounts};

use driver::{run, Stopped};
use dynamics::{Aba, Crba, Rnea, Terms};
use kinematics::{CentersOfMass, FrameJacobians, Placed, Placements};

/// Which instructions carry the lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SimdPath {
    /// AVX2 with FMA (4 lanes) where the CPU has them, else SSE2 (2 lanes).
    #[default]
    Auto,
    /// SSE2 (2 lanes, unfused) even where AVX2 exists: the portable path.
    Sse2,
}

/// How a batch runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BatchOptions {
    /// Threads to use at most; 0 means one per available core.
    pub threads: usize,
    /// A batch is split only so far that each thread gets at least this many
    /// configurations (below it, a thread costs more than it saves).
    pub min_per_thread: usize,
    /// Which instructions carry the lanes.
    pub simd: SimdPath,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions {
            threads: 0,
            min_per_thread: 64,
            simd: SimdPath::Auto,
        }
    }
}

impl BatchOptions {
    /// One thread, lanes on the best path.
    pub fn single_thread() -> BatchOptions {
        BatchOptions {
            threads: 1,
            ..BatchOptions::default()
        }
    }

    /// The threads a batch of `n` runs on.
    pub fn threads_for(&self, n: usize) -> usize {
        let cores = if self.threads == 0 {
            rayon::current_num_threads()
        } else {
            self.threads
        };
        cores.min(n / self.min_per_thread.max(1)).max(1)
    }
}

/// Why a batch could not run, or where it stopped.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BatchError {
    /// An input's length is not a whole number of rows.
    Rows {
        /// The input (`qs`, `vs`, …).
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length of one row (`nq` or `nv`).
        row: usize,
    },
    /// Two inputs, or an input and the output, hold different numbers of configurations.
    Count {
        /// The input or output.
        what: &'static str,
        /// Entries expected (configurations × row length).
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A frame index the model does not have.
    NoSuchFrame {
        /// The index.
        frame: FrameId,
        /// How many frames the model has.
        frames: usize,
    },
    /// ABA met a joint whose articulated inertia is singular (a massless subtree).
    Singular {
        /// The configuration (row) where it happened.
        configuration: usize,
        /// The joint's name.
        joint: String,
    },
}

impl std::fmt::Display for BatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BatchError::Rows { what, len, row } => write!(
                f,
                "{what} has {len} entries, not a whole number of rows of {row}"
            ),
            BatchError::Count { what, expected, got } => {
                write!(f, "{what} has {got} entries; the batch needs {expected}")
            }
            BatchError::NoSuchFrame { frame, frames } => {
                write!(f, "no frame {frame}: the model has {frames}")
            }
            BatchError::Singular {
                configuration,
                joint,
            } => write!(
                f,
                "configuration {configuration}: the articulated inertia at joint {joint} is singular"
            ),
        }
    }
}

impl std::error::Error for BatchError {}

/// The number of configurations in `qs`.
fn configurations(model: &Model, qs: &[Real]) -> Result<usize, BatchError> {
    let nq = model.nq;
    if nq == 0 {
        return if qs.is_empty() {
            Ok(0)
        } else {
            Err(BatchError::Rows {
                what: "qs",
                len: qs.len(),
                row: 0,
            })
        };
    }
    if !qs.len().is_multiple_of(nq) {
        return Err(BatchError::Rows {
            what: "qs",
            len: qs.len(),
            row: nq,
        });
    }
    Ok(qs.len() / nq)
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), BatchError> {
    if expected == got {
        Ok(())
    } else {
        Err(BatchError::Count {
            what,
            expected,
            got,
        })
    }
}

fn check_frame(model: &Model, frame: FrameId) -> Result<(), BatchError> {
    if frame < model.frames.len() {
        Ok(())
    } else {
        Err(BatchError::NoSuchFrame {
            frame,
            frames: model.frames.len(),
        })
    }
}

/// Every joint's world placement (`world_from_joint`, the universe's identity
/// first) for each configuration: `out` holds `n · njoints` poses.
pub fn forward_kinematics(
    model: &Model,
    qs: &[Real],
    out: &mut [Pose],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    let n = configurations(model, qs)?;
    check_len("out", n * model.njoints(), out.len())?;
    let _ = run(&Placements::new(model, qs, Placed::Joints), n, out, options);
    Ok(())
}

/// Every frame's world placement for each configuration: `n · nframes` poses.
pub fn frames_forward_kinematics(
    model: &Model,
    qs: &[Real],
    out: &mut [Pose],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    let n = configurations(model, qs)?;
    check_len("out", n * model.frames.len(), out.len())?;
    let _ = run(&Placements::new(model, qs, Placed::Frames), n, out, options);
    Ok(())
}

/// The world placements of `frames` (in that order) for each configuration:
/// `n · frames.len()` poses. Only the joints these frames hang from are placed.
pub fn frame_placements(
    model: &Model,
    qs: &[Real],
    frames: &[FrameId],
    out: &mut [Pose],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    let n = configurations(model, qs)?;
    for &f in frames {
        check_frame(model, f)?;
    }
    check_len("out", n * frames.len(), out.len())?;
    let kernel = Placements::new(model, qs, Placed::Selected(frames));
    let _ = run(&kernel, n, out, options);
    Ok(())
}

/// `frame`'s Jacobian in `reference` axes for each configuration: `out`
/// holds `n` matrices of 6 × nv, row-major, rows `[vx, vy, vz, wx, wy, wz]`
/// (as `crate::kinematics::frame_jacobian`).
pub fn frame_jacobians(
    model: &Model,
    qs: &[Real],
    frame: FrameId,
    reference: Reference,
    out: &mut [Real],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    let n = configurations(model, qs)?;
    check_frame(model, frame)?;
    check_len("out", n * 6 * model.nv, out.len())?;
    let kernel = FrameJacobians {
        model,
        qs,
        frame,
        reference,
    };
    let _ = run(&kernel, n, out, options);
    Ok(())
}

/// The whole model's centre of mass (world, m) for each configuration.
pub fn centers_of_mass(
    model: &Model,
    qs: &[Real],
    out: &mut [Vec3],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    let n = configurations(model, qs)?;
    check_len("out", n, out.len())?;
    let kernel = CentersOfMass {
        model,
        qs,
        joints: (1..model.njoints()).collect(),
    };
    let _ = run(&kernel, n, out, options);
    Ok(())
}

fn inverse_dynamics(
    model: &Model,
    inputs: (&[Real], &[Real], &[Real]),
    terms: Terms,
    out: &mut [Real],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    let (qs, vs, accs) = inputs;
    let n = configurations(model, qs)?;
    let nv = model.nv;
    if terms != Terms::Gravity {
        check_len("vs", n * nv, vs.len())?;
    }
    if terms == Terms::Full {
        check_len("accs", n * nv, accs.len())?;
    }
    check_len("out", n * nv, out.len())?;
    let kernel = Rnea {
        model,
        qs,
        vs,
        accs,
        terms,
    };
    let _ = run(&kernel, n, out, options);
    Ok(())
}

/// `τ = ID(q, v, a)` with gravity and rotor inertias (as `crate::dynamics::rnea`
/// without external forces) for each configuration: `n · nv` torques.
pub fn rnea(
    model: &Model,
    qs: &[Real],
    vs: &[Real],
    accs: &[Real],
    out: &mut [Real],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    inverse_dynamics(model, (qs, vs, accs), Terms::Full, out, options)
}

/// The torques that hold each configuration still against gravity.
pub fn gravity_torques(
    model: &Model,
    qs: &[Real],
    out: &mut [Real],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    inverse_dynamics(model, (qs, &[], &[]), Terms::Gravity, out, options)
}

/// Coriolis, centrifugal and gravity torques, `ID(q, v, 0)`, for each configuration.
pub fn nonlinear_effects(
    model: &Model,
    qs: &[Real],
    vs: &[Real],
    out: &mut [Real],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    inverse_dynamics(model, (qs, vs, &[]), Terms::Nonlinear, out, options)
}

/// `M(q)` (nv × nv, row-major, both triangles) for each configuration: `n · nv²` numbers.
pub fn crba(
    model: &Model,
    qs: &[Real],
    out: &mut [Real],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    let n = configurations(model, qs)?;
    check_len("out", n * model.nv * model.nv, out.len())?;
    let _ = run(&Crba { model, qs }, n, out, options);
    Ok(())
}

/// `a = FD(q, v, τ)` with gravity (as `crate::dynamics::aba` without external
/// forces) for each configuration: `n · nv` accelerations.
///
/// # Errors
/// Sizes, or the first configuration whose articulated inertia is singular
/// at some joint (the rows before it are written).
pub fn aba(
    model: &Model,
    qs: &[Real],
    vs: &[Real],
    taus: &[Real],
    out: &mut [Real],
    options: &BatchOptions,
) -> Result<(), BatchError> {
    let n = configurations(model, qs)?;
    let nv = model.nv;
    check_len("vs", n * nv, vs.len())?;
    check_len("taus", n * nv, taus.len())?;
    check_len("out", n * nv, out.len())?;
    let kernel = Aba {
        model,
        qs,
        vs,
        taus,
    };
    run(&kernel, n, out, options).map_err(
        |Stopped {
             configuration,
             joint,
         }| BatchError::Singular {
            configuration,
            joint: model.joints[joint].name.clone(),
        },
    )
}
