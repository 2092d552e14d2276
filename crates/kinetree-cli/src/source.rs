//! Where models come from: a file (by its extension) or `builtin:NAME`.

use anyhow::{anyhow, bail, Context};
use kinetree::collision::{Geometry, Obstacle};
use kinetree::model::builtin;
use kinetree::Model;
use kinetree_formats::bvh::{parse_bvh, Bvh, BvhSkeleton};
use kinetree_formats::gltf::{parse_gltf, LoadedGltf};
use kinetree_formats::{parse_urdf, UrdfOptions, Warning};

pub struct Source {
    pub model: Model,
    pub warnings: Vec<Warning>,
    /// What to call the model in messages: the path or `builtin:NAME`.
    pub label: String,
    /// For a BVH file: the file as read and its skeleton (whose model is `model`).
    pub bvh: Option<Box<(Bvh, BvhSkeleton)>>,
    /// Collision shapes and obstacles the file states (URDF, MJCF).
    pub geometry: Geometry,
    pub obstacles: Vec<Obstacle>,
    /// Where shapes stand in for what the file states (printed by `simulate`).
    pub collision_warnings: Vec<Warning>,
    /// URDF collision meshes, read by `simulate` only.
    pub meshes: Vec<kinetree_formats::urdf::MeshCollision>,
    /// A glTF file's first animation, resampled at 60 fps (BVH clips come from `bvh`).
    pub clip: Option<kinetree::animation::Clip>,
    /// The configuration the file starts from, where it states one (MJCF).
    pub initial_q: Option<Vec<f64>>,
    /// Whether the file is MuJoCo's MJCF.
    pub mjcf: bool,
    /// URDF `<visual>`s, their meshes read by [`Source::visuals`].
    pub visual_specs: Vec<kinetree_formats::urdf::VisualSpec>,
    /// A glTF's meshes on nodes without a skin, on their nodes' links.
    pub gltf_visuals: Vec<kinetree::visual::Visual>,
    /// A glTF file as read (its skinned meshes, animations, nodes), so that
    /// drawing it does not read it again.
    pub gltf: Option<Box<kinetree_formats::gltf::Gltf>>,
}

/// Which of a model's shapes to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// What the model looks like.
    Visual,
    /// What it collides with.
    Collision,
}

/// The colour of collision shapes: a translucent-looking orange.
const COLLISION_COLOR: kinetree::visual::Rgba = [0.95, 0.55, 0.2, 1.0];
/// The colour of shaded bones.
const BONE_COLOR: kinetree::visual::Rgba = [0.66, 0.74, 0.9, 1.0];

/// A glTF's rigid meshes as visuals on their nodes' links: vertices scaled
/// by the node's rest scale, which the model's rigid frames drop.
fn rigid_visuals(g: &kinetree_formats::gltf::Gltf, model: &Model) -> Vec<kinetree::visual::Visual> {
    use kinetree::math::Vec3;
    let names = g.link_names();
    let rest = g.world(&g.locals_at(None, 0.0));
    g.rigid
        .iter()
        .filter_map(|p| {
            let f = model.frame_id(names.get(p.node)?)?;
            let frame = &model.frames()[f];
            let m = rest.get(p.node)?;
            let scale = |c: usize| Vec3::new(m[0][c], m[1][c], m[2][c]).norm();
            let s = Vec3::new(scale(0), scale(1), scale(2));
            let mesh = kinetree::mesh::TriangleMesh {
                vertices: p
                    .positions
                    .iter()
                    .map(|v| Vec3::new(v[0] * s[0], v[1] * s[1], v[2] * s[2]))
                    .collect(),
                triangles: p.triangles.iter().map(|t| t.map(|i| i as u32)).collect(),
            };
            let white = p.base_color.iter().all(|c| *c == 1.0);
            Some(kinetree::visual::Visual {
                name: format!("{}#{}", frame.name, p.node),
                joint: frame.parent_joint,
                link: Some(f),
                placement: frame.placement,
                shape: kinetree::visual::VisualShape::Mesh(std::sync::Arc::new(mesh)),
                color: if white {
                    kinetree::visual::DEFAULT_COLOR
                } else {
                    p.base_color.map(|c| c as f32)
                },
            })
        })
        .collect()
}

