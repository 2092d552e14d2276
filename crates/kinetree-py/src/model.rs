//! `kinetree.Model`: a model read from a file or built in, shared read-only
//! between threads, pickled as the file it came from.

use std::path::Path;
use std::sync::Arc;

use kinetree::model::{builtin, configuration};
use kinetree::random::Rng;
use kinetree_formats::bvh::parse_bvh;
use kinetree_formats::gltf::parse_gltf;
use kinetree_formats::mjcf::parse_mjcf;
use kinetree_formats::{parse_urdf, UrdfOptions};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{IntoPyDict, PyDict};

use crate::errors::{error, Kind};

/// A kinematic tree: joints, frames, limits, inertias. Read-only.
#[pyclass(frozen, module = "kinetree._kinetree", name = "Model")]
pub struct PyModel {
    pub inner: Arc<kinetree::Model>,
    /// What `load` was given (an absolute path or `builtin:NAME`), for pickling.
    spec: String,
    floating_base: bool,
    warnings: Vec<String>,
    /// Collision shapes and obstacles the file states (URDF, MJCF), for `simulate`.
    pub scene: Scene,
    /// Frame name → index as a Python dict, made on first use: a name is
    /// found by its cached hash, without converting it to Rust's UTF-8.
    frame_ids: PyOnceLock<Py<PyDict>>,
}

/// What a file states besides the tree: shapes on its links, static
/// obstacles, and which way is up (BVH and glTF are y-up, the rest z-up).
#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub geometry: kinetree::collision::Geometry,
    pub obstacles: Vec<kinetree::collision::Obstacle>,
    pub y_up: bool,
}

impl PyModel {
    /// A model read by another reader (a clip's skeleton).
    pub fn from_parts(model: kinetree::Model, spec: String, warnings: Vec<String>) -> PyModel {
        PyModel {
            inner: Arc::new(model),
            spec,
            floating_base: false,
            warnings,
            scene: Scene {
                y_up: true,
                ..Scene::default()
            },
            frame_ids: PyOnceLock::new(),
        }
    }

    /// The frames' indices by name: for a name that several frames share,
    /// the one `kinetree::Model::frame_id` finds.
    pub fn frame_ids<'py>(&self, py: Python<'py>) -> &Bound<'py, PyDict> {
        self.frame_ids
            .get_or_init(py, || {
                let ids = PyDict::new(py);
                for f in self.inner.frames() {
                    if let Some(k) = self.inner.frame_id(&f.name) {
                        // A dict of str to int: setting an item cannot fail.
                        let _ = ids.set_item(f.name.as_str(), k);
                    }
                }
                ids.unbind()
            })
            .bind(py)
    }
}

