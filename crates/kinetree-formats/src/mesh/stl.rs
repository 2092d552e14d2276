//! STL: binary (80-byte header, a triangle count, 50 bytes a triangle) or
//! ASCII (`facet … outer loop vertex x y z ×3 endloop endfacet`).

use kinetree::math::Vec3;
use kinetree::mesh::TriangleMesh;

use super::{lines, three, words, MeshError};

pub(super) fn read(bytes: &[u8]) -> Result<TriangleMesh, MeshError> {
    // An ASCII file starts with "solid" but so do some binary headers: the size decides.
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if count.checked_mul(50).and_then(|n| n.checked_add(84)) == Some(bytes.len()) {
            return Ok(binary(bytes, count));
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| MeshError::NotStl)?;
    let mut mesh = TriangleMesh::default();
    for (n, line) in lines(bytes).enumerate() {
        let mut it = words(line);
        if it.next() == Some(b"vertex") {
            mesh.vertices.push(three(it, n + 1)?);
        }
    }
    if mesh.vertices.len() % 3 != 0 {
        return Err(MeshError::BadFace {
            line: text.lines().count(),
            reason: format!(
                "{} vertices do not make whole triangles",
                mesh.vertices.len()
            ),
        });
    }
    mesh.triangles = (0..mesh.vertices.len() as u32 / 3)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Ok(mesh)
}

fn binary(bytes: &[u8], count: usize) -> TriangleMesh {
    let mut mesh = TriangleMesh {
        vertices: Vec::with_capacity(3 * count),
        triangles: Vec::with_capacity(count),
    };
    for t in 0..count {
        let base = 84 + 50 * t + 12;
        for v in 0..3 {
            let at = base + 12 * v;
            let f = |k: usize| {
                let b = &bytes[at + 4 * k..at + 4 * k + 4];
                f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
            };
            mesh.vertices.push(Vec3::new(f(0), f(1), f(2)));
        }
        let i = 3 * t as u32;
        mesh.triangles.push([i, i + 1, i + 2]);
    }
    mesh
}
