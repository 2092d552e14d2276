//! Buffers and accessors: typed views of bytes, bounds-checked.

use serde_json::Value;

use super::UriReader;
use crate::diagnostics::{ParseError, Warning};

fn err(msg: impl Into<String>) -> ParseError {
    ParseError::new(None, msg)
}

/// Standard base64 (the data URIs of `.gltf` files).
pub(super) fn base64(text: &str) -> Result<Vec<u8>, ParseError> {
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in text.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            b'\n' | b'\r' | b' ' => continue,
            _ => return Err(err(format!("data URI: `{}` is not base64", c as char))),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Ok(out)
}

/// The most elements an accessor without a buffer view (all zeros, or
/// sparse) may declare: enough for any mesh, too few to exhaust memory.
const MAX_VIEWLESS_COUNT: usize = 1 << 24;

pub struct Buffers {
    data: Vec<Vec<u8>>,
}

/// An accessor's values as numbers (normalized integers mapped to [0, 1] or [-1, 1]).
pub struct Accessor {
    pub count: usize,
    pub components: usize,
    pub values: Vec<f64>,
}

impl Buffers {
    /// Every buffer's bytes, in the asset's order.
    pub fn data(&self) -> &[Vec<u8>] {
        &self.data
    }

    /// The bytes of buffer view `v` (an image's), if it lies in a buffer.
    pub fn view_bytes(&self, root: &Value, v: usize) -> Option<&[u8]> {
        let bv = root["bufferViews"].get(v)?;
        let data = self.data.get(bv["buffer"].as_u64()? as usize)?;
        let offset = bv["byteOffset"].as_u64().unwrap_or(0) as usize;
        let length = bv["byteLength"].as_u64()? as usize;
        data.get(offset..offset.checked_add(length)?)
    }

    pub fn load(root: &Value, bin: Option<&[u8]>, read: UriReader) -> Result<Buffers, ParseError> {
        let mut data = Vec::new();
        for (i, b) in root["buffers"].as_array().into_iter().flatten().enumerate() {
            let bytes = match b["uri"].as_str() {
                None => bin
                    .ok_or_else(|| {
                        err(format!(
                            "buffers[{i}] has no uri and there is no GLB binary chunk"
                        ))
                    })?
                    .to_vec(),
                Some(uri) if uri.starts_with("data:") => {
                    let (_, payload) = uri.split_once(";base64,").ok_or_else(|| {
                        err(format!("buffers[{i}]: a data URI that is not base64"))
                    })?;
                    base64(payload)?
                }
                Some(uri) => {
                    read(uri).map_err(|e| err(format!("buffers[{i}]: cannot read `{uri}`: {e}")))?
                }
            };
            let declared = b["byteLength"].as_u64().unwrap_or(0) as usize;
            if bytes.len() < declared {
                return Err(err(format!(
                    "buffers[{i}]: {} bytes, but byteLength says {declared}",
                    bytes.len()
                )));
            }
            data.push(bytes);
        }
        Ok(Buffers { data })
    }

