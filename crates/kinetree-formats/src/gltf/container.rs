//! The GLB container: a header, a JSON chunk and an optional binary chunk.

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