/// Reads a file as UTF-8 text, naming the file in errors.
pub fn read_text(spec: &str) -> anyhow::Result<String> {
    let bytes = std::fs::read(spec).with_context(|| format!("{spec}: cannot read the file"))?;
    if bytes.is_empty() {
        bail!("{spec}: the file is empty");
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{spec}: not UTF-8 text (byte {}): a binary file?",
            e.utf8_error().valid_up_to()
        )
    })
}

/// Whether an XML file is MuJoCo's (its root element is `<mujoco>`).
fn is_mjcf(text: &str) -> bool {
    // The first element after the prolog and comments.
    let mut rest = text;
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("<?") {
            rest = r.split_once("?>").map_or("", |(_, b)| b);
        } else if let Some(r) = rest.strip_prefix("<!--") {
            rest = r.split_once("-->").map_or("", |(_, b)| b);
        } else {
            return rest.starts_with("<mujoco");
        }
    }
}

/// Reads a BVH file.
pub fn load_bvh(spec: &str) -> anyhow::Result<(Bvh, Vec<Warning>)> {
    let text = read_text(spec)?;
    let loaded = parse_bvh(&text).map_err(|e| anyhow::anyhow!("{spec}: {e}"))?;
    Ok((loaded.bvh, loaded.warnings))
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
        return Ok(Source::of_model(model, Vec::new(), spec));
    }
    let ext = std::path::Path::new(spec)
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "bvh" => {
            let (bvh, warnings) = load_bvh(spec)?;
            if floating_base {
                bail!("{spec}: --floating-base does not apply to BVH (its roots already move)");
            }
            let skeleton = bvh
                .skeleton(1.0)
                .map_err(|e| anyhow::anyhow!("{spec}: {e}"))?;
            let mut src = Source::of_model(skeleton.model.clone(), warnings, spec);
            src.bvh = Some(Box::new((bvh, skeleton)));
            Ok(src)
        }
        "gltf" | "glb" => {
            let loaded = load_gltf(spec)?;
            let mut warnings = loaded.warnings;
            let skel = loaded
                .gltf
                .skeleton(&mut warnings)
                .map_err(|e| anyhow::anyhow!("{spec}: {e}"))?;
            if floating_base {
                bail!(
                    "{spec}: --floating-base does not apply to glTF (animated roots already move)"
                );
            }
            let clip = if loaded.gltf.animations.is_empty() {
                None
            } else {
                Some(
                    loaded
                        .gltf
                        .clip(&skel, 0, 60.0)
                        .map_err(|e| anyhow::anyhow!("{spec}: {e}"))?,
                )
            };
            let gltf_visuals = rigid_visuals(&loaded.gltf, &skel.model);
            let mut src = Source::of_model(skel.model, warnings, spec);
            src.clip = clip;
            src.gltf_visuals = gltf_visuals;
            src.gltf = Some(Box::new(loaded.gltf));
            Ok(src)
        }
        "urdf" | "xml" | "mjcf" | "xacro" | "" => {
            let text = read_text(spec)?;
            if ext == "mjcf" || (ext == "xml" && is_mjcf(&text)) {
                return load_mjcf(spec, &text, floating_base);
            }
            let loaded = parse_urdf(&text, &UrdfOptions { floating_base })
                .map_err(|e| anyhow::anyhow!("{spec}: {e}"))?;
            Ok(Source::of_loaded(loaded, spec))
        }
        other => {
            bail!("{spec}: unknown model format `.{other}`; expected a .urdf, MJCF .xml, .bvh, .gltf or .glb file, or builtin:NAME")
        }
    }
}

