//! A model's posed skeleton as points and bones, and the cameras that turn
//! it into pictures: orthographic views about the model's up axis, framed
//! to fit.

use kinetree::kinematics::frames_forward_kinematics;
use kinetree::math::{Real, Vec3};
use kinetree::model::{FrameKind, JointKind};
use kinetree::{Data, Model};

use super::canvas::Rgb;
use super::drawing::Drawing;

/// Joint origins (index = joint, 0 the world origin), then end frames.
#[derive(Clone, Debug)]
pub struct Skeleton {
    pub points: Vec<Vec3>,
    pub names: Vec<String>,
    pub bones: Vec<(usize, usize)>,
    /// The point drawn as the root: the first moving joint.
    pub root: usize,
    /// Each joint's world axes (columns), for drawing frames.
    pub axes: Vec<[Vec3; 3]>,
}

/// The skeleton at `q`; fails only on a `q` of the wrong size.
pub fn skeleton(model: &Model, data: &mut Data, q: &[Real]) -> anyhow::Result<Skeleton> {
    frames_forward_kinematics(model, data, q).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut points: Vec<Vec3> = data
        .world_from_joint
        .iter()
        .map(|p| p.translation)
        .collect();
    let mut names: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    let axes = data
        .world_from_joint
        .iter()
        .map(|p| [p.rotation.col(0), p.rotation.col(1), p.rotation.col(2)])
        .collect();
    let mut bones = Vec::new();
    for (i, j) in model.joints().iter().enumerate().skip(1) {
        // A floating base hangs from nowhere: no bone from the world origin.
        if !(j.parent == 0 && j.kind == JointKind::Floating) {
            bones.push((j.parent, i));
        }
    }
    for (f, frame) in model.frames().iter().enumerate() {
        let leaf = matches!(frame.kind, FrameKind::Body | FrameKind::Operational)
            && frame.parent_joint != 0
            && !model
                .joints()
                .iter()
                .any(|j| j.parent == frame.parent_joint);
        let p = data.world_from_frame[f].translation;
        if leaf && (p - points[frame.parent_joint]).norm() > 1e-6 {
            points.push(p);
            names.push(frame.name.clone());
            bones.push((frame.parent_joint, points.len() - 1));
        }
    }
    let root = if model.njoints() > 1 { 1 } else { 0 };
    Ok(Skeleton {
        points,
        names,
        bones,
        root,
        axes,
    })
}

/// Where the camera looks from: azimuth about up and elevation (degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub azimuth: Real,
    pub elevation: Real,
}

impl View {
    /// `front`, `side`, `back`, `top`, `iso`, or `AZ,EL` in degrees.
    pub fn parse(s: &str) -> anyhow::Result<View> {
        let (azimuth, elevation) = match s {
            "front" => (0.0, 0.0),
            "side" => (90.0, 0.0),
            "back" => (180.0, 0.0),
            "top" => (0.0, 90.0),
            "iso" => (-35.0, 25.0),
            other => {
                let parts: Vec<Real> = other
                    .split(',')
                    .map(|p| p.trim().parse::<Real>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        anyhow::anyhow!(
                            "--camera `{other}`: expected front, side, back, top, iso or AZ,EL (degrees)"
                        )
                    })?;
                match parts[..] {
                    [a, e] if a.is_finite() && e.is_finite() && e.abs() <= 90.0 => (a, e),
                    _ => anyhow::bail!(
                        "--camera `{other}`: expected AZ,EL with finite degrees, |EL| ≤ 90"
                    ),
                }
            }
        };
        Ok(View { azimuth, elevation })
    }
}

/// A camera: world → pixels, orthographic, or in perspective as `kinetree
/// view` shows the model.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub right: Vec3,
    pub up: Vec3,
    /// The world up axis (z for robots, y for BVH and glTF).
    pub world_up: Vec3,
    pub scale: Real,
    pub center: (Real, Real),
    pub size: (u32, u32),
    pub origin: (Real, Real),
    /// Where a perspective camera looks and from how far; `None`: orthographic.
    pub perspective: Option<(Vec3, Real)>,
}

/// The viewer's share of the smaller side of its canvas that one unit of
/// depth spans: its focal length in pixels is this × that side.
const VIEWER_FOCAL: Real = 0.9;

