//! glTF extensions: what kinetree reads, what it may safely pass over, and
//! what changes the meaning of the data so that reading on would be wrong.

use serde_json::Value;

use crate::diagnostics::{ParseError, Warning};

/// Extensions whose data kinetree reads as the extension defines it
/// (quantized attributes are normalized or integer accessors, which the
/// accessor reader decodes).
const IMPLEMENTED: &[&str] = &["KHR_mesh_quantization"];

/// Prefixes of extensions that only change appearance (materials, textures,
/// lights): the nodes, skins, animations and vertices kinetree reads are the
/// same without them.
const APPEARANCE_ONLY: &[&str] = &[
    "KHR_materials_",
    "KHR_texture_",
    "KHR_lights_",
    "EXT_texture_",
];

fn appearance_only(name: &str) -> bool {
    APPEARANCE_ONLY.iter().any(|p| name.starts_with(p))
}

fn names<'a>(root: &'a Value, key: &str) -> Result<Vec<&'a str>, ParseError> {
    match &root[key] {
        Value::Null => Ok(Vec::new()),
        Value::Array(items) => items
            .iter()
            .map(|x| {
                x.as_str().ok_or_else(|| {
                    ParseError::new(None, format!("{key}: expected extension names, found {x}"))
                })
            })
            .collect(),
        other => Err(ParseError::new(
            None,
            format!("{key}: expected a list of extension names, found {other}"),
        )),
    }
}

/// An error for a required extension kinetree does not implement (Draco,
/// meshopt and the like: the data cannot be read without it); a warning for
/// each used one it passes over.
pub fn check(root: &Value) -> Result<Vec<Warning>, ParseError> {
    for name in names(root, "extensionsRequired")? {
        if !IMPLEMENTED.contains(&name) && !appearance_only(name) {
            return Err(ParseError::new(
                None,
                format!(
                    "extensionsRequired: `{name}` is not supported by kinetree (supported: {}), and the file cannot be read without it",
                    IMPLEMENTED.join(", ")
                ),
            ));
        }
    }
    let mut warnings = Vec::new();
    for name in names(root, "extensionsUsed")? {
        if IMPLEMENTED.contains(&name) {
            continue;
        }
        let why = if appearance_only(name) {
            "it changes only appearance"
        } else {
            "its data is left out"
        };
        warnings.push(Warning {
            position: None,
            message: format!("extensionsUsed: `{name}` is not read by kinetree ({why})"),
        });
    }
    Ok(warnings)
}
