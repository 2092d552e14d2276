//! What the page shows: the models it may switch between, each read once
//! and shared, and one tab's model, configuration and FK workspace.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use kinetree::animation::Clip;
use kinetree::math::Real;
use kinetree::model::{FrameKind, JointKind};
use kinetree::{Data, Model};
use serde_json::{json, Value};

use super::super::render::clip_of;
use super::beside::Beside;
use super::look::{row_major, Shapes, Skins};
use crate::picture::skeleton::skeleton;
use crate::source::{self, Layer, Source};

/// A model as read, with its clip and up axis; shared by every tab showing it.
pub struct Loaded {
    pub src: Source,
    pub clip: Option<Clip>,
    pub y_up: bool,
    /// The name the page knows it by: the launch file's name, or `builtin:NAME`.
    pub name: String,
    /// A motion's contacts (`simulate`'s output), by line: time and contacts.
    pub contacts: Vec<(Real, Value)>,
    /// A second body played beside it (`--beside`, the launch model only).
    pub beside: Option<Beside>,
    /// Its shapes, visual and collision, read when a tab first asks.
    shapes: [OnceLock<Shapes>; 2],
    skins: OnceLock<Option<Skins>>,
}

impl Loaded {
    fn new(src: Source, clip: Option<Clip>, y_up: bool, name: String) -> Loaded {
        Loaded {
            src,
            clip,
            y_up,
            name,
            contacts: Vec::new(),
            beside: None,
            shapes: [OnceLock::new(), OnceLock::new()],
            skins: OnceLock::new(),
        }
    }

    /// The shapes of `layer`, their meshes read on first use.
    pub fn shapes(&self, layer: Layer) -> &Shapes {
        let k = usize::from(layer == Layer::Collision);
        self.shapes[k].get_or_init(|| Shapes::new(&self.src, layer))
    }

    /// The contacts of the motion's line at or before `t`, if it has any.
    pub fn contacts_at(&self, t: Real) -> Option<&Value> {
        let k = self.contacts.partition_point(|(time, _)| *time <= t);
        self.contacts.get(k.checked_sub(1)?).map(|(_, c)| c)
    }

    /// A glTF's skinned meshes, if it has any.
    pub fn skins(&self) -> Option<&Skins> {
        self.skins.get_or_init(|| Skins::new(&self.src)).as_ref()
    }
}

/// The models the page may show: the one given at launch (with its launch
/// options, kept when a tab switches back) and the built-ins, each read on
/// first use.
pub struct Catalog {
    spec: String,
    name: String,
    launch: Arc<Loaded>,
    /// The built-ins read so far.
    loaded: Mutex<HashMap<String, Arc<Loaded>>>,
}