/// An MJCF model; its includes are read relative to its folder.
fn load_mjcf(spec: &str, text: &str, floating_base: bool) -> anyhow::Result<Source> {
    let dir = std::path::Path::new(spec)
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    let read = |name: &str| {
        std::fs::read(dir.join(name)).map_err(|e| format!("{}: {e}", dir.join(name).display()))
    };
    let loaded = kinetree_formats::mjcf::parse_mjcf(text, &read)
        .map_err(|e| anyhow::anyhow!("{spec}: {e}"))?;
    if floating_base {
        bail!("{spec}: --floating-base does not apply to MJCF (give the body a free joint)");
    }
    Ok(Source {
        mjcf: true,
        ..Source::of_loaded(loaded, spec)
    })
}

impl Source {
    /// Whether the file is MuJoCo's MJCF.
    pub fn is_mjcf(&self) -> bool {
        self.mjcf
    }

    /// A model with nothing else the file states (built-ins, BVH, glTF).
    fn of_model(model: Model, warnings: Vec<Warning>, spec: &str) -> Source {
        Source {
            model,
            warnings,
            label: spec.to_string(),
            bvh: None,
            geometry: Geometry::default(),
            obstacles: Vec::new(),
            collision_warnings: Vec::new(),
            meshes: Vec::new(),
            clip: None,
            initial_q: None,
            mjcf: false,
            visual_specs: Vec::new(),
            gltf_visuals: Vec::new(),
            gltf: None,
        }
    }

    /// A URDF or MJCF reader's answer.
    fn of_loaded(loaded: kinetree_formats::Loaded, spec: &str) -> Source {
        Source {
            geometry: loaded.geometry,
            obstacles: loaded.obstacles,
            collision_warnings: loaded.collision_warnings,
            meshes: loaded.meshes,
            initial_q: loaded.initial_q,
            visual_specs: loaded.visuals,
            ..Source::of_model(loaded.model, loaded.warnings, spec)
        }
    }

    /// An MJCF file's visual geoms, read again with their meshes.
    fn mjcf_shapes(&self) -> anyhow::Result<Vec<kinetree::visual::Visual>> {
        let text = read_text(&self.label)?;
        let dir = std::path::Path::new(&self.label)
            .parent()
            .map(std::path::Path::to_path_buf)
            .unwrap_or_default();
        let read = |name: &str| {
            std::fs::read(dir.join(name)).map_err(|e| format!("{}: {e}", dir.join(name).display()))
        };
        let loaded = kinetree_formats::mjcf::parse_mjcf_with_visuals(&text, &read)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(loaded.shapes)
    }

    /// The glTF behind the model, where it has skinned meshes.
    pub fn skinned_gltf(&self) -> Option<&kinetree_formats::gltf::Gltf> {
        self.gltf.as_deref().filter(|g| !g.all_skinned.is_empty())
    }

    /// Whether the file states shapes to draw (URDF visuals, MJCF geoms).
    pub fn has_shapes(&self) -> bool {
        !self.visual_specs.is_empty() || self.mjcf || !self.gltf_visuals.is_empty()
    }