/// A z-up direction in a model whose up is `y_up`'s.
fn from_z_up(v: Vec3, y_up: bool) -> Vec3 {
    if y_up {
        Vec3::new(v.x(), v.z(), -v.y())
    } else {
        v
    }
}

impl Camera {
    /// A camera for `view` framing `points` within a panel of `size` pixels
    /// whose top-left corner is `origin`, with a margin of a tenth.
    pub fn framing<'p>(
        view: View,
        y_up: bool,
        points: impl IntoIterator<Item = &'p Vec3>,
        size: (u32, u32),
        origin: (Real, Real),
    ) -> Camera {
        let (a, e) = (view.azimuth.to_radians(), view.elevation.to_radians());
        let right = Vec3::new(a.cos(), a.sin(), 0.0);
        let forward = Vec3::new(-a.sin() * e.cos(), a.cos() * e.cos(), -e.sin());
        let up = right.cross(forward);
        let (right, up) = (from_z_up(right, y_up), from_z_up(up, y_up));
        let world_up = if y_up { Vec3::Y } else { Vec3::Z };
        let (mut lo, mut hi) = (
            (Real::INFINITY, Real::INFINITY),
            (Real::NEG_INFINITY, Real::NEG_INFINITY),
        );
        for p in points.into_iter().filter(|p| p.is_finite()) {
            let (x, y) = (p.dot(right), p.dot(up));
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        if !lo.0.is_finite() {
            lo = (-1.0, -1.0);
            hi = (1.0, 1.0);
        }
        let span = ((hi.0 - lo.0).max(1e-6), (hi.1 - lo.1).max(1e-6));
        let usable = (size.0 as Real * 0.8, size.1 as Real * 0.8);
        let scale = (usable.0 / span.0).min(usable.1 / span.1);
        Camera {
            right,
            up,
            world_up,
            scale,
            center: (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1)),
            size,
            origin,
            perspective: None,
        }
    }

    /// The camera of `kinetree view` (`window.kinetree.state.camera`):
    /// azimuth and elevation (rad), distance, and the centre it orbits in
    /// its z-up space, for a canvas of `size` pixels.
    pub fn viewer(view: [Real; 6], y_up: bool, size: (u32, u32)) -> Camera {
        let [a, e, distance, cx, cy, cz] = view;
        let right = Vec3::new(a.cos(), a.sin(), 0.0);
        let forward = Vec3::new(-a.sin() * e.cos(), a.cos() * e.cos(), -e.sin());
        let up = right.cross(forward);
        let center = from_z_up(Vec3::new(cx, cy, cz), y_up);
        Camera {
            right: from_z_up(right, y_up),
            up: from_z_up(up, y_up),
            world_up: if y_up { Vec3::Y } else { Vec3::Z },
            scale: VIEWER_FOCAL * size.0.min(size.1) as Real / distance.max(1e-9),
            center: (0.0, 0.0),
            size,
            origin: (0.0, 0.0),
            perspective: Some((center, distance)),
        }
    }

    /// How far in front of the camera `p` is (larger is nearer for an
    /// orthographic camera, whose depth is along the view).
    pub fn nearness(&self, p: Vec3) -> Real {
        let toward = self.right.cross(self.up);
        match self.perspective {
            Some((center, distance)) => -(distance - (p - center).dot(toward)),
            None => p.dot(toward),
        }
    }

    pub fn project(&self, p: Vec3) -> (Real, Real) {
        if let Some((center, distance)) = self.perspective {
            let d = p - center;
            let toward = self.right.cross(self.up);
            let depth = (distance - d.dot(toward)).max(1e-6);
            let f = VIEWER_FOCAL * self.size.0.min(self.size.1) as Real / depth;
            return (
                self.origin.0 + 0.5 * self.size.0 as Real + d.dot(self.right) * f,
                self.origin.1 + 0.5 * self.size.1 as Real - d.dot(self.up) * f,
            );
        }
        let (x, y) = (p.dot(self.right), p.dot(self.up));
        (
            self.origin.0 + 0.5 * self.size.0 as Real + (x - self.center.0) * self.scale,
            self.origin.1 + 0.5 * self.size.1 as Real - (y - self.center.1) * self.scale,
        )
    }
}