impl Catalog {
    /// Reads the launch model (its errors end the command, with paths); a
    /// `motion` (timed JSON lines of `q`, as `simulate` writes them) becomes
    /// its clip, with the contacts of each line; `beside` (a BVH or glTF
    /// motion) is played next to it.
    pub fn new(
        spec: &str,
        floating: bool,
        up: Option<&str>,
        motion: Option<&str>,
        beside: Option<&str>,
    ) -> anyhow::Result<Catalog> {
        let name = if spec.starts_with("builtin:") {
            spec.to_string()
        } else {
            std::path::Path::new(spec)
                .file_name()
                .map_or_else(|| spec.to_string(), |n| n.to_string_lossy().into_owned())
        };
        let src = source::load(spec, floating)?;
        src.print_warnings();
        let mut clip = clip_of(&src)?;
        let y_up = src.y_up(up);
        let mut contacts = Vec::new();
        if let Some(path) = motion {
            let (motion, lines) = read_motion(&src.model, path)?;
            clip = Some(motion);
            contacts = lines;
        }
        let beside = match beside {
            Some(b) if clip.is_none() => anyhow::bail!(
                "--beside {b}: {spec} has no motion to play it beside (give --motion)"
            ),
            Some(b) => Some(Beside::new(
                b,
                &src.model,
                &src.start_q(clip.as_ref()),
                y_up,
            )?),
            None => None,
        };
        let mut launch = Loaded::new(src, clip, y_up, name.clone());
        launch.contacts = contacts;
        launch.beside = beside;
        Ok(Catalog {
            spec: spec.to_string(),
            launch: Arc::new(launch),
            name,
            loaded: Mutex::new(HashMap::new()),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<Loaded>>> {
        self.loaded.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The launch model, read with the launch options.
    pub fn launch(&self) -> Arc<Loaded> {
        Arc::clone(&self.launch)
    }

    pub fn label(&self) -> &str {
        &self.spec
    }

    /// The names the page may ask for: the launch model first.
    pub fn names(&self) -> Vec<String> {
        let mut out = vec![self.name.clone()];
        for n in kinetree::model::builtin::NAMES {
            let b = format!("builtin:{n}");
            if b != self.name {
                out.push(b);
            }
        }
        out
    }

    /// The model called `name`, read now if no tab has shown it yet.
    pub fn get(&self, name: &str) -> anyhow::Result<Arc<Loaded>> {
        if name == self.name {
            return Ok(self.launch());
        }
        if let Some(l) = self.lock().get(name) {
            return Ok(Arc::clone(l));
        }
        let loaded = self.read(name)?;
        Ok(Arc::clone(
            self.lock().entry(name.to_string()).or_insert(loaded),
        ))
    }

    /// A built-in, with default options.
    fn read(&self, name: &str) -> anyhow::Result<Arc<Loaded>> {
        let src = source::load(name, false)?;
        let clip = clip_of(&src)?;
        let y_up = src.y_up(None);
        Ok(Arc::new(Loaded::new(src, clip, y_up, name.to_string())))
    }
}

/// One tab's state: its model, the configuration last shown and FK workspace.
pub struct Scene {
    pub loaded: Arc<Loaded>,
    pub data: Data,
    /// The configuration last posed (the workspace cloud is drawn about its base).
    pub q: Vec<Real>,
}

impl Scene {
    pub fn new(loaded: Arc<Loaded>) -> Scene {
        let data = Data::new(&loaded.src.model);
        let q = loaded.src.start_q(loaded.clip.as_ref());
        Scene { loaded, data, q }
    }

    pub fn model(&self) -> &Model {
        &self.loaded.src.model
    }

    /// The frames the page can reach for: links and operational frames
    /// (a tool centre point) that move.
    pub fn reachable_frames(&self) -> Vec<usize> {
        self.model()
            .frames()
            .iter()
            .enumerate()
            .filter(|(_, f)| {
                f.parent_joint != 0 && matches!(f.kind, FrameKind::Body | FrameKind::Operational)
            })
            .map(|(i, _)| i)
            .collect()
    }

    pub fn describe(&self, models: Vec<String>) -> Value {
        let model = self.model();
        let joints: Vec<Value> = model
            .joints()
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, j)| {
                let limits: Vec<Value> = (j.idx_q..j.idx_q + j.nq)
                    .map(|k| json!([finite(model.lower()[k]), finite(model.upper()[k])]))
                    .collect();
                json!({
                    "index": i, "name": j.name, "parent": j.parent,
                    "kind": format!("{:?}", j.kind).to_lowercase(),
                    "idx_q": j.idx_q, "nq": j.nq, "limits": limits,
                })
            })
            .collect();
        let frames: Vec<&str> = self
            .reachable_frames()
            .into_iter()
            .map(|f| model.frames()[f].name.as_str())
            .collect();
        let floating = model.joints().iter().any(|j| j.kind == JointKind::Floating);
        json!({
            "name": model.name(),
            "label": self.loaded.name,
            "nq": model.nq(),
            "joints": joints,
            "frames": frames,
            "floating": floating,
            "q": self.q,
            "up": if self.loaded.y_up { "y" } else { "z" },
            "clip": self.loaded.clip.as_ref().map(|c| json!({"start": c.start(), "end": c.end()})),
            "solvers": ["auto", "lm", "dls", "adaptive-dls", "pinv", "sdls", "transpose"],
            "models": models,
            "shapes": self.loaded.src.has_shapes(),
            "skinned": self.loaded.skins().is_some(),
            "beside": self.loaded.beside.as_ref().map(|b| b.label()),
        })
    }

    /// The skeleton at `q` and where each reachable frame is (in the order
    /// `describe` lists them); `q` becomes the tab's configuration.
    pub fn pose(&mut self, q: &[Real]) -> Result<Value, (u16, String)> {
        let s = skeleton(&self.loaded.src.model, &mut self.data, q)
            .map_err(|e| (400, e.to_string()))?;
        self.q = q.to_vec();
        let frame_points: Vec<[Real; 3]> = self
            .reachable_frames()
            .into_iter()
            .map(|f| self.data.world_from_frame[f].translation.0)
            .collect();
        Ok(json!({
            "points": s.points.iter().map(|p| p.0).collect::<Vec<_>>(),
            "bones": s.bones,
            "root": s.root,
            "names": s.names,
            "axes": s.axes.iter().map(|a| [a[0].0, a[1].0, a[2].0]).collect::<Vec<_>>(),
            "frame_points": frame_points,
            "joint_poses": self.data.world_from_joint.iter()
                .map(|p| row_major(&kinetree::math::affine(&p.rotation, p.translation)))
                .collect::<Vec<_>>(),
        }))
    }
}

/// A motion file as a clip through its lines (played linearly between
/// them) and each line's contacts.
fn read_motion(model: &Model, path: &str) -> anyhow::Result<(Clip, Vec<(Real, Value)>)> {
    let mut keys = Vec::new();
    let mut contacts = Vec::new();
    crate::timed::read_timed_lines_using(path, "motion", "q", &["contacts"], |line| {
        let q = line.q.as_ref().ok_or("expected \"q\"")?;
        let q = kinetree_formats::json::q_from_json(model, q).map_err(|e| e.to_string())?;
        keys.push(super::keys::Key { t: line.t, q });
        if let Some(c) = &line.contacts {
            contacts.push((line.t, c.clone()));
        }
        Ok(())
    })?;
    if keys.len() > super::keys::MAX_MOTION_LINES {
        anyhow::bail!(
            "{path}: {} lines; the viewer plays at most {}",
            keys.len(),
            super::keys::MAX_MOTION_LINES
        );
    }
    let clip = super::keys::clip_through_lines(model, &keys)
        .map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
    Ok((clip, contacts))
}

fn finite(x: Real) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// A tab's scene and when it was last asked for.
type Tab = (Arc<Mutex<Scene>>, u64);

/// Each tab's scene, by the id the page makes for itself; the least recently
/// used goes when there are too many.
pub struct Sessions {
    map: Mutex<HashMap<String, Tab>>,
    clock: std::sync::atomic::AtomicU64,
}

/// How many tabs keep their own state at once.
pub const MAX_SESSIONS: usize = 64;

impl Sessions {
    pub fn new() -> Sessions {
        Sessions {
            map: Mutex::new(HashMap::new()),
            clock: std::sync::atomic::AtomicU64::new(0),
        }
    }

    /// The scene of tab `id`, made with `fresh` for a tab not seen before.
    pub fn get(&self, id: &str, fresh: impl FnOnce() -> Scene) -> Arc<Mutex<Scene>> {
        let now = self
            .clock
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut map = self.map.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((scene, used)) = map.get_mut(id) {
            *used = now;
            return Arc::clone(scene);
        }
        if map.len() >= MAX_SESSIONS {
            if let Some(oldest) = map
                .iter()
                .min_by_key(|(_, (_, used))| *used)
                .map(|(k, _)| k.clone())
            {
                map.remove(&oldest);
            }
        }
        let scene = Arc::new(Mutex::new(fresh()));
        map.insert(id.to_string(), (Arc::clone(&scene), now));
        scene
    }
}

/// A tab's id as the page sends it: 1 to 64 letters, digits, `-` or `_`.
pub fn valid_session_id(id: &str) -> bool {
    (1..=64).contains(&id.len())
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
}
