//! The volume of a workspace, with how far it can be trusted.
//!
//! Counting the voxels that samples reach undercounts where the samples are
//! sparse (near singular, stretched configurations a chain reaches rarely),
//! and that bias shrinks only slowly with more samples: the count of a
//! 7-DOF arm's voxels grows ninefold from 10⁵ to 2·10⁶ samples at a 1.4 cm
//! voxel. So the estimate here
//!
//! - uses a voxel set by the reach (a fixed resolution, [`DEFAULT_VOXEL_FRACTION`]
//!   of the reach bound, unless given), not by the sample count;
//! - adds the voxels not yet seen, estimated from those seen once and twice
//!   (Chao's estimator of unseen classes: f₁² / 2f₂);
//! - compares the estimate from all samples with those from each independent
//!   half: the gap between them is how much the last doubling of samples
//!   still changed it, and the spread between the halves is sampling noise;
//! - doubles the samples until the gap is within the precision asked for.
//!
//! The volume is that of the reached set at the voxel's resolution: voxels
//! on the boundary count whole, so a coarser voxel gives a larger volume.

use crate::analysis::workspace::{reach_bound, sample_workspace, WorkspaceError, WorkspaceMap};
use crate::analysis::{WorkspaceOptions, SAMPLE_BLOCK};
use crate::math::Real;
use crate::model::{FrameId, Model};

/// The default voxel edge, as a fraction of the chain's reach bound.
pub const DEFAULT_VOXEL_FRACTION: Real = 0.025;

/// What the doublings still to come may add, in units of the last gap.
pub const REMAINING_GAPS: Real = 4.0;

/// How converged the estimate must be, and how far to go for it.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeOptions {
    /// The largest relative change the last doubling of samples may still
    /// make (default 0.01).
    pub precision: Real,
    /// The most samples to draw, doubling from [`WorkspaceOptions::samples`]
    /// (default 64 million).
    pub max_samples: usize,
    /// Double the samples until converged (default); without, one run of
    /// the samples asked for, its convergence reported.
    pub adaptive: bool,
}

impl Default for VolumeOptions {
    fn default() -> Self {
        VolumeOptions {
            precision: 0.01,
            max_samples: 64_000_000,
            adaptive: true,
        }
    }
}

/// A workspace volume and its trust.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeEstimate {
    /// m³: the reached voxels and the estimated unseen ones.
    pub volume: Real,
    /// m³: four times the gap to the halves' mean (what further doublings
    /// may still add: on a 7-DOF arm each doubling's gap was 0.7–0.8 of the
    /// last, a series summing to 2.3–4 gaps) plus half the spread between
    /// the halves (sampling noise).
    pub uncertainty: Real,
    /// The estimates from each half of the samples (m³).
    pub halves: [Real; 2],
    /// The reached voxels alone (m³), a lower bound.
    pub reached: Real,
    /// Samples drawn for the final estimate.
    pub samples: usize,
    /// Voxel edge (m).
    pub voxel: Real,
    /// Whether the last doubling changed the estimate by at most the precision.
    pub converged: bool,
}

/// Reached voxels plus Chao's estimate of the unseen ones (f₁² / 2f₂, or
/// f₁(f₁ − 1)/2 when no voxel holds two samples), times the voxel volume.
pub fn corrected_volume(map: &WorkspaceMap) -> Real {
    let (mut once, mut twice) = (0.0, 0.0);
    for &(_, c) in &map.counts {
        match c {
            1 => once += 1.0,
            2 => twice += 1.0,
            _ => {}
        }
    }
    let unseen = if twice > 0.0 {
        once * once / (2.0 * twice)
    } else {
        once * (once - 1.0) / 2.0
    };
    (map.counts.len() as Real + unseen) * map.voxel.powi(3)
}

/// Samples the workspace of `frame` and estimates its volume; the map
/// returned is that of the final (largest) run.
///
/// # Errors
/// As [`sample_workspace`]: a frame that does not exist, no samples, or a
/// voxel that is not a positive length.
pub fn estimate_volume(
    model: &Model,
    frame: FrameId,
    sampling: &WorkspaceOptions,
    volume: &VolumeOptions,
) -> Result<(WorkspaceMap, VolumeEstimate), WorkspaceError> {
    if frame >= model.frames.len() {
        return Err(WorkspaceError::NoSuchFrame);
    }
    let voxel = sampling
        .voxel
        .unwrap_or_else(|| DEFAULT_VOXEL_FRACTION * reach_bound(model, frame));
    // The second half starts at the block after the first: the halves are
    // independent, and exactly the full run's samples when N/2 fills whole blocks.
    let mut samples = sampling.samples.max(2);
    // Points are kept (when asked) for the full run only.
    let run = |n: usize, first: usize, full: bool| {
        let options = WorkspaceOptions {
            samples: n,
            voxel: Some(voxel),
            first_sample: first,
            keep_points: full && sampling.keep_points,
            ..sampling.clone()
        };
        sample_workspace(model, frame, &options)
    };
    let mut first_half: Option<WorkspaceMap> = None;
    loop {
        let half = samples / 2;
        let a = match first_half.take() {
            // The previous full run is this one's first half: same samples.
            Some(a) if a.samples == half => a,
            _ => run(half, 0, false)?,
        };
        let b = run(half, half.div_ceil(SAMPLE_BLOCK) * SAMPLE_BLOCK, false)?;
        let full = run(samples, 0, true)?;
        let halves = [corrected_volume(&a), corrected_volume(&b)];
        let v = corrected_volume(&full);
        let gap = (v - 0.5 * (halves[0] + halves[1])).abs();
        let spread = (halves[0] - halves[1]).abs();
        let converged = gap <= volume.precision * v;
        let estimate = VolumeEstimate {
            volume: v,
            uncertainty: REMAINING_GAPS * gap + 0.5 * spread,
            halves,
            reached: full.volume,
            samples,
            voxel,
            converged,
        };
        if converged || !volume.adaptive || 2 * samples > volume.max_samples {
            return Ok((full, estimate));
        }
        first_half = Some(full);
        samples *= 2;
    }
}
