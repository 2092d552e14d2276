//! A software rasterizer: triangles filled with a depth buffer at a few
//! samples per pixel, averaged down for anti-aliasing. No GPU, no
//! dependency; fast enough for a 1280×720 picture of a robot's meshes.

/// Samples per pixel along each axis (so `SUPERSAMPLE²` per pixel).
pub const SUPERSAMPLE: usize = 2;

/// A colour buffer with depth, at `SUPERSAMPLE` times the picture's size.
pub struct Raster {
    width: usize,
    height: usize,
    /// The first sample row this raster holds (a band of a larger picture).
    row0: usize,
    /// 8-bit RGB packed in the low three bytes (a quarter of the memory of
    /// floats: a 1280×720 picture has 3.7 million samples).
    color: Vec<u32>,
    /// Larger is nearer the viewer; `NEG_INFINITY` where nothing is drawn.
    depth: Vec<f32>,
    /// The background's packed colour, where nothing is drawn.
    background: u32,
}

/// A triangle's corner on screen: pixel x, y (of the picture, not the
/// samples) and depth (larger is nearer).
pub type Corner = [f32; 3];

impl Raster {
    /// A picture of `width × height` pixels in `background` (0..1 RGB).
    #[cfg(test)]
    pub fn new(width: u32, height: u32, background: [f32; 3]) -> Raster {
        Raster::band(width, 0, height, background)
    }

    /// Picture rows `y0..y1` of a picture `width` pixels wide, so that
    /// bands drawn apart (one per core) put together make the picture.
    pub fn band(width: u32, y0: u32, y1: u32, background: [f32; 3]) -> Raster {
        let w = width as usize * SUPERSAMPLE;
        let h = (y1.saturating_sub(y0)) as usize * SUPERSAMPLE;
        Raster {
            width: w,
            height: h,
            row0: y0 as usize * SUPERSAMPLE,
            color: vec![pack(background); w * h],
            depth: vec![f32::NEG_INFINITY; w * h],
            background: pack(background),
        }
    }

    /// The same raster, its memory kept, now for picture rows `y0..y1`, blank.
    pub fn reset(&mut self, y0: u32, y1: u32) {
        self.row0 = y0 as usize * SUPERSAMPLE;
        self.height = y1.saturating_sub(y0) as usize * SUPERSAMPLE;
        let n = self.width * self.height;
        self.color.clear();
        self.color.resize(n, self.background);
        self.depth.clear();
        self.depth.resize(n, f32::NEG_INFINITY);
    }

    /// Fills a triangle in one colour where it is nearer than what is drawn.
    pub fn triangle(&mut self, corners: [Corner; 3], color: [f32; 3]) {
        let s = SUPERSAMPLE as f32;
        let [a, mut b, mut c] = corners.map(|p| [p[0] * s, p[1] * s, p[2]]);
        let mut area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() < 1e-12 || !area.is_finite() {
            return;
        }
        // One winding for both: the edge functions are then positive inside.
        if area < 0.0 {
            std::mem::swap(&mut b, &mut c);
            area = -area;
        }
        let lo_x = a[0].min(b[0]).min(c[0]).floor().max(0.0);
        let hi_x = a[0].max(b[0]).max(c[0]).ceil().min(self.width as f32 - 1.0);
        // Only the rows of this band.
        let lo_y = a[1].min(b[1]).min(c[1]).floor().max(self.row0 as f32);
        let hi_y = a[1]
            .max(b[1])
            .max(c[1])
            .ceil()
            .min((self.row0 + self.height) as f32 - 1.0);
        if lo_x > hi_x || lo_y > hi_y {
            return;
        }
        let inv = 1.0 / area;
        let color = pack(color);
        // Edge functions w_k(x, y) = A_k x + B_k y + C_k, stepped by A_k along a row.
        let edge = |p: &Corner, q: &Corner| {
            let (ea, eb) = (p[1] - q[1], q[0] - p[0]);
            (ea, eb, -(ea * p[0] + eb * p[1]))
        };
        let e = [edge(&b, &c), edge(&c, &a), edge(&a, &b)];
        let (za, zb, zc) = (a[2] * inv, b[2] * inv, c[2] * inv);
        let x0 = lo_x as usize;
        let px0 = x0 as f32 + 0.5;
        for y in lo_y as usize..=hi_y as usize {
            let py = y as f32 + 0.5;
            let row = (y - self.row0) * self.width;
            let mut w = e.map(|(ea, eb, ec)| ea * px0 + eb * py + ec);
            for x in x0..=hi_x as usize {
                if w[0] >= 0.0 && w[1] >= 0.0 && w[2] >= 0.0 {
                    let z = w[0] * za + w[1] * zb + w[2] * zc;
                    let i = row + x;
                    if z > self.depth[i] {
                        self.depth[i] = z;
                        self.color[i] = color;
                    }
                }
                for k in 0..3 {
                    w[k] += e[k].0;
                }
            }
        }
    }

