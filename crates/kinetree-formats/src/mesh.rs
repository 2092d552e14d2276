//! The bounding box of a mesh file (STL binary or ASCII, Wavefront OBJ),
//! for collision shapes that stand in for meshes: kinetree does not
//! collide triangles.

use std::fmt;

use kinetree::math::{Real, Vec3};

/// Why a mesh file gave no bounding box.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// Neither `.stl` nor `.obj`.
    Format {
        /// The file's name.
        file: String,
        /// Its extension.
        extension: String,
    },
    /// No vertex, or one that is not finite.
    NoFiniteVertices {
        /// The file's name.
        file: String,
    },
    /// An STL that is neither binary (its size does not match its triangle
    /// count) nor ASCII.
    NotStl,
    /// An OBJ that is not text.
    ObjNotText,
    /// A vertex line without three finite coordinates.
    BadVertex {
        /// Its line, from 1.
        line: usize,
    },
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::Format { file, extension } => write!(
                f,
                "`{file}`: only STL and OBJ meshes are read (not {extension})"
            ),
            MeshError::NoFiniteVertices { file } => write!(f, "`{file}`: no finite vertices"),
            MeshError::NotStl => {
                f.write_str("neither a binary STL (size does not match its count) nor ASCII")
            }
            MeshError::ObjNotText => f.write_str("an OBJ file must be text"),
            MeshError::BadVertex { line } => {
                write!(f, "line {line}: expected three finite coordinates")
            }
        }
    }
}

impl std::error::Error for MeshError {}

/// Smallest and largest coordinates of the vertices, in the file's units.
pub fn mesh_bounds(bytes: &[u8], name: &str) -> Result<(Vec3, Vec3), MeshError> {
    let lower = name.to_ascii_lowercase();
    let points = if lower.ends_with(".stl") {
        stl_points(bytes)?
    } else if lower.ends_with(".obj") {
        obj_points(bytes)?
    } else {
        return Err(MeshError::Format {
            file: name.to_string(),
            extension: lower
                .rsplit('.')
                .next()
                .unwrap_or("this format")
                .to_string(),
        });
    };
    let mut lo = Vec3::new(Real::INFINITY, Real::INFINITY, Real::INFINITY);
    let mut hi = -lo;
    for p in &points {
        for k in 0..3 {
            lo.0[k] = lo.0[k].min(p.0[k]);
            hi.0[k] = hi.0[k].max(p.0[k]);
        }
    }
    if points.is_empty() || !(lo.is_finite() && hi.is_finite()) {
        return Err(MeshError::NoFiniteVertices {
            file: name.to_string(),
        });
    }
    Ok((lo, hi))
}

fn stl_points(bytes: &[u8]) -> Result<Vec<Vec3>, MeshError> {
    // Binary: 80-byte header, a u32 count, 50 bytes a triangle. An ASCII file
    // starts with "solid" but so do some binary headers: the size decides.
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if count.checked_mul(50).and_then(|n| n.checked_add(84)) == Some(bytes.len()) {
            let mut out = Vec::with_capacity(3 * count);
            for t in 0..count {
                let base = 84 + 50 * t + 12;
                for v in 0..3 {
                    let at = base + 12 * v;
                    let f = |k: usize| {
                        let b = &bytes[at + 4 * k..at + 4 * k + 4];
                        f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as Real
                    };
                    out.push(Vec3::new(f(0), f(1), f(2)));
                }
            }
            return Ok(out);
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| MeshError::NotStl)?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        if it.next() == Some("vertex") {
            out.push(three(it, n + 1)?);
        }
    }
    Ok(out)
}

fn obj_points(bytes: &[u8]) -> Result<Vec<Vec3>, MeshError> {
    let text = std::str::from_utf8(bytes).map_err(|_| MeshError::ObjNotText)?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        if it.next() == Some("v") {
            out.push(three(it, n + 1)?);
        }
    }
    Ok(out)
}

fn three<'a>(mut it: impl Iterator<Item = &'a str>, line: usize) -> Result<Vec3, MeshError> {
    let mut v = Vec3::ZERO;
    for k in 0..3 {
        v.0[k] = it
            .next()
            .and_then(|s| s.parse::<Real>().ok())
            .filter(|x| x.is_finite())
            .ok_or(MeshError::BadVertex { line })?;
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stl_binary_and_ascii_and_obj_bounds() {
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&1u32.to_le_bytes());
        bin.extend_from_slice(&[0u8; 12]);
        for v in [[0.0f32, 0.0, 0.0], [1.0, 2.0, 0.0], [-1.0, 0.5, 3.0]] {
            for x in v {
                bin.extend_from_slice(&x.to_le_bytes());
            }
        }
        bin.extend_from_slice(&[0, 0]);
        let (lo, hi) = mesh_bounds(&bin, "a.STL").unwrap();
        assert_eq!(
            (lo, hi),
            (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 3.0))
        );
        let ascii = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 0 0\nvertex 0 1 -1\nendloop\nendfacet\nendsolid x\n";
        let (lo, hi) = mesh_bounds(ascii.as_bytes(), "b.stl").unwrap();
        assert_eq!(
            (lo, hi),
            (Vec3::new(0.0, 0.0, -1.0), Vec3::new(2.0, 1.0, 0.0))
        );
        let obj = "# cube corner\nv 0 0 0\nv 0.5 -0.5 2\nvn 0 0 1\nf 1 2 1\n";
        let (lo, hi) = mesh_bounds(obj.as_bytes(), "c.obj").unwrap();
        assert_eq!(
            (lo, hi),
            (Vec3::new(0.0, -0.5, 0.0), Vec3::new(0.5, 0.0, 2.0))
        );
        assert!(mesh_bounds(b"solid x\nvertex 1 nan 0\n", "d.stl").is_err());
        assert!(mesh_bounds(b"", "e.obj").is_err());
        assert!(matches!(
            mesh_bounds(b"x", "f.dae"),
            Err(MeshError::Format { extension, .. }) if extension == "dae"
        ));
        assert!(mesh_bounds(&[0xFF; 90], "g.stl").is_err());
    }
}
