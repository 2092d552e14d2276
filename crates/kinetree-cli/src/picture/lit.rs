//! Lit pictures of a model's shapes: each visual placed by forward
//! kinematics, its triangles shaded (a sky/ground hemisphere, a key light
//! from above the viewer's shoulder, a touch of specular) and rasterized
//! with depth over a floor grid.

use kinetree::math::{Real, Vec3};
use kinetree::visual::{shape_triangles, Rgba, Visual, VisualShape};
use kinetree::Data;

use super::raster::{Corner, Raster};
use super::skeleton::{nice_step, Camera};

/// The background, light grey-blue.
const BACKGROUND: [f32; 3] = [0.96, 0.97, 0.98];
/// The grid lines' colour.
const GRID: [f32; 3] = [0.80, 0.81, 0.83];
/// Light from the sky and from the ground (the hemisphere's two ends).
const SKY: f32 = 0.50;
const GROUND: f32 = 0.22;
/// The key light's strength, and the specular highlight's strength and tightness.
const KEY: f32 = 0.62;
const SPECULAR: f32 = 0.18;
const SHININESS: i32 = 24;
/// Grid lines this many pixels wide.
const GRID_LINE_PX: Real = 1.2;

/// One world-space triangle and its colour.
pub type Triangle = ([Vec3; 3], Rgba);

/// The triangles of `visuals` at the pose FK left in `data`.
pub fn posed_triangles(data: &Data, visuals: &[Visual], out: &mut Vec<Triangle>) {
    for v in visuals {
        let Some(body) = data.world_from_joint.get(v.joint) else {
            continue;
        };
        let pose = body.compose(&v.placement);
        let owned;
        let mesh = match &v.shape {
            VisualShape::Mesh(m) => &**m,
            other => {
                owned = shape_triangles(other);
                &owned
            }
        };
        let world: Vec<Vec3> = mesh
            .vertices
            .iter()
            .map(|p| pose.transform_point(*p))
            .collect();
        for t in &mesh.triangles {
            out.push((t.map(|i| world[i as usize]), v.color));
        }
    }
}

/// Triangles from positions and faces already in the world (a skinned mesh).
pub fn world_triangles(
    positions: &[[Real; 3]],
    faces: &[[usize; 3]],
    color: Rgba,
    out: &mut Vec<Triangle>,
) {
    for f in faces {
        if f.iter().all(|&i| i < positions.len()) {
            out.push((f.map(|i| Vec3(positions[i])), color));
        }
    }
}

/// Every corner, for framing a camera.
pub fn corners(triangles: &[Triangle]) -> Vec<Vec3> {
    triangles
        .iter()
        .flat_map(|(c, _)| c.iter().copied())
        .collect()
}

/// A triangle on screen (pixels and nearness) and its shaded colour.
type Shaded = ([Corner; 3], [f32; 3]);

/// Draws `triangles` through `cam` into RGB pixels the camera's size, over
/// a floor grid under them when `grid`: shaded once, then rasterized in
/// horizontal bands, one per core (every pixel sees the triangles in the
/// same order, so the picture does not depend on the number of cores).
pub fn render_rgb(cam: &Camera, triangles: &[Triangle], grid: bool) -> Vec<u8> {
    let shaded = shade(cam, triangles, grid);
    let (w, h) = cam.size;
    let bands = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, h.max(1) as usize) as u32;
    let rows = h.div_ceil(bands);
    let mut out = Vec::with_capacity((w * h * 3) as usize);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..bands)
            .map(|k| {
                let shaded = &shaded;
                scope.spawn(move || {
                    let (y0, y1) = ((k * rows).min(h), ((k + 1) * rows).min(h));
                    let mut band = Raster::band(w, y0, y1, BACKGROUND);
                    for (corners, color) in shaded {
                        band.triangle(*corners, *color);
                    }
                    band.rgb()
                })
            })
            .collect();
        for handle in handles {
            // A band that panicked would be a bug here: draw it blank, not crash.
            out.extend(handle.join().unwrap_or_default());
        }
    });
    out.resize((w * h * 3) as usize, 0);
    out
}

