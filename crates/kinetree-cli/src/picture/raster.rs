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

/// Samples added on each side of a row's span found from the edges, so
/// that rounding in finding it never drops a sample the edge test keeps.
const SPAN_SLACK: i32 = 1;
/// Boxes narrower than this many samples are scanned whole, row by row.
const SCAN_WHOLE_WIDTH: i32 = 12;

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
        let lo_x = floor(a[0].min(b[0]).min(c[0])).max(0.0);
        let hi_x = ceil(a[0].max(b[0]).max(c[0])).min(self.width as f32 - 1.0);
        // Only the rows of this band.
        let lo_y = floor(a[1].min(b[1]).min(c[1])).max(self.row0 as f32);
        let hi_y = ceil(a[1].max(b[1]).max(c[1])).min((self.row0 + self.height) as f32 - 1.0);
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
        // Each edge's crossing of a row is at -(B y + C) / A.
        let step = e.map(|(ea, _, _)| 1.0 / ea);
        let (za, zb, zc) = (a[2] * inv, b[2] * inv, c[2] * inv);
        let (x_first, x_last) = (lo_x as i32, hi_x as i32);
        // A row's span is found from the edges only where the box is wide
        // (a sliver's box is mostly outside it); a small box is scanned whole.
        let find_span = x_last - x_first >= SCAN_WHOLE_WIDTH;
        for y in lo_y as i32..=hi_y as i32 {
            let py = y as f32 + 0.5;
            let (mut from, mut to) = (x_first, x_last);
            if find_span {
                for (&(ea, eb, ec), &per) in e.iter().zip(&step) {
                    let rest = eb * py + ec;
                    if ea == 0.0 {
                        if rest < 0.0 {
                            to = -1;
                        }
                        continue;
                    }
                    // w = ea (x + 0.5) + rest crosses zero here; the
                    // slack keeps what rounding might put on either side.
                    let cross = -rest * per - 0.5;
                    if ea > 0.0 {
                        from = from.max(floor(cross) as i32 - SPAN_SLACK);
                    } else {
                        to = to.min(ceil(cross) as i32 + SPAN_SLACK);
                    }
                }
            }
            if from > to {
                continue;
            }
            let px0 = from as f32 + 0.5;
            let row = (y as usize - self.row0) * self.width;
            let mut w = e.map(|(ea, eb, ec)| ea * px0 + eb * py + ec);
            let (depth, colors) = (
                &mut self.depth[row + from as usize..=row + to as usize],
                &mut self.color[row + from as usize..=row + to as usize],
            );
            for (d, c) in depth.iter_mut().zip(colors) {
                if w[0] >= 0.0 && w[1] >= 0.0 && w[2] >= 0.0 {
                    let z = w[0] * za + w[1] * zb + w[2] * zc;
                    if z > *d {
                        *d = z;
                        *c = color;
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
        // A sample's three bytes spread 16 bits apart, so that the sums of
        // a pixel's samples do not carry into each other.
        let spread = |c: u32| {
            let c = u64::from(c);
            (c & 0xFF) | (c & 0xFF00) << 8 | (c & 0xFF_0000) << 16
        };
        let n = (SUPERSAMPLE * SUPERSAMPLE) as u64;
        let half = (n / 2) * 0x0001_0001_0001;
        let mut pixels = out.chunks_exact_mut(3);
        for y in 0..h {
            let rows: [&[u32]; SUPERSAMPLE] = std::array::from_fn(|dy| {
                let start = (y * SUPERSAMPLE + dy) * self.width;
                &self.color[start..start + w * SUPERSAMPLE]
            });
            for x in 0..w {
                let Some(pixel) = pixels.next() else {
                    return;
                };
                let first = rows[0][x * SUPERSAMPLE];
                let samples = || {
                    rows.iter()
                        .flat_map(move |row| &row[x * SUPERSAMPLE..(x + 1) * SUPERSAMPLE])
                };
                // Most pixels (background, inside a face) have one colour.
                if samples().all(|&c| c == first) {
                    pixel.copy_from_slice(&first.to_le_bytes()[..3]);
                    continue;
                }
                let sum = samples().fold(half, |sum, &c| sum + spread(c));
                for (k, p) in pixel.iter_mut().enumerate() {
                    *p = (((sum >> (16 * k)) & 0xFFFF) / n) as u8;
                }
            }
        }
    }
}

/// `x.floor()` without the library call (x86-64's baseline has no
/// rounding instruction); exact within ±2³¹, saturating beyond, where the
/// callers clamp to the picture anyway.
fn floor(x: f32) -> f32 {
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// `x.ceil()`, as `floor`.
fn ceil(x: f32) -> f32 {
    let t = x as i32 as f32;
    if t < x {
        t + 1.0
    } else {
        t
    }
}

/// A 0..1 colour as 8-bit RGB in a `u32`, red in the lowest byte.
fn pack(c: [f32; 3]) -> u32 {
    // Adding a half and truncating rounds as `round` does on 0..255
    // (without its library call); NaN comes out 0.
    let byte = |x: f32| ((x * 255.0).clamp(0.0, 255.0) + 0.5) as u32;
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
