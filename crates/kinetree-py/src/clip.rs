//! `kinetree.Clip`: the motion of a BVH file or of a glTF animation, on the
//! skeleton the file states, sampled at any times into stacked `q`.

use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree_formats::bvh::parse_bvh;
use kinetree_formats::gltf::{parse_gltf, Gltf, GltfSkeleton};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::arrays::slice;
use crate::errors::{error, Kind};
use crate::model::{folder, parse_error, read_text, PyModel};

/// Where the motion comes from.
enum Motion {
    /// A BVH file's frames as a clip.
    Bvh(Clip),
    /// A glTF animation, sampled as the file's own samplers state it.
    Gltf(Box<(Gltf, GltfSkeleton)>, usize),
}

/// A motion on its skeleton: `model`, and `sample(times)` → (N, nq).
#[pyclass(frozen, module = "kinetree._kinetree", name = "Clip")]
pub struct PyClip {
    motion: Motion,
    model: Py<PyModel>,
    #[pyo3(get)]
    /// The take's or animation's name.
    name: String,
    #[pyo3(get)]
    /// Length of the motion (s).
    duration: f64,
    #[pyo3(get)]
    /// Frames a second of the file (BVH); None for glTF (its keys may be uneven).
    frame_rate: Option<f64>,
    #[pyo3(get)]
    /// The file's bones (BVH joints, glTF nodes), in file order.
    bone_names: Vec<String>,
    #[pyo3(get)]
    /// Each bone's frame in `model` (index into `model.frame_names`).
    bone_frames: Vec<usize>,
}

fn interpolation(name: &str) -> PyResult<Interpolation> {
    match name {
        "step" => Ok(Interpolation::Step),
        "linear" => Ok(Interpolation::Linear),
        "cubic" => Ok(Interpolation::Cubic),
        other => Err(error(
            Kind::Input,
            format!("interpolation {other:?}: expected \"step\", \"linear\" or \"cubic\""),
        )),
    }
}

