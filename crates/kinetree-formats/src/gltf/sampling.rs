//! Animation sampling: a channel's value at a time (STEP, LINEAR with slerp
//! on the short path, CUBICSPLINE as the spec's Hermite form), and a
//! scene's local transforms at a time.

use kinetree::math::Quat;

use super::{Channel, Gltf, Interp, Local, Path};

impl Channel {
    /// The channel's value at time `t` (clamped outside the keys): three
    /// numbers (translation, scale) or four (rotation), the rest zero.
    pub fn sample(&self, t: f64) -> [f64; 4] {
        let w = if self.path == Path::Rotation { 4 } else { 3 };
        let n = self.times.len();
        let cubic = self.interpolation == Interp::CubicSpline;
        let value = |k: usize| -> [f64; 4] {
            let base = if cubic { k * 3 * w + w } else { k * w };
            let mut v = [0.0; 4];
            v[..w].copy_from_slice(&self.values[base..base + w]);
            v
        };
        if n == 0 {
            return [0.0; 4];
        }
        if t <= self.times[0] || n == 1 {
            return value(0);
        }
        if t >= self.times[n - 1] {
            return value(n - 1);
        }
        let k = self
            .times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 2);
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let u = if dt > 0.0 { (t - t0) / dt } else { 0.0 };
        let mut out = [0.0; 4];
        match self.interpolation {
            Interp::Step => out = value(k),
            Interp::Linear if w == 4 => {
                out = kinetree::math::slerp(Quat(value(k)), Quat(value(k + 1)), u).0
            }
            Interp::Linear => {
                let (a, b) = (value(k), value(k + 1));
                for c in 0..w {
                    out[c] = a[c] + u * (b[c] - a[c]);
                }
            }
            Interp::CubicSpline => {
                let at =
                    |key: usize, part: usize, c: usize| self.values[key * 3 * w + part * w + c];
                let (u2, u3) = (u * u, u * u * u);
                for (c, o) in out.iter_mut().enumerate().take(w) {
                    *o = (2.0 * u3 - 3.0 * u2 + 1.0) * at(k, 1, c)
                        + (u3 - 2.0 * u2 + u) * dt * at(k, 2, c)
                        + (-2.0 * u3 + 3.0 * u2) * at(k + 1, 1, c)
                        + (u3 - u2) * dt * at(k + 1, 0, c);
                }
                if w == 4 {
                    let n2: f64 = out.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if n2 > 0.0 {
                        out = out.map(|x| x / n2);
                    }
                }
            }
        }
        out
    }
}

impl Gltf {
    /// Local transforms with animation `animation` applied at time `t`
    /// (`None`: the rest pose). A channel on a node given by a matrix turns
    /// that node into TRS (its matrix decomposed is not needed: glTF forbids it).
    pub fn locals_at(&self, animation: Option<usize>, t: f64) -> Vec<Local> {
        let mut locals: Vec<Local> = self.nodes.iter().map(|n| n.local).collect();
        let Some(a) = animation.and_then(|a| self.animations.get(a)) else {
            return locals;
        };
        for c in &a.channels {
            let v = c.sample(t);
            if let Local::Trs(tr, r, s) = &mut locals[c.node] {
                match c.path {
                    Path::Translation => *tr = [v[0], v[1], v[2]],
                    Path::Rotation => *r = [v[0], v[1], v[2], v[3]],
                    Path::Scale => *s = [v[0], v[1], v[2]],
                }
            }
        }
        locals
    }
}
