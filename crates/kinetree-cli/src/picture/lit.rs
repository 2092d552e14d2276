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
/// Picture rows rasterized together: 2 × 16 sample rows of a 1280-pixel
/// picture are 0.6 MB of colour and depth, which stay in cache.
const STRIP_ROWS: u32 = 16;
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
pub fn corners(triangles: &[Triangle]) -> impl Iterator<Item = &Vec3> {
    triangles.iter().flat_map(|(c, _)| c.iter())
}

/// A triangle on screen (pixels and nearness) and its shaded colour.
type Shaded = ([Corner; 3], [f32; 3]);

/// Draws `triangles` through `cam` into RGB pixels the camera's size, over
/// a floor grid under them when `grid`: shaded once and sorted into strips
/// of `STRIP_ROWS` rows (in runs, one per core), then each strip rasterized
/// in a buffer small enough to stay in cache, the strips shared out among
/// the cores (every pixel sees its triangles in the input's order, so the
/// picture does not depend on the number of cores).
pub fn render_rgb(cam: &Camera, triangles: &[Triangle], grid: bool) -> Vec<u8> {
    let (w, h) = cam.size;
    let strips = h.div_ceil(STRIP_ROWS).max(1) as usize;
    let runs = shade(cam, triangles, grid, strips);
    let mut out = vec![0u8; (w * h * 3) as usize];
    let strip_bytes = (STRIP_ROWS * w * 3) as usize;
    let threads = cores().clamp(1, strips);
    // Strip k to core k mod threads.
    let mut shares: Vec<Vec<(usize, &mut [u8])>> = (0..threads).map(|_| Vec::new()).collect();
    for (k, rows) in out.chunks_mut(strip_bytes.max(1)).enumerate() {
        shares[k % threads].push((k, rows));
    }
    std::thread::scope(|scope| {
        for share in shares {
            let runs = &runs;
            scope.spawn(move || {
                let mut raster = Raster::band(w, 0, 0, BACKGROUND);
                for (k, rows) in share {
                    let y0 = k as u32 * STRIP_ROWS;
                    raster.reset(y0, (y0 + STRIP_ROWS).min(h));
                    for run in runs {
                        for &t in &run.bins[k] {
                            let (corners, color) = run.shaded[t as usize];
                            raster.triangle(corners, color);
                        }
                    }
                    raster.rgb_into(rows);
                }
            });
        }
    });
    out
}

/// Draws `triangles` through `cam` onto one raster (for tests that look at coverage).
#[cfg(test)]
pub fn render(cam: &Camera, triangles: &[Triangle], grid: bool) -> Raster {
    let mut raster = Raster::new(cam.size.0, cam.size.1, BACKGROUND);
    for run in shade(cam, triangles, grid, 1) {
        for (corners, color) in run.shaded {
            raster.triangle(corners, color);
        }
    }
    raster
}

/// Consecutive triangles on screen, and for each strip of the picture the
/// indices of those that reach into it.
struct Run {
    shaded: Vec<Shaded>,
    bins: Vec<Vec<u32>>,
}

impl Run {
    fn new(capacity: usize, strips: usize) -> Run {
        Run {
            shaded: Vec::with_capacity(capacity),
            bins: vec![Vec::new(); strips],
        }
    }

    /// Adds a triangle, to the bins of the strips its rows reach (none
    /// when it is off the picture of `height` rows).
    fn push(&mut self, t: Shaded, height: u32) {
        let ys = t.0.map(|c| c[1]);
        let lo = ys[0].min(ys[1]).min(ys[2]);
        let hi = ys[0].max(ys[1]).max(ys[2]);
        if !(lo.is_finite() && hi.is_finite()) || hi < 0.0 || lo >= height as f32 {
            return;
        }
        let last = self.bins.len() - 1;
        let strip = |y: f32| ((y.max(0.0) as u32 / STRIP_ROWS) as usize).min(last);
        let k = self.shaded.len() as u32;
        for bin in &mut self.bins[strip(lo.floor())..=strip(hi.ceil())] {
            bin.push(k);
        }
        self.shaded.push(t);
    }
}