    /// Reads accessor `index` (a JSON index). `vertex` says whether it is a
    /// vertex attribute, the only use the spec allows a byte stride for.
    pub fn read(
        &self,
        root: &Value,
        index: &Value,
        what: &str,
        vertex: bool,
        warnings: &mut Vec<Warning>,
    ) -> Result<Accessor, ParseError> {
        let accessors = root["accessors"]
            .as_array()
            .map_or(&[][..], |a| a.as_slice());
        let i = index
            .as_u64()
            .ok_or_else(|| err(format!("{what}: expected an accessor index")))?
            as usize;
        let a = accessors.get(i).ok_or_else(|| {
            err(format!(
                "{what}: accessor {i} does not exist (there are {})",
                accessors.len()
            ))
        })?;
        let count = a["count"]
            .as_u64()
            .ok_or_else(|| err(format!("accessors[{i}]: no count")))? as usize;
        let components = match a["type"].as_str() {
            Some("SCALAR") => 1,
            Some("VEC2") => 2,
            Some("VEC3") => 3,
            Some("VEC4") | Some("MAT2") => 4,
            Some("MAT3") => 9,
            Some("MAT4") => 16,
            other => return Err(err(format!("accessors[{i}]: unknown type {other:?}"))),
        };
        let ctype = a["componentType"].as_u64().unwrap_or(0);
        let size = match ctype {
            5120 | 5121 => 1,
            5122 | 5123 => 2,
            5125 | 5126 => 4,
            _ => {
                return Err(err(format!(
                    "accessors[{i}]: unknown componentType {ctype}"
                )))
            }
        };
        let normalized = a["normalized"].as_bool().unwrap_or(false);
        let decode = |b: &[u8]| -> f64 {
            match ctype {
                5120 => {
                    let v = b[0] as i8 as f64;
                    if normalized {
                        (v / 127.0).max(-1.0)
                    } else {
                        v
                    }
                }
                5121 => {
                    let v = f64::from(b[0]);
                    if normalized {
                        v / 255.0
                    } else {
                        v
                    }
                }
                5122 => {
                    let v = f64::from(i16::from_le_bytes([b[0], b[1]]));
                    if normalized {
                        (v / 32767.0).max(-1.0)
                    } else {
                        v
                    }
                }
                5123 => {
                    let v = f64::from(u16::from_le_bytes([b[0], b[1]]));
                    if normalized {
                        v / 65535.0
                    } else {
                        v
                    }
                }
                5125 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                _ => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            }
        };
        let elem = components * size;
        // The span is checked before anything is allocated: a count from the
        // file is only trusted once the bytes it needs are there.
        let view = match a["bufferView"].as_u64() {
            Some(bv) => {
                let (bytes, stride) = self.view(root, bv as usize, i, elem, vertex, warnings)?;
                let offset = a["byteOffset"].as_u64().unwrap_or(0) as usize;
                let end = count
                    .checked_sub(1)
                    .map(|last| {
                        last.checked_mul(stride)
                            .and_then(|x| x.checked_add(offset))
                            .and_then(|x| x.checked_add(elem))
                    })
                    .unwrap_or(Some(0));
                match end {
                    Some(end) if end <= bytes.len() => {}
                    _ => {
                        return Err(err(format!(
                            "accessors[{i}] ({what}): {count} elements of {elem} bytes from byte {offset} (stride {stride}) lie past the end of its buffer view ({} bytes)",
                            bytes.len()
                        )))
                    }
                }
                Some((bytes, stride, offset))
            }
            None if count > MAX_VIEWLESS_COUNT => {
                return Err(err(format!(
                    "accessors[{i}] ({what}): {count} elements without a buffer view (at most {MAX_VIEWLESS_COUNT})"
                )))
            }
            None => None,
        };
        let mut values = vec![
            0.0;
            count.checked_mul(components).ok_or_else(|| err(format!(
                "accessors[{i}] ({what}): count {count} too large"
            )))?
        ];
        if let Some((bytes, stride, offset)) = view {
            for e in 0..count {
                let start = offset + e * stride;
                let chunk = &bytes[start..start + elem];
                for c in 0..components {
                    values[e * components + c] = decode(&chunk[c * size..(c + 1) * size]);
                }
            }
        }
        if let Some(sparse) = a.get("sparse") {
            let n = sparse["count"].as_u64().unwrap_or(0) as usize;
            if n > count {
                return Err(err(format!(
                    "accessors[{i}].sparse: count {n} exceeds the accessor's {count}"
                )));
            }
            let ind = &sparse["indices"];
            let isize = match ind["componentType"].as_u64() {
                Some(5121) => 1,
                Some(5123) => 2,
                Some(5125) => 4,
                other => {
                    return Err(err(format!(
                        "accessors[{i}].sparse.indices: componentType {other:?}"
                    )))
                }
            };
            let (ib, _) = self.view(
                root,
                ind["bufferView"].as_u64().unwrap_or(u64::MAX) as usize,
                i,
                isize,
                false,
                warnings,
            )?;
            let ioff = ind["byteOffset"].as_u64().unwrap_or(0) as usize;
            let vals = &sparse["values"];
            let (vb, _) = self.view(
                root,
                vals["bufferView"].as_u64().unwrap_or(u64::MAX) as usize,
                i,
                elem,
                false,
                warnings,
            )?;
            let voff = vals["byteOffset"].as_u64().unwrap_or(0) as usize;
            for s in 0..n {
                let at = ioff.saturating_add(s * isize);
                let b = ib.get(at..at.saturating_add(isize)).ok_or_else(|| {
                    err(format!("accessors[{i}].sparse: index {s} past its buffer"))
                })?;
                let target = match isize {
                    1 => b[0] as usize,
                    2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
                };
                if target >= count {
                    return Err(err(format!(
                        "accessors[{i}].sparse: index {target} ≥ count {count}"
                    )));
                }
                let at = voff.saturating_add(s * elem);
                let chunk = vb.get(at..at.saturating_add(elem)).ok_or_else(|| {
                    err(format!("accessors[{i}].sparse: value {s} past its buffer"))
                })?;
                for c in 0..components {
                    values[target * components + c] = decode(&chunk[c * size..(c + 1) * size]);
                }
            }
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(err(format!(
                "accessors[{i}] ({what}): a value is not finite"
            )));
        }
        Ok(Accessor {
            count,
            components,
            values,
        })
    }