/// Draws `triangles` through `cam` onto one raster (for tests that look at coverage).
#[cfg(test)]
pub fn render(cam: &Camera, triangles: &[Triangle], grid: bool) -> Raster {
    let mut raster = Raster::new(cam.size.0, cam.size.1, BACKGROUND);
    for (corners, color) in shade(cam, triangles, grid) {
        raster.triangle(corners, color);
    }
    raster
}

/// The grid quads and the triangles on screen, each in its lit colour.
fn shade(cam: &Camera, triangles: &[Triangle], grid: bool) -> Vec<Shaded> {
    let mut out = Vec::with_capacity(triangles.len() + 64);
    let toward = cam.right.cross(cam.up);
    let key = (toward + cam.up.scale(0.9) - cam.right.scale(0.5))
        .normalized()
        .unwrap_or(toward);
    let half = (key + toward).normalized().unwrap_or(toward);
    let screen = |p: Vec3| {
        let (x, y) = cam.project(p);
        [
            (x - cam.origin.0) as f32,
            (y - cam.origin.1) as f32,
            cam.nearness(p) as f32,
        ]
    };
    if grid && !triangles.is_empty() {
        floor_grid(&mut out, cam, triangles, &screen);
    }
    for (c, color) in triangles {
        let Some(mut n) = (c[1] - c[0]).cross(c[2] - c[0]).normalized() else {
            continue;
        };
        // Open meshes show their inside: light it as if it faced us.
        if n.dot(toward) < 0.0 {
            n = -n;
        }
        let hemi = 0.5 * (1.0 + n.dot(cam.world_up)) as f32;
        let ambient = GROUND + (SKY - GROUND) * hemi;
        let diffuse = KEY * n.dot(key).max(0.0) as f32;
        let spec = SPECULAR * (n.dot(half).max(0.0) as f32).powi(SHININESS);
        let shaded = [0, 1, 2].map(|k| (color[k] * (ambient + diffuse) + spec).min(1.0));
        out.push((c.map(screen), shaded));
    }
    out
}

/// Grid lines on the floor under the triangles (thin quads, so that the
/// model hides them where it stands in front).
fn floor_grid(
    out: &mut Vec<Shaded>,
    cam: &Camera,
    triangles: &[Triangle],
    screen: &dyn Fn(Vec3) -> [f32; 3],
) {
    let up = cam.world_up;
    let (u, w) = if up == Vec3::Y {
        (Vec3::X, Vec3::Z)
    } else {
        (Vec3::X, Vec3::Y)
    };
    let (mut lo, mut hi) = ([Real::INFINITY; 3], [Real::NEG_INFINITY; 3]);
    for p in triangles.iter().flat_map(|(c, _)| c.iter()) {
        for (k, axis) in [u, w, up].iter().enumerate() {
            lo[k] = lo[k].min(p.dot(*axis));
            hi[k] = hi[k].max(p.dot(*axis));
        }
    }
    let floor = lo[2].min(0.0);
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-3);
    let step = nice_step(span / 6.0);
    let (a0, a1) = ((lo[0] / step).floor() - 1.0, (hi[0] / step).ceil() + 1.0);
    let (b0, b1) = ((lo[1] / step).floor() - 1.0, (hi[1] / step).ceil() + 1.0);
    let half_width = 0.5 * GRID_LINE_PX / cam.scale;
    let at = |a: Real, b: Real| u.scale(a) + w.scale(b) + up.scale(floor);
    // Lines behind everything drawn later at the same place: pushed back a little.
    let behind = 1e-4 * span as f32;
    let mut quad = |p: Vec3, q: Vec3, across: Vec3| {
        let corners = [p - across, p + across, q + across, q - across].map(|c| {
            let mut s = screen(c);
            s[2] -= behind;
            s
        });
        out.push(([corners[0], corners[1], corners[2]], GRID));
        out.push(([corners[0], corners[2], corners[3]], GRID));
    };
    let mut a = a0;
    while a <= a1 {
        quad(
            at(a * step, b0 * step),
            at(a * step, b1 * step),
            u.scale(half_width),
        );
        a += 1.0;
    }
    let mut b = b0;
    while b <= b1 {
        quad(
            at(a0 * step, b * step),
            at(a1 * step, b * step),
            w.scale(half_width),
        );
        b += 1.0;
    }
}
