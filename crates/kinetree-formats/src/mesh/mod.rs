//! Mesh files into the core's [`TriangleMesh`]: STL (binary and ASCII),
//! Wavefront OBJ (with its MTL colours), COLLADA and MuJoCo's binary MSH.
//! One reader for every user of meshes: MJCF's mesh assets, URDF's
//! collision stand-ins and visuals, pictures and the viewer.

mod dae;
mod msh;
mod obj;
mod stl;
mod xml_tree;

use std::fmt;

use kinetree::math::Vec3;
use kinetree::mesh::TriangleMesh;
use kinetree::visual::Rgba;

/// The longest piece of a file's text an error message quotes.
const QUOTED: usize = 40;

/// At most [`QUOTED`] characters of `s`.
pub(crate) fn short(s: &str) -> String {
    match s.char_indices().nth(QUOTED) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// One coloured piece of a visual mesh: a COLLADA primitive, an OBJ
/// material group, or a whole STL.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshPart {
    /// The geometry's or material's name in the file.
    pub name: String,
    /// Metres, z up (COLLADA's unit and up axis applied; other formats as stored).
    pub mesh: TriangleMesh,
    /// The file's colour for it, if it gives one.
    pub color: Option<Rgba>,
}

/// A visual mesh and what of it was not drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct VisualMesh {
    /// Its coloured pieces.
    pub parts: Vec<MeshPart>,
    /// What the file holds that is not drawn, or colours that could not be read.
    pub notes: Vec<String>,
}

/// Reads a mesh for drawing: its format told by the extension of `name`,
/// an OBJ's material library read through `read` (by the name the OBJ
/// gives, relative to the OBJ).
pub fn read_visual_mesh(
    bytes: &[u8],
    name: &str,
    read: &dyn Fn(&str) -> Result<Vec<u8>, String>,
) -> Result<VisualMesh, MeshError> {
    let lower = name.to_ascii_lowercase();
    let located = |e: MeshError| MeshError::In {
        file: name.to_string(),
        error: Box::new(e),
    };
    let (parts, notes) = if lower.ends_with(".dae") {
        dae::read(bytes).map_err(located)?
    } else if lower.ends_with(".obj") {
        let file = obj::read(bytes).map_err(located)?;
        obj::colour_groups(file, read)
    } else {
        let file = read_mesh(bytes, name).map_err(located)?;
        (
            vec![MeshPart {
                name: name.to_string(),
                mesh: file.mesh,
                color: None,
            }],
            Vec::new(),
        )
    };
    let parts: Vec<MeshPart> = parts
        .into_iter()
        .filter(|p| !p.mesh.triangles.is_empty())
        .collect();
    if parts.is_empty() {
        return Err(MeshError::NoFiniteVertices {
            file: name.to_string(),
        });
    }
    Ok(VisualMesh { parts, notes })
}

/// A mesh as its file gives it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshFile {
    /// Vertices in the file's units and its triangles.
    pub mesh: TriangleMesh,
    /// For an OBJ file of several objects (`o`/`g`): how many triangles
    /// the first one has (MuJoCo reads only the first).
    pub first_object_triangles: Option<usize>,
    /// For an OBJ file: each `usemtl`, as the first triangle it colours and the material's name.
    pub materials: Vec<(usize, String)>,
    /// For an OBJ file: the material libraries (`mtllib`) it names.
    pub material_libraries: Vec<String>,
}

/// Why a mesh file could not be read.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// Not `.stl`, `.obj` or `.msh`.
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
    /// A face naming a vertex that does not exist, or fewer than three.
    BadFace {
        /// Its line, from 1.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// An MSH file whose header or size is wrong.
    BadMsh(String),
    /// A COLLADA file that breaks the format: what, and in which element.
    Dae(String),
    /// An error in a file, named.
    In {
        /// The file's name.
        file: String,
        /// What is wrong in it.
        error: Box<MeshError>,
    },
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::Format { file, extension } => write!(
                f,
                "`{file}`: only STL, OBJ, COLLADA (.dae, for drawing) and MSH meshes are read (not {extension})"
            ),
            MeshError::NoFiniteVertices { file } => write!(f, "`{file}`: no finite vertices"),
            MeshError::NotStl => {
                f.write_str("neither a binary STL (size does not match its count) nor ASCII")
            }
            MeshError::ObjNotText => f.write_str("an OBJ file must be text"),
            MeshError::BadVertex { line } => {
                write!(f, "line {line}: expected three finite coordinates")
            }
            MeshError::BadFace { line, reason } => write!(f, "line {line}: {reason}"),
            MeshError::BadMsh(reason) => write!(f, "MSH file: {reason}"),
            MeshError::Dae(reason) => write!(f, "COLLADA: {reason}"),
            MeshError::In { file, error } => write!(f, "`{file}`: {error}"),
        }
    }
}

impl std::error::Error for MeshError {}