/// Reads a clip (see `kinetree.load_clip`).
#[pyfunction]
#[pyo3(signature = (path, animation = None))]
pub fn load_clip(
    py: Python<'_>,
    path: &str,
    animation: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyClip> {
    let spec =
        std::path::absolute(path).map_or_else(|_| path.to_string(), |p| p.display().to_string());
    let ext = std::path::Path::new(&spec)
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let warn = |w: &[kinetree_formats::Warning]| w.iter().map(|w| format!("{spec}: {w}")).collect();
    match ext.as_str() {
        "bvh" => {
            if animation.is_some() {
                return Err(error(
                    Kind::Input,
                    "animation= is for glTF files: a BVH file holds one motion",
                ));
            }
            let loaded = parse_bvh(&read_text(&spec)?).map_err(|e| parse_error(&spec, e))?;
            let bvh = loaded.bvh;
            let skel = bvh.skeleton(1.0).map_err(|e| parse_error(&spec, e))?;
            let clip = bvh.clip(&skel).map_err(|e| parse_error(&spec, e))?;
            let frame_rate = (bvh.frame_time > 0.0).then(|| 1.0 / bvh.frame_time);
            Ok(PyClip {
                name: clip.name.clone(),
                duration: clip.duration(),
                frame_rate,
                bone_names: bvh.joints.iter().map(|j| j.name.clone()).collect(),
                bone_frames: skel.frames.clone(),
                model: Py::new(
                    py,
                    PyModel::from_parts(skel.model, spec.clone(), warn(&loaded.warnings)),
                )?,
                motion: Motion::Bvh(clip),
            })
        }
        "gltf" | "glb" => {
            let bytes = std::fs::read(&spec).map_err(|e| {
                error(
                    Kind::FileNotFound,
                    format!("{spec}: cannot read the file: {e}"),
                )
            })?;
            let dir = folder(&spec);
            let beside =
                move |uri: &str| std::fs::read(dir.join(uri)).map_err(|e| format!("{uri}: {e}"));
            let loaded = parse_gltf(&bytes, &beside).map_err(|e| parse_error(&spec, e))?;
            let gltf = loaded.gltf;
            let mut warnings = loaded.warnings;
            let skel = gltf
                .skeleton(&mut warnings)
                .map_err(|e| parse_error(&spec, e))?;
            let names: Vec<Option<&str>> =
                gltf.animations.iter().map(|a| a.name.as_deref()).collect();
            let index = match animation {
                None => 0,
                Some(a) => match a.extract::<usize>() {
                    Ok(k) => k,
                    Err(_) => {
                        let name: String = a.extract().map_err(|_| {
                            error(Kind::Input, "animation: expected an index or a name")
                        })?;
                        names
                            .iter()
                            .position(|n| *n == Some(name.as_str()))
                            .ok_or_else(|| {
                                error(
                                    Kind::Name,
                                    format!(
                                        "{spec}: no animation named {name:?}; it has {names:?}"
                                    ),
                                )
                            })?
                    }
                },
            };
            let Some(chosen) = gltf.animations.get(index) else {
                return Err(error(
                    Kind::Name,
                    format!(
                        "{spec}: no animation {index}; it has {}",
                        gltf.animations.len()
                    ),
                ));
            };
            let (name, duration) = (chosen.name.clone().unwrap_or_default(), chosen.duration());
            let bone_names = gltf
                .nodes
                .iter()
                .enumerate()
                .map(|(i, n)| n.name.clone().unwrap_or_else(|| format!("node{i}")))
                .collect();
            let bone_frames = skel.frames.clone();
            let model = skel.model.clone();
            Ok(PyClip {
                name,
                duration,
                frame_rate: None,
                bone_names,
                bone_frames,
                model: Py::new(
                    py,
                    PyModel::from_parts(model, spec.clone(), warn(&warnings)),
                )?,
                motion: Motion::Gltf(Box::new((gltf, skel)), index),
            })
        }
        other => Err(error(
            Kind::Input,
            format!("{spec}: unknown clip format `.{other}`; expected a .bvh, .gltf or .glb file"),
        )),
    }
}

#[pymethods]
impl PyClip {
    /// The skeleton the motion plays on.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<PyModel> {
        self.model.clone_ref(py)
    }
    /// `q` at each of `times` (s): an (N, nq) array (a number gives (nq,)).
    /// BVH frames are interpolated (`interpolation`: "step", "linear",
    /// "cubic"); glTF is sampled by its own samplers. `looped` wraps times
    /// past the end instead of holding the last pose.
    #[pyo3(signature = (times, interpolation = "linear", looped = false))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        times: &Bound<'py, PyAny>,
        interpolation: &str,
        looped: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let interp = self::interpolation(interpolation)?;
        let np = py.import("numpy")?;
        let one = np.call_method1("ndim", (times,))?.extract::<usize>()? == 0;
        let array = np
            .call_method1("ascontiguousarray", (times, np.getattr("float64")?))?
            .call_method0("ravel")?;
        let times: PyReadonlyArray1<'py, f64> = array.extract().map_err(|_| {
            error(
                Kind::Input,
                "times: expected a number or an array of numbers",
            )
        })?;
        let times = slice(&times, "times", 1)?;
        let model = self.model.get().inner.clone();
        let nq = model.nq();
        let wrap = if looped { Wrap::Loop } else { Wrap::Clamp };
        let neutral = kinetree::model::configuration::neutral(&model);
        let out = py.detach(|| {
            let mut out = vec![0.0; times.len() * nq];
            for (t, q) in times.iter().zip(out.chunks_exact_mut(nq.max(1))) {
                match &self.motion {
                    Motion::Bvh(clip) => clip
                        .sample(&model, *t, interp, wrap, q)
                        .map_err(|e| e.to_string())?,
                    Motion::Gltf(g, animation) => {
                        let (gltf, skel) = (&g.0, &g.1);
                        let t = match wrap {
                            Wrap::Loop if self.duration > 0.0 => t.rem_euclid(self.duration),
                            _ => t.clamp(0.0, self.duration),
                        };
                        q.copy_from_slice(&neutral);
                        gltf.q_at(skel, Some(*animation), t, q);
                    }
                }
            }
            Ok::<_, String>(out)
        });
        let n = times.len();
        let flat = PyArray1::from_vec(py, out.map_err(|e| error(Kind::Input, e))?);
        if one {
            Ok(flat.into_any())
        } else {
            flat.call_method1("reshape", ((n, nq),))
        }
    }
    fn __repr__(&self) -> String {
        format!(
            "kinetree.Clip({:?}, duration={:.3} s, bones={})",
            self.name,
            self.duration,
            self.bone_names.len()
        )
    }
}
