//! The scene graph evaluated: local transforms as matrices, world matrices
//! parents first, and a skin's joint matrices.

use kinetree::math::{mul4, Mat4, Quat, IDENTITY4};

use super::{Gltf, Local};

/// A matrix from 16 numbers by columns, as glTF stores them.
pub(super) fn from_column_major(m: &[f64]) -> Mat4 {
    let mut out = [[0.0; 4]; 4];
    for (c, col) in m.chunks(4).enumerate() {
        for (r, x) in col.iter().enumerate() {
            out[r][c] = *x;
        }
    }
    out
}

impl Local {
    /// The transform as a matrix: `T · R · S` for TRS.
    pub fn matrix(&self) -> Mat4 {
        match *self {
            Local::Matrix(m) => m,
            Local::Trs(t, q, s) => {
                let r = Quat(q).to_rotation();
                let mut m = IDENTITY4;
                for row in 0..3 {
                    for col in 0..3 {
                        m[row][col] = r.0[row][col] * s[col];
                    }
                    m[row][3] = t[row];
                }
                m
            }
        }
    }
}

impl Gltf {
    /// World matrices of every node from local transforms.
    pub fn world(&self, locals: &[Local]) -> Vec<Mat4> {
        let mut world = vec![IDENTITY4; self.nodes.len()];
        for &i in &self.order {
            let local = locals[i].matrix();
            world[i] = match self.parents[i] {
                Some(p) => mul4(&world[p], &local),
                None => local,
            };
        }
        world
    }

    /// `world(joint) · inverseBind(joint)` for each joint of `skin`.
    pub fn joint_matrices(&self, skin: usize, world: &[Mat4]) -> Vec<Mat4> {
        let s = &self.skins[skin];
        s.joints
            .iter()
            .zip(&s.inverse_bind)
            .map(|(&j, ib)| mul4(&world[j], ib))
            .collect()
    }
}