    /// The bytes of buffer view `v` and its stride.
    fn view(
        &self,
        root: &Value,
        v: usize,
        accessor: usize,
        elem: usize,
        vertex: bool,
        warnings: &mut Vec<Warning>,
    ) -> Result<(&[u8], usize), ParseError> {
        let views = root["bufferViews"]
            .as_array()
            .map_or(&[][..], |a| a.as_slice());
        let bv = views.get(v).ok_or_else(|| {
            err(format!(
                "accessors[{accessor}]: buffer view {v} does not exist (there are {})",
                views.len()
            ))
        })?;
        let b = bv["buffer"].as_u64().unwrap_or(u64::MAX) as usize;
        let data = self
            .data
            .get(b)
            .ok_or_else(|| err(format!("bufferViews[{v}]: buffer {b} does not exist")))?;
        let offset = bv["byteOffset"].as_u64().unwrap_or(0) as usize;
        let length = bv["byteLength"].as_u64().unwrap_or(0) as usize;
        let bytes = data
            .get(offset..offset.saturating_add(length))
            .ok_or_else(|| {
                err(format!(
                "bufferViews[{v}]: bytes {offset}..{} lie past the end of buffer {b} ({} bytes)",
                offset.saturating_add(length),
                data.len()
            ))
            })?;
        let stride = match bv["byteStride"].as_u64() {
            Some(s) => {
                if !vertex {
                    warnings.push(Warning {
                        position: None,
                        message: format!("bufferViews[{v}] has a byteStride, which the spec allows only for vertex attributes; read anyway"),
                    });
                }
                (s as usize).max(elem)
            }
            None => elem,
        };
        Ok((bytes, stride))
    }
}

impl Buffers {
    /// Checks every buffer view and accessor of the file, used or not: a
    /// range past its buffer, a dangling index or a non-finite value is an
    /// error naming the accessor or view, whatever later reads it.
    pub fn validate_all(&self, root: &Value) -> Result<(), ParseError> {
        let views = root["bufferViews"]
            .as_array()
            .map_or(&[][..], |a| a.as_slice());
        for (v, bv) in views.iter().enumerate() {
            let b = bv["buffer"]
                .as_u64()
                .ok_or_else(|| err(format!("bufferViews[{v}]: no buffer index")))?
                as usize;
            let data = self.data.get(b).ok_or_else(|| {
                err(format!(
                    "bufferViews[{v}]: buffer {b} does not exist (there are {})",
                    self.data.len()
                ))
            })?;
            let offset = bv["byteOffset"].as_u64().unwrap_or(0);
            let length = bv["byteLength"]
                .as_u64()
                .ok_or_else(|| err(format!("bufferViews[{v}]: no byteLength")))?;
            let end = offset.saturating_add(length);
            if end > data.len() as u64 {
                return Err(err(format!(
                    "bufferViews[{v}]: bytes {offset}..{end} lie past the end of buffer {b} ({} bytes)",
                    data.len()
                )));
            }
        }
        let count = root["accessors"].as_array().map_or(0, Vec::len);
        // Strides are judged where the accessor is used (vertex or not).
        let mut ignored = Vec::new();
        for i in 0..count {
            self.read(
                root,
                &Value::from(i),
                &format!("accessors[{i}]"),
                true,
                &mut ignored,
            )?;
        }
        Ok(())
    }
}