pub const BONE: Rgb = [40, 70, 160];
pub const JOINT: Rgb = [200, 40, 40];
pub const ROOT: Rgb = [240, 140, 0];
const GRID: Rgb = [215, 215, 215];
const AXES: [Rgb; 3] = [[220, 30, 30], [30, 160, 30], [30, 60, 220]];

/// What to draw besides bones and joints.
#[derive(Clone, Copy, Debug, Default)]
pub struct Style {
    pub axes: bool,
    pub labels: bool,
    pub grid: bool,
}

/// The smallest of 1, 2 or 5 × a power of ten that is at least `raw`: grid
/// spacings and tick steps people read at a glance.
pub fn nice_step(raw: Real) -> Real {
    let raw = raw.max(1e-12);
    let magnitude = (10.0 as Real).powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|k| k * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(raw)
}

/// A floor grid on the plane `up = height` under the points, in nice steps.
fn grid(d: &mut Drawing, cam: &Camera, points: &[Vec3], height: Real) {
    let up = cam.world_up;
    // Two horizontal axes.
    let (u, w) = if up == Vec3::Y {
        (Vec3::X, Vec3::Z)
    } else {
        (Vec3::X, Vec3::Y)
    };
    let (mut lo, mut hi) = ((0.0 as Real, 0.0 as Real), (0.0 as Real, 0.0 as Real));
    for p in points {
        lo = (lo.0.min(p.dot(u)), lo.1.min(p.dot(w)));
        hi = (hi.0.max(p.dot(u)), hi.1.max(p.dot(w)));
    }
    let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-3);
    let step = nice_step(span / 6.0);
    let snap = |x: Real, down: bool| {
        let k = x / step;
        (if down {
            k.floor() - 1.0
        } else {
            k.ceil() + 1.0
        }) * step
    };
    let (a0, a1, b0, b1) = (
        snap(lo.0, true),
        snap(hi.0, false),
        snap(lo.1, true),
        snap(hi.1, false),
    );
    let at = |a: Real, b: Real| u.scale(a) + w.scale(b) + up.scale(height);
    let mut a = a0;
    while a <= a1 + 1e-9 {
        d.line(cam.project(at(a, b0)), cam.project(at(a, b1)), 1.0, GRID);
        a += step;
    }
    let mut b = b0;
    while b <= b1 + 1e-9 {
        d.line(cam.project(at(a0, b)), cam.project(at(a1, b)), 1.0, GRID);
        b += step;
    }
}

/// Draws one skeleton through `cam`.
pub fn draw(d: &mut Drawing, cam: &Camera, s: &Skeleton, style: Style, size: Real) {
    if style.grid {
        let height = s
            .points
            .iter()
            .map(|p| p.dot(cam.world_up))
            .fold(0.0, Real::min);
        grid(d, cam, &s.points, height);
    }
    for &(a, b) in &s.bones {
        d.line(
            cam.project(s.points[a]),
            cam.project(s.points[b]),
            3.0,
            BONE,
        );
    }
    for (i, p) in s.points.iter().enumerate() {
        if i == 0 && s.root != 0 {
            continue;
        }
        let (color, r) = if i == s.root {
            (ROOT, 6.0)
        } else {
            (JOINT, 3.5)
        };
        d.disc(cam.project(*p), r, color);
    }
    if style.axes {
        for (i, ax) in s.axes.iter().enumerate().skip(1) {
            let o = s.points[i];
            for (k, a) in ax.iter().enumerate() {
                d.line(
                    cam.project(o),
                    cam.project(o + a.scale(0.08 * size)),
                    2.0,
                    AXES[k],
                );
            }
        }
    }
    if style.labels {
        for (i, p) in s.points.iter().enumerate().skip(1) {
            let (x, y) = cam.project(*p);
            d.text((x + 5.0, y - 9.0), &s.names[i], 7.0, [60, 60, 60]);
        }
    }
}

/// The largest distance between two points: the model's size.
pub fn extent(points: &[Vec3]) -> Real {
    let mut lo = Vec3::new(Real::INFINITY, Real::INFINITY, Real::INFINITY);
    let mut hi = -lo;
    for p in points {
        for k in 0..3 {
            lo.0[k] = lo.0[k].min(p.0[k]);
            hi.0[k] = hi.0[k].max(p.0[k]);
        }
    }
    if lo.0[0].is_finite() {
        (hi - lo).norm()
    } else {
        1.0
    }
}