    /// Whether a picture pixel has anything drawn in any of its samples.
    #[cfg(test)]
    pub fn covered(&self, x: u32, y: u32) -> bool {
        let (x, y) = (
            x as usize * SUPERSAMPLE,
            y as usize * SUPERSAMPLE - self.row0,
        );
        (0..SUPERSAMPLE).any(|dy| {
            (0..SUPERSAMPLE).any(|dx| {
                let i = (y + dy) * self.width + x + dx;
                i < self.depth.len() && self.depth[i] > f32::NEG_INFINITY
            })
        })
    }

    /// The picture: samples averaged, as 8-bit sRGB rows.
    #[cfg(test)]
    pub fn rgb(&self) -> Vec<u8> {
        let mut out = vec![0; self.width * self.height * 3 / (SUPERSAMPLE * SUPERSAMPLE)];
        self.rgb_into(&mut out);
        out
    }

    /// The picture's rows into `out` (as many as both hold), 8-bit sRGB.
    pub fn rgb_into(&self, out: &mut [u8]) {
        let (w, h) = (self.width / SUPERSAMPLE, self.height / SUPERSAMPLE);
        let n = (SUPERSAMPLE * SUPERSAMPLE) as u32;
        let mut pixels = out.chunks_exact_mut(3);
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0u32; 3];
                for dy in 0..SUPERSAMPLE {
                    let row = (y * SUPERSAMPLE + dy) * self.width + x * SUPERSAMPLE;
                    for &c in &self.color[row..row + SUPERSAMPLE] {
                        for (k, s) in sum.iter_mut().enumerate() {
                            *s += (c >> (8 * k)) & 0xFF;
                        }
                    }
                }
                let Some(pixel) = pixels.next() else {
                    return;
                };
                for (p, s) in pixel.iter_mut().zip(sum) {
                    *p = ((s + n / 2) / n) as u8;
                }
            }
        }
    }
}

/// A 0..1 colour as 8-bit RGB in a `u32`, red in the lowest byte.
fn pack(c: [f32; 3]) -> u32 {
    let byte = |x: f32| (x * 255.0).round().clamp(0.0, 255.0) as u32;
    byte(c[0]) | byte(c[1]) << 8 | byte(c[2]) << 16
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearer_triangle_wins_and_edges_are_blended() {
        let mut r = Raster::new(20, 20, [1.0, 1.0, 1.0]);
        r.triangle(
            [[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [0.0, 20.0, 0.0]],
            [1.0, 0.0, 0.0],
        );
        // Nearer, and clockwise on screen: both windings fill.
        r.triangle(
            [[0.0, 0.0, 1.0], [0.0, 10.0, 1.0], [10.0, 0.0, 1.0]],
            [0.0, 0.0, 1.0],
        );
        // Farther: hidden where the others are.
        r.triangle(
            [[0.0, 0.0, -1.0], [20.0, 0.0, -1.0], [20.0, 20.0, -1.0]],
            [0.0, 1.0, 0.0],
        );
        let rgb = r.rgb();
        let px = |x: usize, y: usize| &rgb[(y * 20 + x) * 3..(y * 20 + x) * 3 + 3];
        assert_eq!(px(2, 2), [0, 0, 255]);
        assert_eq!(px(12, 3), [255, 0, 0]);
        assert_eq!(px(18, 15), [0, 255, 0]);
        // The diagonal of the red triangle: half red, half green.
        let edge = px(10, 9);
        assert!(edge[0] > 60 && edge[1] > 60, "{edge:?}");
        assert!(r.covered(5, 5));
    }
}