/// Reads a mesh file, its format told by the extension of `name`.
pub fn read_mesh(bytes: &[u8], name: &str) -> Result<MeshFile, MeshError> {
    let lower = name.to_ascii_lowercase();
    let file = if lower.ends_with(".stl") {
        MeshFile {
            mesh: stl::read(bytes)?,
            ..MeshFile::default()
        }
    } else if lower.ends_with(".obj") {
        obj::read(bytes)?
    } else if lower.ends_with(".msh") {
        MeshFile {
            mesh: msh::read(bytes)?,
            ..MeshFile::default()
        }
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
    if file.mesh.vertices.is_empty() || file.mesh.vertices.iter().any(|v| !v.is_finite()) {
        return Err(MeshError::NoFiniteVertices {
            file: name.to_string(),
        });
    }
    Ok(file)
}

/// Smallest and largest coordinates of the vertices, in the file's units.
pub fn mesh_bounds(bytes: &[u8], name: &str) -> Result<(Vec3, Vec3), MeshError> {
    read_mesh(bytes, name)?
        .mesh
        .bounds()
        .ok_or_else(|| MeshError::NoFiniteVertices {
            file: name.to_string(),
        })
}

/// Three finite coordinates from `it` (a vertex line's rest), kept to
/// single precision as every mesh format here (and MuJoCo) stores them.
fn three<'a>(mut it: impl Iterator<Item = &'a [u8]>, line: usize) -> Result<Vec3, MeshError> {
    let mut v = Vec3::ZERO;
    for k in 0..3 {
        v.0[k] = it
            .next()
            .and_then(parse_real)
            .map(single)
            .filter(|x| x.is_finite())
            .ok_or(MeshError::BadVertex { line })?;
    }
    Ok(v)
}

/// Powers of ten that `f64` holds exactly.
const EXACT_POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];
/// Digits whose integer is below 2⁵³, so that `f64` holds it exactly.
const EXACT_DIGITS: usize = 15;

/// A number as `str::parse::<f64>` reads it. Plain decimals (`-0.0125`)
/// of at most 15 digits take the short way: the digits and the power of
/// ten are both exact in `f64`, so one division rounds correctly (Clinger's
/// fast path); anything else (exponents, more digits) goes to the standard
/// parser. Mesh files are mostly such numbers.
pub(crate) fn parse_real(bytes: &[u8]) -> Option<f64> {
    let standard = || std::str::from_utf8(bytes).ok()?.parse().ok();
    let (negative, body) = match bytes.first() {
        Some(b'-') => (true, &bytes[1..]),
        Some(b'+') => (false, &bytes[1..]),
        _ => (false, bytes),
    };
    let mut mantissa: u64 = 0;
    let (mut digits, mut decimals, mut point) = (0usize, 0usize, false);
    for &b in body {
        let d = b.wrapping_sub(b'0');
        if d < 10 {
            mantissa = mantissa * 10 + u64::from(d);
            digits += 1;
            decimals += usize::from(point);
            if digits > EXACT_DIGITS {
                return standard();
            }
        } else if b == b'.' && !point {
            point = true;
        } else {
            return standard();
        }
    }
    if digits == 0 {
        return standard();
    }
    let magnitude = mantissa as f64 / EXACT_POWERS_OF_TEN[decimals];
    Some(if negative { -magnitude } else { magnitude })
}

/// The value of a word of 1 to `max_digits` (at most 19) ASCII digits,
/// else `None`, without the general number parser (an OBJ's face
/// indices; COLLADA's `<p>` lists have a one-pass loop of their own, as
/// they are half of a file's text).
fn unsigned(word: &[u8], max_digits: usize) -> Option<u64> {
    if word.is_empty() || word.len() > max_digits.min(19) {
        return None;
    }
    word.iter().try_fold(0u64, |v, &b| {
        let d = b.wrapping_sub(b'0');
        (d < 10).then(|| v * 10 + u64::from(d))
    })
}

/// The lines of a text file's bytes, and the words of a line (split on
/// ASCII bytes, which in UTF-8 text leaves each piece UTF-8 too): faster
/// than `str`'s splitters on the short lines mesh files are made of.
fn lines(text: &[u8]) -> impl Iterator<Item = &[u8]> {
    text.split(|&b| b == b'\n')
}

/// The words of a line, as `lines` says.
fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(u8::is_ascii_whitespace)
        .filter(|w| !w.is_empty())
}

/// A coordinate rounded to the nearest `f32`, as mesh files store it.
pub fn single(x: f64) -> f64 {
    x as f32 as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded decimals of every length around the short way's limit read
    /// as the standard parser reads them, bit for bit, and so do the
    /// forms it leaves to that parser.
    #[test]
    fn reals_read_as_the_standard_parser_reads_them() {
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = |n: u64| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) % n
        };
        for _ in 0..20_000 {
            let digits = 1 + next(19) as usize;
            let mut s = String::new();
            if next(2) == 0 {
                s.push('-');
            }
            let point = next(digits as u64 + 1) as usize;
            for k in 0..digits {
                if k == point {
                    s.push('.');
                }
                s.push(char::from(b'0' + next(10) as u8));
            }
            let std: Option<f64> = s.parse().ok();
            assert_eq!(
                parse_real(s.as_bytes()).map(f64::to_bits),
                std.map(f64::to_bits),
                "{s}"
            );
        }
        for s in [
            "1e-3", "+2.5", "5.", ".5", "-", ".", "1.2.3", "inf", "NaN", "0x1", "", "-0",
        ] {
            let std: Option<f64> = s.parse().ok();
            assert_eq!(
                parse_real(s.as_bytes()).map(f64::to_bits),
                std.map(f64::to_bits),
                "{s}"
            );
        }
    }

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