    /// The shapes of `layer`, meshes read from beside the file; warnings
    /// name the meshes that could not be read (the rest still show). A
    /// model without shapes (BVH, glTF, built-ins) gets shaded bones, and
    /// an MJCF model shows its geoms (meshes as their convex hulls).
    pub fn visuals(&self, layer: Layer) -> (Vec<kinetree::visual::Visual>, Vec<String>) {
        use kinetree::visual::{bone_visuals, collision_visuals};
        let read = |name: &str| kinetree_formats::urdf::read_urdf_file(&self.label, name);
        match layer {
            Layer::Visual if !self.gltf_visuals.is_empty() => {
                (self.gltf_visuals.clone(), Vec::new())
            }
            Layer::Visual if !self.visual_specs.is_empty() => {
                let (visuals, warnings) =
                    kinetree_formats::urdf::read_visuals(&self.model, &self.visual_specs, &read);
                (visuals, warnings.iter().map(|w| w.to_string()).collect())
            }
            Layer::Visual if self.mjcf => match self.mjcf_shapes() {
                Ok(shapes) if !shapes.is_empty() => (shapes, Vec::new()),
                Ok(_) => (bone_visuals(&self.model, BONE_COLOR), Vec::new()),
                Err(e) => (
                    collision_visuals(&self.geometry, BONE_COLOR),
                    vec![format!(
                        "its visual geoms were not read ({e}); collision shapes stand in"
                    )],
                ),
            },
            Layer::Visual => (bone_visuals(&self.model, BONE_COLOR), Vec::new()),
            Layer::Collision => {
                let mut geometry = self.geometry.clone();
                let mut warnings = self.collision_warnings.clone();
                kinetree_formats::urdf::read_collision_meshes(
                    &mut geometry,
                    &mut warnings,
                    &self.meshes,
                    &read,
                );
                let notes = warnings
                    .iter()
                    .filter(|w| w.message.contains("not read") || w.message.contains("not found"))
                    .map(|w| w.to_string())
                    .collect();
                (collision_visuals(&geometry, COLLISION_COLOR), notes)
            }
        }
    }

    /// Whether the model is y-up: `--up` where given, else BVH and glTF are
    /// (their convention), robots and MJCF are not.
    pub fn y_up(&self, up: Option<&str>) -> bool {
        match up {
            Some(u) => u == "y",
            None => {
                self.bvh.is_some() || self.label.ends_with(".gltf") || self.label.ends_with(".glb")
            }
        }
    }

    /// The configuration to show first: a clip's first frame, else the
    /// file's own start, else neutral.
    pub fn start_q(&self, clip: Option<&kinetree::animation::Clip>) -> Vec<f64> {
        use kinetree::animation::{Interpolation, Wrap};
        if let Some(c) = clip {
            let mut q = vec![0.0; self.model.nq()];
            if c.sample(
                &self.model,
                c.start(),
                Interpolation::Linear,
                Wrap::Clamp,
                &mut q,
            )
            .is_ok()
            {
                return q;
            }
        }
        self.initial_q
            .clone()
            .unwrap_or_else(|| kinetree::model::configuration::neutral(&self.model))
    }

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
            .frames()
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

/// The MODEL argument of a command.
pub fn model_spec(m: &clap::ArgMatches) -> &str {
    m.get_one::<String>("model")
        .map(String::as_str)
        .unwrap_or("")
}

/// Whether a path names a glTF file (`.gltf` or `.glb`).
pub fn is_gltf(path: &str) -> bool {
    let p = path.to_ascii_lowercase();
    p.ends_with(".gltf") || p.ends_with(".glb")
}

/// A glTF file and the buffers and images its URIs name.
pub fn load_gltf(path: &str) -> anyhow::Result<LoadedGltf> {
    let bytes = std::fs::read(path).with_context(|| format!("{path}: cannot read the file"))?;
    parse_gltf(&bytes, &beside(path)).map_err(|e| anyhow!("{path}: {e}"))
}

/// Reads the files a glTF's URIs name, from the folder of `path`.
pub fn beside(path: &str) -> impl Fn(&str) -> Result<Vec<u8>, String> {
    let dir = std::path::Path::new(path)
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    move |uri: &str| {
        std::fs::read(dir.join(uri)).map_err(|e| format!("{}: {e}", dir.join(uri).display()))
    }
}

/// [`load_gltf`], printing the warnings.
pub fn load_gltf_noisy(path: &str) -> anyhow::Result<LoadedGltf> {
    let loaded = load_gltf(path)?;
    for w in &loaded.warnings {
        eprintln!("warning: {path}: {w}");
    }
    Ok(loaded)
}