/// Reads a text file, naming it in errors.
pub fn read_text(spec: &str) -> PyResult<String> {
    let bytes = std::fs::read(spec).map_err(|e| {
        error(
            Kind::FileNotFound,
            format!("{spec}: cannot read the file: {e}"),
        )
    })?;
    String::from_utf8(bytes).map_err(|e| {
        error(
            Kind::Parse,
            format!(
                "{spec}: not UTF-8 text (byte {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// The folder of `spec`, where included and referenced files are found.
pub fn folder(spec: &str) -> std::path::PathBuf {
    Path::new(spec)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

pub fn parse_error(spec: &str, e: impl std::fmt::Display) -> PyErr {
    error(Kind::Parse, format!("{spec}: {e}"))
}

/// The model a file or built-in name states, and the readers' warnings.
fn read_model(spec: &str, floating_base: bool) -> PyResult<(kinetree::Model, Vec<String>, Scene)> {
    let warnings =
        |w: &[kinetree_formats::Warning]| w.iter().map(|w| format!("{spec}: {w}")).collect();
    if let Some(name) = spec.strip_prefix("builtin:") {
        let mut b = builtin::builder(name).ok_or_else(|| {
            let names: Vec<String> = builtin::NAMES
                .iter()
                .map(|n| format!("builtin:{n}"))
                .collect();
            error(
                Kind::Name,
                format!(
                    "{spec}: unknown built-in model; expected one of {}",
                    names.join(", ")
                ),
            )
        })?;
        if floating_base {
            b = b.floating_base();
        }
        let model = b.build().map_err(|e| parse_error(spec, e))?;
        return Ok((model, Vec::new(), Scene::default()));
    }
    let ext = Path::new(spec)
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let moving_root = |format: &str| {
        error(
            Kind::Input,
            format!("{spec}: floating_base does not apply to {format}: its root already moves"),
        )
    };
    match ext.as_str() {
        "bvh" => {
            if floating_base {
                return Err(moving_root("BVH"));
            }
            let loaded = parse_bvh(&read_text(spec)?).map_err(|e| parse_error(spec, e))?;
            let skeleton = loaded.bvh.skeleton(1.0).map_err(|e| parse_error(spec, e))?;
            Ok((skeleton.model, warnings(&loaded.warnings), Scene { y_up: true, ..Scene::default() }))
        }
        "gltf" | "glb" => {
            if floating_base {
                return Err(moving_root("glTF"));
            }
            let bytes = std::fs::read(spec)
                .map_err(|e| error(Kind::FileNotFound, format!("{spec}: cannot read the file: {e}")))?;
            let dir = folder(spec);
            let beside = move |uri: &str| std::fs::read(dir.join(uri)).map_err(|e| format!("{uri}: {e}"));
            let loaded = parse_gltf(&bytes, &beside).map_err(|e| parse_error(spec, e))?;
            let mut w = loaded.warnings;
            let skeleton = loaded.gltf.skeleton(&mut w).map_err(|e| parse_error(spec, e))?;
            Ok((skeleton.model, warnings(&w), Scene { y_up: true, ..Scene::default() }))
        }
        "urdf" | "xml" | "mjcf" => {
            let text = read_text(spec)?;
            let root = text.trim_start();
            let mjcf = ext == "mjcf" || (ext == "xml" && root.contains("<mujoco") && !root.contains("<robot"));
            if mjcf {
                if floating_base {
                    return Err(error(Kind::Input, format!("{spec}: floating_base does not apply to MJCF: give the body a free joint")));
                }
                let dir = folder(spec);
                let read = |name: &str| {
                    std::fs::read(dir.join(name)).map_err(|e| format!("{}: {e}", dir.join(name).display()))
                };
                let loaded = parse_mjcf(&text, &read).map_err(|e| parse_error(spec, e))?;
                let w = warnings(&loaded.warnings);
                return Ok((loaded.model, w, scene_of(loaded.geometry, loaded.obstacles)));
            }
            let loaded = parse_urdf(&text, &UrdfOptions { floating_base }).map_err(|e| parse_error(spec, e))?;
            let w = warnings(&loaded.warnings);
            Ok((loaded.model, w, scene_of(loaded.geometry, loaded.obstacles)))
        }
        other => Err(error(
            Kind::Input,
            format!("{spec}: unknown model format `.{other}`; expected a .urdf, MJCF .xml, .bvh, .gltf or .glb file, or builtin:NAME"),
        )),
    }
}

/// A Python dict as JSON (numpy numbers and arrays become plain numbers and lists).
fn json_of_dict(
    py: Python<'_>,
    values: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<serde_json::Value> {
    if !values.is_instance_of::<pyo3::types::PyDict>() {
        return Err(error(
            Kind::Input,
            format!("{what}: expected a dict {{joint name: value}}"),
        ));
    }
    let plain = py.eval(
        c"lambda x: x.tolist() if hasattr(x, 'tolist') else x",
        None,
        None,
    )?;
    let options = [
        ("default", plain),
        ("allow_nan", false.into_pyobject(py)?.to_owned().into_any()),
    ];
    let text: String = py
        .import("json")?
        .call_method("dumps", (values,), Some(&options.into_py_dict(py)?))
        .map_err(|e| error(Kind::Input, format!("{what}: {e}")))?
        .extract()?;
    serde_json::from_str(&text).map_err(|e| error(Kind::Input, format!("{what}: {e}")))
}

/// A robot file's shapes and obstacles (z-up).
fn scene_of(
    geometry: kinetree::collision::Geometry,
    obstacles: Vec<kinetree::collision::Obstacle>,
) -> Scene {
    Scene {
        geometry,
        obstacles,
        y_up: false,
    }
}

/// Reads a model (see `kinetree.load`).
#[pyfunction]
#[pyo3(signature = (path, floating_base = false))]
pub fn load_model(path: &str, floating_base: bool) -> PyResult<PyModel> {
    let spec = if path.starts_with("builtin:") {
        path.to_string()
    } else {
        // Absolute, so that a pickled model loads in a worker with another folder.
        std::path::absolute(path).map_or_else(|_| path.to_string(), |p| p.display().to_string())
    };
    let (model, warnings, scene) = read_model(&spec, floating_base)?;
    Ok(PyModel {
        inner: Arc::new(model),
        spec,
        floating_base,
        warnings,
        scene,
        frame_ids: PyOnceLock::new(),
    })
}

#[pymethods]
impl PyModel {
    /// The model's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }
    /// Size of a configuration `q`.
    #[getter]
    fn nq(&self) -> usize {
        self.inner.nq()
    }
    /// Size of a velocity `v` (and of accelerations and torques).
    #[getter]
    fn nv(&self) -> usize {
        self.inner.nv()
    }
    /// The moving joints, in model order (the order of `q` and `v`).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joints()[1..]
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }
    /// Each joint's first index in `q`, in the order of `joint_names`.
    #[getter]
    fn joint_q_index(&self) -> Vec<usize> {
        self.inner.joints()[1..].iter().map(|j| j.idx_q).collect()
    }
    /// Each joint's first index in `v`, in the order of `joint_names`.
    #[getter]
    fn joint_v_index(&self) -> Vec<usize> {
        self.inner.joints()[1..].iter().map(|j| j.idx_v).collect()
    }
    /// The name of each entry of a velocity-sized vector (as the CLI's `columns`).
    #[getter]
    fn v_labels(&self) -> Vec<String> {
        self.inner.v_labels()
    }
    /// How many frames the model has.
    #[getter]
    fn nframes(&self) -> usize {
        self.inner.frames().len()
    }
    /// Every frame (links, joints, fixed frames), in frame order.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.inner.frames().iter().map(|f| f.name.clone()).collect()
    }
    /// Lower limits of `q` (-inf where unbounded).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.lower())
    }
    /// Upper limits of `q` (+inf where unbounded).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.upper())
    }
    /// Mass of the moving bodies (kg).
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass()
    }
    /// Gravity (m/s², world frame).
    #[getter]
    fn gravity(&self) -> [f64; 3] {
        self.inner.gravity().0
    }
    /// What the reader warned about (unsupported content it skipped).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }
    /// The file (absolute path) or `builtin:NAME` the model was read from.
    #[getter]
    fn source(&self) -> String {
        self.spec.clone()
    }
    /// Whether `load` added a floating base.
    #[getter]
    fn floating_base(&self) -> bool {
        self.floating_base
    }
    /// The neutral configuration (zeros, identity quaternions).
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, configuration::neutral(&self.inner))
    }
    /// A random configuration within the limits (unbounded angles in [-π, π]),
    /// the same for the same seed.
    #[pyo3(signature = (seed = 1))]
    fn random<'py>(&self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, configuration::random(&self.inner, &mut Rng::new(seed)))
    }
    /// `q` from `{joint: value}` (as the CLI's `q`): a number, `[qx, qy, qz, qw]`
    /// or `[x, y, z, qx, qy, qz, qw]` per joint; joints not named stay at neutral.
    fn q_from_dict<'py>(
        &self,
        py: Python<'py>,
        values: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let value = json_of_dict(py, values, "q")?;
        let q = kinetree_formats::json::q_from_json(&self.inner, &value)
            .map_err(|e| error(Kind::Input, format!("q: {e}")))?;
        Ok(PyArray1::from_vec(py, q))
    }
    /// A velocity-sized vector (v, a, tau) from `{joint: value}`: a number per
    /// 1-DOF joint, a list of its nv numbers for the others; unnamed joints 0.
    #[pyo3(signature = (values, what = "v"))]
    fn v_from_dict<'py>(
        &self,
        py: Python<'py>,
        values: &Bound<'py, PyAny>,
        what: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let value = json_of_dict(py, values, what)?;
        let v = kinetree_formats::json::v_from_json(&self.inner, what, &value)
            .map_err(|e| error(Kind::Input, format!("{what}: {e}")))?;
        Ok(PyArray1::from_vec(py, v))
    }
    /// `{joint: value}` for `q`: numbers for 1-DOF joints, lists for the others.
    fn q_to_dict<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q: Vec<f64> = q
            .extract()
            .map_err(|_| error(Kind::Input, "q: expected a 1-D sequence of numbers"))?;
        if q.len() != self.inner.nq() {
            return Err(error(
                Kind::Input,
                format!("q has {} entries; model.nq is {}", q.len(), self.inner.nq()),
            ));
        }
        let text = kinetree_formats::json::q_to_json(&self.inner, &q).to_string();
        py.import("json")?.call_method1("loads", (text,))
    }
    /// The IK solver's default seed: the middle of the limits where bounded, neutral elsewhere.
    fn default_seed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, kinetree::ik::default_seed(&self.inner))
    }
    /// Frame index of `name` (or None).
    fn frame_id(&self, name: &str) -> Option<usize> {
        self.inner.frame_id(name)
    }
    fn __repr__(&self) -> String {
        format!(
            "kinetree.Model({:?}, nq={}, nv={}, frames={})",
            self.inner.name(),
            self.inner.nq(),
            self.inner.nv(),
            self.inner.frames().len()
        )
    }
    /// Pickled as the file it came from: a worker loads it again.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, bool))> {
        let load = py.import("kinetree._kinetree")?.getattr("load_model")?;
        Ok((load, (self.spec.clone(), self.floating_base)))
    }
}
