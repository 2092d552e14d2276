//! PNG files from RGB pixels: zlib-wrapped deflate with the fixed Huffman
//! code, and back-references to the previous pixel and the row above (the
//! long runs of background in plots and renders compress well that way).

/// Bits written least significant first, as deflate packs them.
struct Bits {
    out: Vec<u8>,
    acc: u64,
    n: u32,
}

impl Bits {
    fn with_capacity(bytes: usize) -> Bits {
        Bits {
            out: Vec::with_capacity(bytes),
            acc: 0,
            n: 0,
        }
    }
    fn put(&mut self, value: u32, count: u32) {
        self.acc |= u64::from(value) << self.n;
        self.n += count;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }
    /// The bits of `other` after these.
    fn append(&mut self, other: &Bits) {
        for &byte in &other.out {
            self.put(u32::from(byte), 8);
        }
        self.put(other.acc as u32, other.n);
    }
    fn finish(mut self) -> Vec<u8> {
        if self.n > 0 {
            self.out.push(self.acc as u8);
        }
        self.out
    }
}

/// A Huffman code with its bits reversed, as `Bits::put` writes them
/// (deflate sends Huffman codes most significant bit first).
fn reversed(code: u32, len: u32) -> (u32, u32) {
    (code.reverse_bits() >> (32 - len), len)
}

const LENGTH_BASE: [u32; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131,
    163, 195, 227, 258,
];
const LENGTH_EXTRA: [u32; 29] = [
    0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
];
const DIST_BASE: [u32; 30] = [
    1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537,
    2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577,
];
const DIST_EXTRA: [u32; 30] = [
    0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13,
    13,
];
/// Deflate's window: the farthest a back-reference reaches.
const WINDOW: usize = 32768;
/// The longest back-reference.
const MAX_MATCH: usize = 258;
/// Input bytes deflated as one piece: the pieces go to every core and
/// their bits are joined in order, so the file does not depend on the
/// number of cores (a piece still refers back into the one before).
const PIECE: usize = 256 << 10;

/// The fixed code's bits for every literal/length symbol, and for every
/// length the (reversed) bits of its symbol and extra bits together.
struct Codes {
    symbol: [(u32, u32); 288],
    length: [(u32, u32); MAX_MATCH + 1],
}

impl Codes {
    fn new() -> Codes {
        let symbol = std::array::from_fn(|s| {
            let s = s as u32;
            match s {
                0..=143 => reversed(0x30 + s, 8),
                144..=255 => reversed(0x190 + s - 144, 9),
                256..=279 => reversed(s - 256, 7),
                _ => reversed(0xC0 + s - 280, 8),
            }
        });
        let length = std::array::from_fn(|l| {
            let l = l.max(3) as u32;
            let li = LENGTH_BASE.iter().rposition(|&x| x <= l).unwrap_or(0);
            let (code, len) = symbol[257 + li];
            (code | (l - LENGTH_BASE[li]) << len, len + LENGTH_EXTRA[li])
        });
        Codes { symbol, length }
    }
}

/// A back-reference distance's (reversed) code and extra bits together.
fn distance_code(distance: u32) -> (u32, u32) {
    let di = DIST_BASE.iter().rposition(|&x| x <= distance).unwrap_or(0);
    let (code, len) = reversed(di as u32, 5);
    (
        code | (distance - DIST_BASE[di]) << len,
        len + DIST_EXTRA[di],
    )
}

/// The symbols of `data[range]` in the fixed code (no block header),
/// trying back-references at the given distances, which may reach before
/// the range.
fn deflate_piece(
    data: &[u8],
    range: std::ops::Range<usize>,
    distances: &[(usize, (u32, u32))],
    codes: &Codes,
) -> Bits {
    let mut b = Bits::with_capacity(range.len() / 8);
    let end = range.end;
    let mut i = range.start;
    while i < end {
        let max = (end - i).min(MAX_MATCH);
        let mut best = (0usize, (0, 0));
        for &(d, code) in distances {
            if d == 0 || d > i || d > WINDOW {
                continue;
            }
            let l = data[i..i + max]
                .iter()
                .zip(&data[i - d..i - d + max])
                .take_while(|(x, y)| x == y)
                .count();
            if l > best.0 {
                best = (l, code);
                if l == max {
                    break;
                }
            }
        }
        if best.0 >= 3 {
            let (code, len) = codes.length[best.0];
            b.put(code, len);
            b.put(best.1 .0, best.1 .1);
            i += best.0;
        } else {
            let (code, len) = codes.symbol[usize::from(data[i])];
            b.put(code, len);
            i += 1;
        }
    }
    b
}

/// Deflate `data` (one fixed-Huffman block) trying back-references at the
/// given distances, its pieces on every core.
fn deflate(data: &[u8], distances: &[usize]) -> Vec<u8> {
    let codes = Codes::new();
    let distances: Vec<(usize, (u32, u32))> = distances
        .iter()
        .map(|&d| (d, distance_code(d.clamp(1, WINDOW) as u32)))
        .collect();
    let pieces: Vec<std::ops::Range<usize>> = (0..data.len().div_ceil(PIECE))
        .map(|k| k * PIECE..((k + 1) * PIECE).min(data.len()))
        .collect();
    let done = kinetree_formats::parallel::map_on_every_core(&pieces, |range| {
        deflate_piece(data, range.clone(), &distances, &codes)
    });
    let mut b = Bits::with_capacity(data.len() / 8);
    b.put(1, 1); // final block
    b.put(1, 2); // fixed Huffman
    for (range, piece) in pieces.into_iter().zip(done) {
        // A piece whose worker panicked (a bug) is deflated here instead.
        let piece = piece.unwrap_or_else(|| deflate_piece(data, range, &distances, &codes));
        b.append(&piece);
    }
    let (code, len) = codes.symbol[256];
    b.put(code, len);
    b.finish()
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (n, slot) in table.iter_mut().enumerate() {
        let mut c = n as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
        *slot = c;
    }
    !bytes.iter().fold(!0u32, |c, &x| {
        table[((c ^ u32::from(x)) & 0xFF) as usize] ^ (c >> 8)
    })
}

