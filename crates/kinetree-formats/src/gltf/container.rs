//! The GLB container: a header, a JSON chunk and an optional binary chunk.
//! Read (either a GLB or `.gltf` JSON text) and written.

use super::document::err;
use crate::diagnostics::ParseError;

/// Splits a GLB into its JSON and its binary chunk.
pub(super) fn split_glb(bytes: &[u8]) -> Result<(&str, Option<&[u8]>), ParseError> {
    let u32_at = |i: usize| -> Result<u32, ParseError> {
        bytes
            .get(i..i + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .ok_or_else(|| {
                err(format!(
                    "truncated GLB: ends at byte {} of a header",
                    bytes.len()
                ))
            })
    };
    if bytes.get(..4) != Some(b"glTF") {
        return Err(err("not a GLB file: bad magic (expected `glTF`)"));
    }
    if u32_at(4)? != 2 {
        return Err(err(format!("GLB version {} (expected 2)", u32_at(4)?)));
    }
    let total = u32_at(8)? as usize;
    if total > bytes.len() {
        return Err(err(format!(
            "truncated GLB: header says {total} bytes, file has {}",
            bytes.len()
        )));
    }
    let (mut at, mut json, mut bin) = (12usize, None, None);
    while at + 8 <= total {
        let (len, kind) = (u32_at(at)? as usize, u32_at(at + 4)?);
        let data = bytes.get(at + 8..at + 8 + len).ok_or_else(|| {
            err(format!(
                "truncated GLB: chunk at byte {at} runs past the end"
            ))
        })?;
        match kind {
            0x4E4F_534A => {
                json = Some(
                    std::str::from_utf8(data).map_err(|_| err("GLB JSON chunk is not UTF-8"))?,
                )
            }
            0x004E_4942 => bin = Some(data),
            _ => {}
        }
        at += 8 + len;
    }
    Ok((json.ok_or_else(|| err("GLB without a JSON chunk"))?, bin))
}

/// The JSON text and binary chunk of a `.gltf` (JSON text, no chunk) or a GLB.
pub(super) fn split_any(bytes: &[u8]) -> Result<(&str, Option<&[u8]>), ParseError> {
    if bytes.is_empty() {
        return Err(err("empty file: expected glTF JSON or a GLB"));
    }
    // JSON text starts with `{` (after a BOM or white space); anything else must be a GLB.
    let text_start = bytes
        .iter()
        .position(|b| !b" \t\r\n\xEF\xBB\xBF".contains(b));
    if text_start.is_some_and(|i| bytes[i] == b'{') {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| err("not a glTF file: neither JSON text nor GLB"))?;
        Ok((text, None))
    } else {
        split_glb(bytes)
    }
}

/// A GLB of `doc` and the binary chunk `bin` (none when empty), each
/// chunk padded to four bytes as the spec asks (JSON with spaces).
pub(super) fn glb_bytes(doc: &serde_json::Value, mut bin: Vec<u8>) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).unwrap_or_default();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let chunk = |len: usize| if len == 0 { 0 } else { 8 + len };
    let total = 12 + 8 + json.len() + chunk(bin.len());
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
        out.extend_from_slice(&bin);
    }
    out
}
