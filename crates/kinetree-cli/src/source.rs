//! Where models come from: a file (by its extension) or `builtin:NAME`.

use anyhow::{bail, Context};
use kinetree::model::builtin;
use kinetree::Model;
use kinetree_formats::{parse_urdf, UrdfOptions, Warning};

pub struct Source {
    pub model: Model,
    pub warnings: Vec<Warning>,
    /// What to call the model in messages: the path or `builtin:NAME`.
    pub label: String,
}

pub fn load(spec: &str, floating_base: bool) -> anyhow::Result<Source> {
    if let Some(name) = spec.strip_prefix("builtin:") {
        let Some(mut b) = builtin::builder(name) else {
            bail!(
                "{spec}: unknown built-in model; expected one of {}",
                builtin::NAMES.map(|n| format!("builtin:{n}")).join(", ")
            );
        };
        if floating_base {
            b = b.floating_base();
        }
        let model = b
            .build()
            .with_context(|| format!("{spec}: invalid built-in model"))?;
        return Ok(Source {
            model,
            warnings: Vec::new(),
            label: spec.to_string(),
        });
    }
    let bytes = std::fs::read(spec).with_context(|| format!("{spec}: cannot read the file"))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{spec}: not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        )
    })?;
    let ext = std::path::Path::new(spec)
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "urdf" | "xml" | "xacro" | "" => {
            let loaded = parse_urdf(&text, &UrdfOptions { floating_base })
                .map_err(|e| anyhow::anyhow!("{spec}: {e}"))?;
            Ok(Source {
                model: loaded.model,
                warnings: loaded.warnings,
                label: spec.to_string(),
            })
        }
        other => {
            bail!("{spec}: unknown model format `.{other}`; expected a .urdf file or builtin:NAME")
        }
    }
}

impl Source {
    /// Prints the warnings to stderr, each naming the file.
    pub fn print_warnings(&self) {
        for w in &self.warnings {
            eprintln!("warning: {}: {w}", self.label);
        }
    }
}

/// The frame called `name` (links first), or an error listing the links.
pub fn frame_named(
    model: &Model,
    label: &str,
    name: &str,
) -> anyhow::Result<kinetree::model::FrameId> {
    use kinetree::model::FrameKind;
    model.frame_id(name).ok_or_else(|| {
        let links: Vec<&str> = model
            .frames
            .iter()
            .filter(|f| f.kind == FrameKind::Body)
            .map(|f| f.name.as_str())
            .collect();
        anyhow::anyhow!(
            "{label}: no link or frame named `{name}`; links are: {}",
            links.join(", ")
        )
    })
}