fn adler32(bytes: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for chunk in bytes.chunks(5552) {
        for &x in chunk {
            a += u32::from(x);
            b += a;
        }
        a %= 65521;
        b %= 65521;
    }
    (b << 16) | a
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let start = out.len();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32(&out[start..]);
    out.extend_from_slice(&crc.to_be_bytes());
}

/// A PNG file of `width × height` RGB pixels (row after row, 3 bytes each).
pub fn encode_rgb(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
    let stride = width as usize * 3;
    let mut raw = Vec::with_capacity((stride + 1) * height as usize);
    for row in rgb.chunks_exact(stride.max(1)).take(height as usize) {
        raw.push(0); // filter: none
        raw.extend_from_slice(row);
    }
    let mut z = vec![0x78, 0x01];
    z.extend(deflate(&raw, &[3, stride + 1, 1]));
    z.extend_from_slice(&adler32(&raw).to_be_bytes());
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8-bit RGB, no interlace
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &z);
    chunk(&mut out, b"IEND", &[]);
    out
}

#[cfg(test)]
pub mod tests {
    //! A small inflater for the fixed-Huffman blocks written above, so the
    //! tests can read the pixels back.

    struct Reader<'a> {
        data: &'a [u8],
        pos: usize,
    }

    impl Reader<'_> {
        fn bit(&mut self) -> u32 {
            let b = (self.data[self.pos / 8] >> (self.pos % 8)) & 1;
            self.pos += 1;
            u32::from(b)
        }
        fn bits(&mut self, n: u32) -> u32 {
            (0..n).fold(0, |v, i| v | (self.bit() << i))
        }
        fn code(&mut self, len: u32) -> u32 {
            (0..len).fold(0, |v, _| (v << 1) | self.bit())
        }
        fn symbol(&mut self) -> u32 {
            let c7 = self.code(7);
            if c7 <= 0x17 {
                return c7 + 256;
            }
            let c8 = (c7 << 1) | self.bit();
            if (0x30..=0xBF).contains(&c8) {
                return c8 - 0x30;
            }
            if (0xC0..=0xC7).contains(&c8) {
                return c8 - 0xC0 + 280;
            }
            let c9 = (c8 << 1) | self.bit();
            c9 - 0x190 + 144
        }
    }

    /// Inflates one fixed-Huffman block (after the 2-byte zlib header).
    pub fn inflate(z: &[u8]) -> Vec<u8> {
        let mut r = Reader {
            data: &z[2..],
            pos: 0,
        };
        assert_eq!(r.bits(3), 0b011, "final fixed block");
        let mut out: Vec<u8> = Vec::new();
        loop {
            let s = r.symbol();
            match s {
                0..=255 => out.push(s as u8),
                256 => break,
                _ => {
                    let li = (s - 257) as usize;
                    let len = super::LENGTH_BASE[li] + r.bits(super::LENGTH_EXTRA[li]);
                    let di = r.code(5) as usize;
                    let d = (super::DIST_BASE[di] + r.bits(super::DIST_EXTRA[di])) as usize;
                    for _ in 0..len {
                        out.push(out[out.len() - d]);
                    }
                }
            }
        }
        out
    }

    /// Width, height and RGB pixels of a PNG written by `encode_rgb`.
    pub fn decode(png: &[u8]) -> (u32, u32, Vec<u8>) {
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        let (w, h) = (be(&png[16..20]), be(&png[20..24]));
        let idat_len = be(&png[33..37]) as usize;
        assert_eq!(&png[37..41], b"IDAT");
        let z = &png[41..41 + idat_len];
        let raw = inflate(z);
        assert_eq!(super::adler32(&raw), be(&z[z.len() - 4..]));
        let stride = w as usize * 3;
        let mut rgb = Vec::new();
        for row in raw.chunks_exact(stride + 1) {
            assert_eq!(row[0], 0);
            rgb.extend_from_slice(&row[1..]);
        }
        (w, h, rgb)
    }

    #[test]
    fn pixels_come_back() {
        let (w, h) = (37u32, 23u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        for (i, p) in rgb.iter_mut().enumerate() {
            if i % 7 == 0 || (i / 111) % 5 == 0 {
                *p = (i * 31 % 251) as u8;
            }
        }
        let png = super::encode_rgb(w, h, &rgb);
        let (w2, h2, back) = decode(&png);
        assert_eq!((w2, h2), (w, h));
        assert_eq!(back, rgb);
        // Larger than one piece: the pieces' bits join into one stream.
        let (w, h) = (400u32, 300u32);
        let rgb: Vec<u8> = (0..w * h * 3)
            .map(|i| {
                if (i / 1200) % 3 == 0 {
                    (i * 7 % 253) as u8
                } else {
                    200
                }
            })
            .collect();
        assert!(rgb.len() > super::PIECE);
        assert_eq!(decode(&super::encode_rgb(w, h, &rgb)), (w, h, rgb));
        // A flat picture compresses to a small fraction of its pixels.
        let flat = vec![240u8; 300 * 200 * 3];
        assert!(super::encode_rgb(300, 200, &flat).len() < flat.len() / 50);
    }

    #[test]
    fn crc_of_a_known_string() {
        assert_eq!(super::crc32(b"IEND"), 0xAE42_6082);
    }
}
