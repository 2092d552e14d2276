//! COLLADA (`.dae`), as Blender, SketchUp and the ROS tools write it: the
//! visual scene's nodes (`matrix`, `translate`, `rotate`, `scale`, nested
//! and instanced), their geometries' `triangles`, `polylist`, `polygons`,
//! `trifans` and `tristrips`, each primitive's material colour (the
//! effect's diffuse), and the asset's unit and up axis, so that what comes
//! out is in metres with z up. Lines and points have no surface: they are
//! counted and reported, not drawn.

use std::collections::HashMap;

use super::xml_tree::{Node, Tree};
use kinetree::math::{affine, linear_part, mul4, transform_point4, Mat3, Mat4, Vec3, IDENTITY4};
use kinetree::mesh::TriangleMesh;
use kinetree::visual::Rgba;

use super::{MeshError, MeshPart};

/// Digits of the largest index (`u32::MAX` has ten).
const MAX_INDEX_DIGITS: usize = 10;
/// Nested `instance_node`s deeper than this are a cycle.
const MAX_NODE_DEPTH: usize = 64;

/// The parts of a COLLADA document and the notes on what was not drawn.
pub(super) fn read(bytes: &[u8]) -> Result<(Vec<MeshPart>, Vec<String>), MeshError> {
    let text = std::str::from_utf8(bytes).map_err(|_| dae("the file is not UTF-8 text"))?;
    let doc = Tree::parse(text).map_err(|e| dae(format!("not XML: {e}")))?;
    let root = doc.root();
    if !root.has_tag_name("COLLADA") {
        return Err(dae(format!(
            "the root element is <{}>, not <COLLADA>",
            root.name()
        )));
    }
    let mut by_id = HashMap::new();
    for n in root.descendants() {
        if let Some(id) = n.attribute("id") {
            by_id.insert(id, n);
        }
    }
    let reader = Reader {
        by_id,
        notes: Vec::new(),
    };
    let asset = child(root, "asset");
    let metres = asset
        .and_then(|a| child(a, "unit"))
        .and_then(|u| u.attribute("meter"))
        .map_or(Ok(1.0), |m| {
            m.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| dae(format!("<unit meter=\"{m}\">: expected a positive number")))
        })?;
    let up = asset
        .and_then(|a| child(a, "up_axis"))
        .and_then(|u| u.text())
        .unwrap_or("Y_UP")
        .trim();
    // Turns the file's up axis to z (COLLADA's default is Y_UP).
    let to_z_up = match up {
        "Z_UP" => Mat3::IDENTITY,
        "Y_UP" => Mat3([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
        "X_UP" => Mat3([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
        other => {
            return Err(dae(format!(
                "<up_axis>{other}</up_axis>: expected X_UP, Y_UP or Z_UP"
            )))
        }
    };
    let top = affine(&(to_z_up * Mat3::IDENTITY.scale(metres)), Vec3::ZERO);
    let mut reader = reader;
    let mut parts = Vec::new();
    let scene = child(root, "scene")
        .and_then(|s| child(s, "instance_visual_scene"))
        .map(|i| reader.target(i, "url", "<instance_visual_scene>"))
        .transpose()?;
    match scene {
        Some(scene) => {
            for node in scene.children().filter(|n| n.has_tag_name("node")) {
                reader.node(node, &top, 0, &mut parts)?;
            }
        }
        // No scene: every geometry as it is, as viewers do.
        None => {
            let geometries: Vec<Node> = root
                .descendants()
                .filter(|n| n.has_tag_name("geometry"))
                .collect();
            for g in geometries {
                reader.geometry(g, &top, &HashMap::new(), &mut parts)?;
            }
        }
    }
    Ok((parts, reader.notes))
}

fn dae(msg: impl Into<String>) -> MeshError {
    MeshError::Dae(msg.into())
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name(tag))
}

/// What a `<p>` or an array holds: numbers separated by white space.
fn numbers<T: std::str::FromStr>(text: &str, what: &str) -> Result<Vec<T>, MeshError> {
    text.split_ascii_whitespace()
        .map(|s| {
            s.parse::<T>().map_err(|_| {
                dae(format!(
                    "{what}: `{}` is not a number",
                    crate::mesh::short(s)
                ))
            })
        })
        .collect()
}

/// The numbers of a `<float_array>`, by the short way for plain decimals.
fn reals(text: &str, what: &str) -> Result<Vec<f64>, MeshError> {
    let mut out = Vec::with_capacity(text.len() / 8);
    for word in super::words(text.as_bytes()) {
        match super::parse_real(word) {
            Some(x) => out.push(x),
            None => {
                return Err(dae(format!(
                    "{what}: `{}` is not a number",
                    crate::mesh::short(&String::from_utf8_lossy(word))
                )))
            }
        }
    }
    Ok(out)
}

/// The indices of a `<p>` or `<vcount>`: decimal digits separated by
/// white space, read without the general number parser (they are half of a
/// mesh file's text).
fn indices(text: &str, what: &str) -> Result<Vec<u32>, MeshError> {
    let mut out = Vec::with_capacity(text.len() / 4);
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        // Wrapping is harmless: more than `MAX_INDEX_DIGITS` is refused below.
        let mut value: u64 = 0;
        while let Some(digit) = bytes
            .get(i)
            .map(|b| b.wrapping_sub(b'0'))
            .filter(|&d| d < 10)
        {
            value = value.wrapping_mul(10).wrapping_add(u64::from(digit));
            i += 1;
        }
        let ends_well = bytes.get(i).is_none_or(u8::is_ascii_whitespace);
        match u32::try_from(value) {
            Ok(v) if ends_well && i > start && i - start <= MAX_INDEX_DIGITS => out.push(v),
            _ => {
                let end = text[start..]
                    .find(|c: char| c.is_ascii_whitespace())
                    .map_or(text.len(), |e| start + e);
                return Err(dae(format!(
                    "{what}: `{}` is not an index",
                    crate::mesh::short(&text[start..end])
                )));
            }
        }
    }
    Ok(out)
}

struct Reader<'a, 'i> {
    by_id: HashMap<&'a str, Node<'a, 'i>>,
    notes: Vec<String>,
}

impl<'a, 'i> Reader<'a, 'i> {
    /// The element a `#id` reference in attribute `attr` names.
    fn target(&self, n: Node<'a, 'i>, attr: &str, what: &str) -> Result<Node<'a, 'i>, MeshError> {
        let url = n
            .attribute(attr)
            .ok_or_else(|| dae(format!("{what} has no `{attr}`")))?;
        let id = url.strip_prefix('#').unwrap_or(url);
        self.by_id.get(id).copied().ok_or_else(|| {
            dae(format!(
                "{what} names `{}`, which the file does not have",
                crate::mesh::short(url)
            ))
        })
    }

    /// A node's transform and its geometries, then its children.
    fn node(
        &mut self,
        node: Node<'a, 'i>,
        parent: &Mat4,
        depth: usize,
        parts: &mut Vec<MeshPart>,
    ) -> Result<(), MeshError> {
        if depth > MAX_NODE_DEPTH {
            return Err(dae(format!(
                "nodes nest deeper than {MAX_NODE_DEPTH} (an <instance_node> cycle?)"
            )));
        }
        let mut world = *parent;
        for t in node.children() {
            let name = t.name();
            let local = match name {
                "matrix" => {
                    let v: Vec<f64> = numbers(t.text().unwrap_or(""), "<matrix>")?;
                    if v.len() != 16 {
                        return Err(dae(format!("<matrix> has {} numbers, not 16", v.len())));
                    }
                    let mut m = IDENTITY4;
                    for (r, row) in m.iter_mut().enumerate() {
                        row.copy_from_slice(&v[4 * r..4 * r + 4]);
                    }
                    m
                }
                "translate" => {
                    let v = three(t, "<translate>")?;
                    affine(&Mat3::IDENTITY, v)
                }
                "rotate" => {
                    let v: Vec<f64> = numbers(t.text().unwrap_or(""), "<rotate>")?;
                    let [x, y, z, angle] = v[..] else {
                        return Err(dae(format!("<rotate> has {} numbers, not 4", v.len())));
                    };
                    let axis = Vec3::new(x, y, z).normalized().unwrap_or(Vec3::Z);
                    affine(&Mat3::from_axis_angle(axis, angle.to_radians()), Vec3::ZERO)
                }
                "scale" => {
                    let s = three(t, "<scale>")?;
                    affine(
                        &Mat3([[s[0], 0.0, 0.0], [0.0, s[1], 0.0], [0.0, 0.0, s[2]]]),
                        Vec3::ZERO,
                    )
                }
                _ => continue,
            };
            world = mul4(&world, &local);
        }
        if world.iter().flatten().any(|x| !x.is_finite()) {
            return Err(dae("a node's transform is not finite"));
        }
        for c in node.children() {
            match c.name() {
                "instance_geometry" => {
                    let g = self.target(c, "url", "<instance_geometry>")?;
                    let mut bound = HashMap::new();
                    for m in c
                        .descendants()
                        .filter(|m| m.has_tag_name("instance_material"))
                    {
                        if let (Some(symbol), Ok(material)) = (
                            m.attribute("symbol"),
                            self.target(m, "target", "<instance_material>"),
                        ) {
                            bound.insert(symbol.to_string(), self.color(material));
                        }
                    }
                    self.geometry(g, &world, &bound, parts)?;
                }
                "instance_node" => {
                    let n = self.target(c, "url", "<instance_node>")?;
                    self.node(n, &world, depth + 1, parts)?;
                }
                "node" => self.node(c, &world, depth + 1, parts)?,
                "instance_controller" | "instance_camera" | "instance_light" => {
                    self.notes.push(format!("<{}> is not drawn", c.name()))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// A material's diffuse colour, if its effect gives one (a texture gives none).
    fn color(&self, material: Node) -> Option<Rgba> {
        let effect = self
            .target(
                child(material, "instance_effect")?,
                "url",
                "<instance_effect>",
            )
            .ok()?;
        let diffuse = effect.descendants().find(|n| n.has_tag_name("diffuse"))?;
        let c: Vec<f32> = numbers(child(diffuse, "color")?.text()?, "<color>").ok()?;
        let rgba = [c.first()?, c.get(1)?, c.get(2)?].map(|x| x.clamp(0.0, 1.0));
        let alpha = c.get(3).copied().unwrap_or(1.0).clamp(0.0, 1.0);
        Some([rgba[0], rgba[1], rgba[2], alpha])
    }

    /// A geometry's surface primitives, through `world`.
    fn geometry(
        &mut self,
        g: Node<'a, 'i>,
        world: &Mat4,
        materials: &HashMap<String, Option<Rgba>>,
        parts: &mut Vec<MeshPart>,
    ) -> Result<(), MeshError> {
        let gname = g.attribute("id").unwrap_or("geometry").to_string();
        let Some(mesh) = child(g, "mesh") else {
            self.notes.push(format!(
                "geometry `{gname}` is not a <mesh> (spline or brep): not drawn"
            ));
            return Ok(());
        };
        for p in mesh.children() {
            let kind = p.name();
            let what = format!("<{kind}> in geometry `{gname}`");
            match kind {
                "triangles" | "polylist" | "polygons" | "trifans" | "tristrips" => {}
                "lines" | "linestrips" => {
                    self.notes
                        .push(format!("{what}: lines have no surface and are not drawn"));
                    continue;
                }
                _ => continue,
            }
            let (positions, offset, stride) = self.vertex_input(p, &what)?;
            let vertices: Vec<Vec3> = positions
                .iter()
                .map(|v| Vec3(transform_point4(world, v.0)))
                .collect();
            let corner = |index: &[u32], k: usize| -> Result<u32, MeshError> {
                let i = index
                    .get(k * stride + offset)
                    .copied()
                    .ok_or_else(|| dae(format!("{what}: <p> ends inside a vertex")))?;
                if (i as usize) < vertices.len() {
                    Ok(i)
                } else {
                    Err(dae(format!(
                        "{what}: index {i} is past the {} positions",
                        vertices.len()
                    )))
                }
            };
            let mut triangles = Vec::new();
            let lists: Vec<Node> = p.children().filter(|c| c.has_tag_name("p")).collect();
            let vcount: Option<Vec<u32>> = child(p, "vcount")
                .map(|v| indices(v.text().unwrap_or(""), &format!("{what} <vcount>")))
                .transpose()?;
            for list in &lists {
                let index = indices(list.text().unwrap_or(""), &format!("{what} <p>"))?;
                let corners = index.len() / stride;
                match kind {
                    "triangles" => {
                        for t in 0..corners / 3 {
                            triangles.push([
                                corner(&index, 3 * t)?,
                                corner(&index, 3 * t + 1)?,
                                corner(&index, 3 * t + 2)?,
                            ]);
                        }
                    }
                    "polylist" => {
                        let counts = vcount
                            .as_deref()
                            .ok_or_else(|| dae(format!("{what} has no <vcount>")))?;
                        let mut at = 0;
                        for &n in counts {
                            let n = n as usize;
                            fan(&mut triangles, at, n, |k| corner(&index, k))?;
                            at += n;
                        }
                    }
                    "polygons" | "trifans" => {
                        fan(&mut triangles, 0, corners, |k| corner(&index, k))?
                    }
                    _ => {
                        for k in 2..corners {
                            let (a, b, c) = (
                                corner(&index, k - 2)?,
                                corner(&index, k - 1)?,
                                corner(&index, k)?,
                            );
                            triangles.push(if k % 2 == 0 { [a, b, c] } else { [b, a, c] });
                        }
                    }
                }
            }
            if triangles.is_empty() {
                continue;
            }
            // A mirroring transform turns faces inside out: turn them back.
            if determinant(&linear_part(world)) < 0.0 {
                triangles.iter_mut().for_each(|t| t.swap(1, 2));
            }
            let color = p
                .attribute("material")
                .and_then(|s| materials.get(s).copied().flatten())
                .or_else(|| {
                    p.attribute("material")
                        .and_then(|s| self.by_id.get(s).copied())
                        .and_then(|m| self.color(m))
                });
            parts.push(MeshPart {
                name: gname.clone(),
                mesh: TriangleMesh {
                    vertices: vertices.clone(),
                    triangles,
                },
                color,
            });
        }
        Ok(())
    }

    /// The positions a primitive's `VERTEX` input names, its offset in
    /// each corner's indices and the number of indices per corner.
    fn vertex_input(
        &self,
        p: Node<'a, 'i>,
        what: &str,
    ) -> Result<(Vec<Vec3>, usize, usize), MeshError> {
        let mut stride = 1;
        let mut vertex = None;
        for input in p.children().filter(|c| c.has_tag_name("input")) {
            let offset: usize = input
                .attribute("offset")
                .unwrap_or("0")
                .parse()
                .map_err(|_| dae(format!("{what}: an <input> offset is not a number")))?;
            stride = stride.max(offset + 1);
            if input.attribute("semantic") == Some("VERTEX") {
                vertex = Some((input, offset));
            }
        }
        let (input, offset) = vertex.ok_or_else(|| dae(format!("{what} has no VERTEX <input>")))?;
        let vertices = self.target(input, "source", &format!("{what}: the VERTEX <input>"))?;
        let source = if vertices.has_tag_name("vertices") {
            let pos = vertices
                .children()
                .find(|c| c.has_tag_name("input") && c.attribute("semantic") == Some("POSITION"))
                .ok_or_else(|| dae(format!("{what}: <vertices> has no POSITION <input>")))?;
            self.target(pos, "source", &format!("{what}: the POSITION <input>"))?
        } else {
            vertices
        };
        Ok((self.positions(source, what)?, offset, stride))
    }

    /// The points of a `<source>`: its float array read through its accessor.
    fn positions(&self, source: Node, what: &str) -> Result<Vec<Vec3>, MeshError> {
        let sid = source.attribute("id").unwrap_or("?");
        let array = child(source, "float_array")
            .ok_or_else(|| dae(format!("{what}: source `{sid}` has no <float_array>")))?;
        let values = reals(array.text().unwrap_or(""), &format!("source `{sid}`"))?;
        let accessor = source.descendants().find(|n| n.has_tag_name("accessor"));
        let attr = |name: &str, default: usize| -> Result<usize, MeshError> {
            accessor
                .and_then(|a| a.attribute(name))
                .map_or(Ok(default), |v| {
                    v.parse().map_err(|_| {
                        dae(format!("source `{sid}`: accessor `{name}` is not a number"))
                    })
                })
        };
        let stride = attr("stride", 3)?;
        let count = attr("count", values.len() / stride.max(1))?;
        let first = attr("offset", 0)?;
        if stride < 3 || first + count.saturating_sub(1) * stride + 3 > values.len() && count > 0 {
            return Err(dae(format!(
                "source `{sid}`: {count} points of stride {stride} need more than its {} numbers",
                values.len()
            )));
        }
        let points: Vec<Vec3> = (0..count)
            .map(|k| {
                let i = first + k * stride;
                Vec3::new(values[i], values[i + 1], values[i + 2])
            })
            .collect();
        if points.iter().any(|p| !p.is_finite()) {
            return Err(dae(format!("source `{sid}`: a position is not finite")));
        }
        Ok(points)
    }
}

/// Three numbers of an element's text.
fn three(n: Node, what: &str) -> Result<Vec3, MeshError> {
    let v: Vec<f64> = numbers(n.text().unwrap_or(""), what)?;
    match v[..] {
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(dae(format!("{what} has {} numbers, not 3", v.len()))),
    }
}

/// Triangles fanning out from the first of `n` corners starting at `at`.
fn fan(
    out: &mut Vec<[u32; 3]>,
    at: usize,
    n: usize,
    corner: impl Fn(usize) -> Result<u32, MeshError>,
) -> Result<(), MeshError> {
    for k in 1..n.saturating_sub(1) {
        out.push([corner(at)?, corner(at + k)?, corner(at + k + 1)?]);
    }
    Ok(())
}

fn determinant(m: &Mat3) -> f64 {
    m.col(0).dot(m.col(1).cross(m.col(2)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square as two primitives (a polylist quad in red, a triangle
    /// set in the default), in centimetres with y up, under a node that
    /// moves it 100 cm along x.
    const SQUARE: &str = r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Y_UP</up_axis></asset>
  <library_effects><effect id="red-fx"><profile_COMMON><technique sid="common"><lambert>
    <diffuse><color>1 0 0 1</color></diffuse></lambert></technique></profile_COMMON></effect></library_effects>
  <library_materials><material id="red"><instance_effect url="#red-fx"/></material></library_materials>
  <library_geometries><geometry id="sq"><mesh>
    <source id="pos"><float_array id="pos-a" count="12">0 0 0 10 0 0 10 10 0 0 10 0</float_array>
      <technique_common><accessor source="#pos-a" count="4" stride="3"/></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#pos"/></vertices>
    <polylist material="m" count="1"><input semantic="VERTEX" source="#v" offset="0"/>
      <input semantic="NORMAL" source="#pos" offset="1"/><vcount>4</vcount><p>0 0 1 0 2 0 3 0</p></polylist>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 2 3</p></triangles>
    <lines count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1</p></lines>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><translate>100 0 0</translate>
    <instance_geometry url="#sq"><bind_material><technique_common>
      <instance_material symbol="m" target="#red"/></technique_common></bind_material></instance_geometry>
  </node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##;

    #[test]
    fn units_up_axis_nodes_primitives_and_colours() {
        let (parts, notes) = read(SQUARE.as_bytes()).unwrap();
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0].mesh.triangles.len(), 2, "a quad is two triangles");
        assert_eq!(parts[0].color, Some([1.0, 0.0, 0.0, 1.0]));
        assert_eq!(parts[1].color, None);
        // (10, 10, 0) cm with y up, moved 100 cm along x: (1.1, 0, 0.1) m with z up.
        let p = parts[0].mesh.vertices[2];
        assert!((p - Vec3::new(1.1, 0.0, 0.1)).norm() < 1e-12, "{p:?}");
        assert!(notes.iter().any(|n| n.contains("lines")), "{notes:?}");
    }

    /// Character references, predefined entities, CDATA and comments in
    /// text read as the text they stand for.
    #[test]
    fn references_cdata_and_comments_in_text() {
        let written = SQUARE
            .replace(
                "<up_axis>Y_UP</up_axis>",
                "<up_axis><![CDATA[Z_UP]]></up_axis>",
            )
            .replace(
                ">0 0 0 10 0 0 10 10 0 0 10 0<",
                ">0 0 0 1&#x30; 0 0 <!-- corner -->10 10 0 0 1&#48; 0<",
            )
            .replace("id=\"n\"", "id=\"n&amp;m\"");
        let parts = read(written.as_bytes()).map(|(p, _)| p);
        // (10, 10, 0) cm, z up as written, moved 100 cm along x.
        let moved = Vec3::new(1.1, 0.1, 0.0);
        assert!(
            parts
                .as_ref()
                .is_ok_and(|p| p.len() == 2 && (p[0].mesh.vertices[2] - moved).norm() < 1e-12),
            "{parts:?}"
        );
    }

    #[test]
    fn broken_files_name_what_is_wrong() {
        for (from, to, needle) in [
            (
                "source=\"#pos\"/></vertices>",
                "source=\"#gone\"/></vertices>",
                "`#gone`",
            ),
            (
                "<p>0 2 3</p>",
                "<p>0 2 9</p>",
                "index 9 is past the 4 positions",
            ),
            (
                "<vcount>4</vcount>",
                "",
                "<polylist> in geometry `sq` has no <vcount>",
            ),
            (
                "count=\"4\" stride=\"3\"",
                "count=\"5\" stride=\"3\"",
                "5 points of stride 3",
            ),
            (
                "<translate>100 0 0</translate>",
                "<translate>100 0</translate>",
                "<translate> has 2 numbers",
            ),
            ("<up_axis>Y_UP</up_axis>", "<up_axis>W_UP</up_axis>", "W_UP"),
            (
                "0 10 0</float_array>",
                "0 1x 0</float_array>",
                "`1x` is not a number",
            ),
            ("</COLLADA>", "", "not XML: <COLLADA> is not closed"),
            ("</mesh></geometry>", "</geometry></mesh>", "not XML"),
            (
                "</COLLADA>",
                "</COLLADA><COLLADA/>",
                "a second root element",
            ),
            (
                "0 10 0</float_array>",
                "0 10 &bogus;</float_array>",
                "&bogus;",
            ),
            ("<asset>", "<asset attr=\"x>", "not XML"),
        ] {
            let broken = SQUARE.replace(from, to);
            let e = read(broken.as_bytes()).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
        }
    }
}