/// The grid quads and the triangles on screen, each in its lit colour, in
/// runs that keep the input's order (the triangles shaded on every core).
fn shade(cam: &Camera, triangles: &[Triangle], grid: bool, strips: usize) -> Vec<Run> {
    let height = cam.size.1;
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
    let mut floor = Vec::new();
    if grid && !triangles.is_empty() {
        floor_grid(&mut floor, cam, triangles, &screen);
    }
    let mut runs = vec![Run::new(floor.len(), strips)];
    for t in floor {
        runs[0].push(t, height);
    }
    let shade_one = |(c, color): &Triangle| -> Option<Shaded> {
        let mut n = (c[1] - c[0]).cross(c[2] - c[0]).normalized()?;
        // Open meshes show their inside: light it as if it faced us (so no
        // face is culled here; the depth buffer hides the back of closed ones).
        if n.dot(toward) < 0.0 {
            n = -n;
        }
        let hemi = 0.5 * (1.0 + n.dot(cam.world_up)) as f32;
        let ambient = GROUND + (SKY - GROUND) * hemi;
        let diffuse = KEY * n.dot(key).max(0.0) as f32;
        let spec = SPECULAR * (n.dot(half).max(0.0) as f32).powi(SHININESS);
        let shaded = [0, 1, 2].map(|k| (color[k] * (ambient + diffuse) + spec).min(1.0));
        Some((c.map(screen), shaded))
    };
    let chunk = triangles.len().div_ceil(cores()).max(1);
    std::thread::scope(|scope| {
        let workers: Vec<_> = triangles
            .chunks(chunk)
            .map(|part| {
                scope.spawn(move || {
                    let mut run = Run::new(part.len(), strips);
                    for t in part.iter().filter_map(shade_one) {
                        run.push(t, height);
                    }
                    run
                })
            })
            .collect();
        for w in workers {
            // A run that panicked would be a bug here: left out, not a crash.
            if let Ok(run) = w.join() {
                runs.push(run);
            }
        }
    });
    runs
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::picture::skeleton::View;

    /// Spheres and boxes along a diagonal, so that triangles cross strips.
    fn scene() -> Vec<Triangle> {
        let mut out = Vec::new();
        for k in 0..5 {
            let shape = if k % 2 == 0 {
                VisualShape::Sphere { radius: 0.3 }
            } else {
                VisualShape::Box {
                    half_extents: Vec3::new(0.2, 0.3, 0.25),
                }
            };
            let mesh = shape_triangles(&shape);
            let at = Vec3::new(0.4 * k as Real, 0.1 * k as Real, 0.5 * k as Real);
            for t in &mesh.triangles {
                out.push((
                    t.map(|i| mesh.vertices[i as usize] + at),
                    [0.8, 0.5, 0.3, 1.0],
                ));
            }
        }
        out
    }

    #[test]
    fn strips_draw_the_picture_one_raster_draws() {
        let triangles = scene();
        let all: Vec<Vec3> = corners(&triangles).copied().collect();
        let view = View::parse("iso").unwrap();
        for size in [(200, 150), (97, 301)] {
            let cam = Camera::framing(view, false, &all, size, (0.0, 0.0));
            let strips = render_rgb(&cam, &triangles, true);
            let whole = render(&cam, &triangles, true).rgb();
            assert_eq!(strips.len(), (size.0 * size.1 * 3) as usize);
            assert!(
                strips == whole,
                "{size:?}: the strips differ from one raster"
            );
            // Something is drawn: not every pixel is the background.
            let background = BACKGROUND.map(|c| (c * 255.0).round() as u8);
            assert!(strips.chunks(3).filter(|p| *p != background).count() > 1000);
        }
    }

    #[test]
    fn the_inside_of_an_open_mesh_is_drawn_lit() {
        let cam = Camera::framing(
            View::parse("front").unwrap(),
            false,
            &[Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0)],
            (40, 40),
            (0.0, 0.0),
        );
        let toward = cam.right.cross(cam.up);
        let (a, b, c) = (cam.right.scale(-1.0), cam.right, cam.up);
        // Counter-clockwise seen from the camera: its normal points at it.
        let facing = [a - cam.up.scale(0.5), b - cam.up.scale(0.5), c];
        assert!(
            (facing[1] - facing[0])
                .cross(facing[2] - facing[0])
                .dot(toward)
                > 0.0
        );
        let away = [facing[0], facing[2], facing[1]];
        let picture = |t: [Vec3; 3]| render(&cam, &[(t, [1.0, 0.0, 0.0, 1.0])], false).rgb();
        let front = picture(facing);
        let drawn = front.chunks(3).filter(|p| p[0] > 100 && p[1] < 80).count();
        assert!(drawn > 100, "{drawn}");
        // Seen from behind, the same pixels in the same light.
        assert!(picture(away) == front);
    }
}
