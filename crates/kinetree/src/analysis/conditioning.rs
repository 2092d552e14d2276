//! How well a frame can move at a configuration: manipulability, condition
//! number, singular values, and a search for singular configurations.

use crate::data::Data;
use crate::ik::jacobian_svd;
use crate::kinematics::KinematicsError;
use crate::kinematics::{frame_jacobian, Jacobian, Reference};
use crate::math::Real;
use crate::model::{configuration, FrameId, Model};
use crate::random::Rng;

/// The conditioning of a frame's Jacobian at one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Conditioning {
    /// Yoshikawa's measure `√det(J Jᵀ)` (the product of the singular values
    /// when J has full row rank; 0 at a singularity).
    pub manipulability: Real,
    /// `σ_max / σ_min` (∞ at a singularity).
    pub condition_number: Real,
    /// The smallest singular value of the rows.
    pub min_singular_value: Real,
    /// Singular values, largest first.
    pub singular_values: Vec<Real>,
    /// The workspace direction (rows `[vx, vy, vz, wx, wy, wz]`, unit) that
    /// the smallest singular value governs: the one lost at a singularity.
    pub weakest_direction: [Real; 6],
}

/// Which rows of the Jacobian count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rows {
    /// `[vx, vy, vz, wx, wy, wz]`.
    All,
    /// `[vx, vy, vz]`.
    Position,
    /// `[vx, vy]`: a chain moving in the world's xy plane.
    PlanarXy,
}

impl Rows {
    fn count(self) -> usize {
        match self {
            Rows::All => 6,
            Rows::Position => 3,
            Rows::PlanarXy => 2,
        }
    }
}

/// Conditioning of `frame`'s local-world-aligned Jacobian at `q`, over `rows`.
pub fn conditioning(
    model: &Model,
    data: &mut Data,
    q: &[Real],
    frame: FrameId,
    rows: Rows,
) -> Result<Conditioning, KinematicsError> {
    let mut j = Jacobian::zeros(model.nv);
    frame_jacobian(model, data, q, frame, Reference::LocalWorldAligned, &mut j)?;
    let rows = rows.count();
    // Only the columns that move the frame matter.
    let cols: Vec<usize> = (0..model.nv)
        .filter(|&c| j.cols[c].iter().any(|x| *x != 0.0))
        .collect();
    let n = cols.len();
    let mut sv = Vec::new();
    let mut weakest = [0.0; 6];
    if n > 0 {
        // Decompose Jᵀ (n × rows, by columns = rows of J) so that U's columns are workspace directions.
        let mut jt = vec![0.0; rows * n];
        for (k, &c) in cols.iter().enumerate() {
            for r in 0..rows {
                jt[r * n + k] = j.cols[c][r];
            }
        }
        let (values, vectors) = jacobian_svd(&jt, n, rows);
        let mut order: Vec<usize> = (0..rows).collect();
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
        sv = order.iter().map(|&k| values[k]).collect();
        let last = order[rows - 1];
        weakest[..rows].copy_from_slice(&vectors[last * rows..(last + 1) * rows]);
    }
    // With fewer moving joints than rows, the missing singular values are zero.
    while sv.len() < rows {
        sv.push(0.0);
    }
    sv.truncate(rows);
    let (smax, smin) = (sv[0], sv[rows - 1]);
    Ok(Conditioning {
        manipulability: sv.iter().product(),
        condition_number: if smin > 0.0 {
            smax / smin
        } else {
            Real::INFINITY
        },
        min_singular_value: smin,
        singular_values: sv,
        weakest_direction: weakest,
    })
}

/// A singular (or nearly singular) configuration found by [`find_singularities`].
#[derive(Clone, Debug, PartialEq)]
pub struct Singularity {
    /// The configuration.
    pub q: Vec<Real>,
    /// Its conditioning there.
    pub conditioning: Conditioning,
}

/// Samples `samples` configurations within limits (seeded) and returns the
/// `keep` worst conditioned, each with the direction of motion it loses.
pub fn find_singularities(
    model: &Model,
    frame: FrameId,
    samples: usize,
    keep: usize,
    seed: u64,
    rows: Rows,
) -> Result<Vec<Singularity>, KinematicsError> {
    let mut data = Data::new(model);
    let mut rng = Rng::new(seed);
    let mut found: Vec<Singularity> = Vec::new();
    let mut q = configuration::neutral(model);
    for _ in 0..samples {
        configuration::random_into(model, &mut rng, &mut q);
        let c = conditioning(model, &mut data, &q, frame, rows)?;
        found.push(Singularity {
            q: q.clone(),
            conditioning: c,
        });
        found.sort_by(|a, b| {
            a.conditioning
                .min_singular_value
                .total_cmp(&b.conditioning.min_singular_value)
        });
        found.truncate(keep);
    }
    Ok(found)
}
