//! The page's API: what each `/api/*` call asks of a tab's scene and what
//! it answers, as JSON. Errors are `(status, message)`; the server turns
//! them into `{"error"}` answers.

use std::time::Duration;

use kinetree::animation::{Interpolation, Wrap};
use kinetree::ik::{Goal, GoalKind, IkOptions, IkSolver, Solver};
use kinetree::math::{Real, Vec3};
use kinetree::model::{configuration, FrameKind, JointKind};
use kinetree::spatial::Pose;
use kinetree::{Data, Model};
use serde_json::{json, Value};

use super::http::quote;
use super::keys;
use super::look::Skins;
use super::scene::{Catalog, Scene};
use crate::source::Layer;

/// The API's paths, for telling a wrong method (405) from a wrong path (404).
const PATHS: [&str; 12] = [
    "/api/texture",
    "/api/spline",
    "/api/export",
    "/api/shapes",
    "/api/geometry",
    "/api/skin",
    "/api/model",
    "/api/load",
    "/api/fk",
    "/api/ik",
    "/api/clip",
    "/api/workspace",
];

/// How many points the workspace cloud has.
const WORKSPACE_POINTS: usize = 4000;

/// An answer: JSON, or the bytes of a mesh.
pub enum Body {
    Json(Value),
    Binary(Vec<u8>),
}

type Reply = Result<Value, (u16, String)>;

fn bad(msg: impl Into<String>) -> (u16, String) {
    (400, msg.into())
}

/// `POST /api/load`.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct LoadRequest {
    model: String,
}

/// `POST /api/fk`.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct FkRequest {
    q: Vec<f64>,
}

/// `POST /api/spline`: the keyed spline's pose at `t`.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SplineRequest {
    keys: Vec<keys::Key>,
    t: f64,
}

/// `POST /api/export`: the keys as a file.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ExportRequest {
    keys: Vec<keys::Key>,
    format: String,
    fps: Option<f64>,
}

/// `POST /api/ik`.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct IkRequest {
    q: Vec<f64>,
    frame: String,
    target: [f64; 3],
    solver: Option<String>,
    hold_base: Option<bool>,
}

/// A JSON body read as a `T` (unknown fields refused), or a 400 naming what
/// is wrong.
fn body<T: serde::de::DeserializeOwned>(body: &[u8]) -> Result<T, (u16, String)> {
    let text = std::str::from_utf8(body).map_err(|_| bad("the body is not UTF-8"))?;
    kinetree_formats::input::from_str(text).map_err(|e| bad(format!("the body: {e}")))
}

fn checked_q(scene: &Scene, q: &[f64]) -> Result<Vec<Real>, (u16, String)> {
    let nq = scene.model().nq();
    if q.len() != nq {
        return Err(bad(format!(
            "\"q\" has {} numbers; the model needs {nq}",
            q.len()
        )));
    }
    if q.iter().any(|x| !x.is_finite()) {
        return Err(bad("\"q\" must hold finite numbers"));
    }
    let mut q = q.to_vec();
    configuration::normalize(scene.model(), &mut q).map_err(|e| bad(e.to_string()))?;
    Ok(q)
}

pub fn query(path: &str, key: &str) -> Option<String> {
    let (_, q) = path.split_once('?')?;
    q.split('&').find_map(|kv| {
        let (k, v) = kv.split_once('=')?;
        (k == key).then(|| percent_decode(v))
    })
}

/// `%XX` escapes and `+` (a space) of a query value; bad escapes stay as they are.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        match b[i] {
            b'%' if i + 2 < b.len() => match (hex(b[i + 1]), hex(b[i + 2])) {
                (Some(h), Some(l)) => {
                    out.push((h * 16 + l) as u8);
                    i += 3;
                    continue;
                }
                _ => out.push(b'%'),
            },
            b'+' => out.push(b' '),
            c => out.push(c),
        }
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Answers one API call on a tab's scene.
pub fn route(
    scene: &mut Scene,
    catalog: &Catalog,
    method: &str,
    path: &str,
    request_body: &[u8],
) -> Result<Body, (u16, String)> {
    let base = path.split('?').next().unwrap_or("");
    let layer = || match query(path, "layer").as_deref() {
        None | Some("visual") => Ok(Layer::Visual),
        Some("collision") => Ok(Layer::Collision),
        Some(other) => Err(bad(format!(
            "layer must be visual or collision, not `{}`",
            quote(other)
        ))),
    };
    let index = |what: &str, n: usize| id_below(path, what, n);
    match (method, base) {
        ("GET", "/api/shapes") => {
            let loaded = std::sync::Arc::clone(&scene.loaded);
            let mut v = loaded.shapes(layer()?).describe(&loaded.src.model);
            v["skins"] = loaded.skins().map_or(Value::Null, |s| s.describe());
            Ok(Body::Json(v))
        }
        ("GET", "/api/geometry") => {
            let shapes = scene.loaded.shapes(layer()?);
            let id = index("geometry", shapes.geometries.len())?;
            let budget = match query(path, "triangles") {
                None => None,
                Some(n) => Some(n.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| {
                    bad(format!(
                        "?triangles= must be a positive whole number, not `{}`",
                        quote(&n)
                    ))
                })?),
            };
            shapes
                .geometry_bytes(id, budget)
                .map(Body::Binary)
                .ok_or_else(|| (404, "no such geometry".into()))
        }
        ("GET", "/api/skin") => {
            let (skins, id) = skinned_primitive(scene, path)?;
            skins
                .primitive_bytes(id)
                .map(Body::Binary)
                .ok_or_else(|| (404, "no such primitive".into()))
        }
        ("GET", "/api/texture") => {
            let (skins, id) = skinned_primitive(scene, path)?;
            skins
                .texture(id)
                .map(|b| Body::Binary(b.to_vec()))
                .ok_or_else(|| (404, format!("skinned primitive {id} has no texture")))
        }
        ("POST", "/api/export") => {
            let request: ExportRequest = body(request_body)?;
            let model = scene.model();
            let clip = keys::clip_through(model, &request.keys).map_err(bad)?;
            keys::export(model, &clip, &request.format, request.fps.unwrap_or(30.0))
                .map(Body::Binary)
                .map_err(bad)
        }
        _ => json_route(scene, catalog, method, path, request_body).map(Body::Json),
    }
}

/// The `?id=` of `path`: one of `n` things called `what` (404 otherwise).
fn id_below(path: &str, what: &str, n: usize) -> Result<usize, (u16, String)> {
    query(path, "id")
        .and_then(|s| s.parse::<usize>().ok())
        .filter(|&i| i < n)
        .ok_or_else(|| {
            (
                404,
                format!("expected ?id= a {what} from 0 to {}", n.saturating_sub(1)),
            )
        })
}

/// The model's skins and the skinned primitive `?id=` names.
fn skinned_primitive<'s>(
    scene: &'s Scene,
    path: &str,
) -> Result<(&'s Skins, usize), (u16, String)> {
    let skins = scene
        .loaded
        .skins()
        .ok_or_else(|| (404, "this model has no skinned mesh".to_string()))?;
    Ok((skins, id_below(path, "skinned primitive", skins.len())?))
}

fn json_route(
    scene: &mut Scene,
    catalog: &Catalog,
    method: &str,
    path: &str,
    request_body: &[u8],
) -> Reply {
    let base = path.split('?').next().unwrap_or("");
    match (method, base) {
        ("GET", "/api/model") => Ok(scene.describe(catalog.names())),
        ("POST", "/api/load") => {
            let request: LoadRequest = body(request_body)?;
            let name = request.model.as_str();
            let names = catalog.names();
            if !names.iter().any(|m| m == name) {
                return Err((
                    404,
                    format!(
                        "unknown model `{}`; the page can show {}",
                        quote(name),
                        names.join(", ")
                    ),
                ));
            }
            let loaded = catalog.get(name).map_err(|e| (404, e.to_string()))?;
            *scene = Scene::new(loaded);
            Ok(scene.describe(names))
        }
        ("POST", "/api/fk") => {
            let request: FkRequest = body(request_body)?;
            let q = checked_q(scene, &request.q)?;
            let mut out = scene.pose(&q)?;
            skin_at_pose(scene, &mut out);
            Ok(out)
        }
        ("POST", "/api/ik") => ik(scene, body(request_body)?),
        ("POST", "/api/spline") => {
            let request: SplineRequest = body(request_body)?;
            if !request.t.is_finite() {
                return Err(bad("\"t\" must be a finite number of seconds"));
            }
            let loaded = std::sync::Arc::clone(&scene.loaded);
            let model = &loaded.src.model;
            let clip = keys::clip_through(model, &request.keys).map_err(bad)?;
            let q = keys::sample(model, &clip, request.t).map_err(bad)?;
            let mut out = scene.pose(&q)?;
            skin_at_pose(scene, &mut out);
            out["q"] = json!(q);
            out["t"] = json!(request.t);
            Ok(out)
        }
        ("GET", "/api/clip") => {
            let t: Real = query(path, "t")
                .ok_or_else(|| bad("expected ?t=SECONDS"))?
                .parse()
                .ok()
                .filter(|t: &Real| t.is_finite())
                .ok_or_else(|| bad("t must be a finite number of seconds"))?;
            let loaded = std::sync::Arc::clone(&scene.loaded);
            let clip = loaded
                .clip
                .as_ref()
                .ok_or_else(|| (404, "this model has no clip".to_string()))?;
            let model = &loaded.src.model;
            let mut q = vec![0.0; model.nq()];
            clip.sample(model, t, Interpolation::Linear, Wrap::Clamp, &mut q)
                .map_err(|e| bad(e.to_string()))?;
            let mut out = scene.pose(&q)?;
            out["q"] = json!(q);
            out["t"] = json!(t);
            if let Some(skins) = loaded.skins() {
                out["skin"] = skins.at_time(t);
            }
            if let Some(c) = loaded.contacts_at(t) {
                out["contacts"] = c.clone();
            }
            if let Some(b) = &loaded.beside {
                out["beside"] = b.at(t).map_err(bad)?;
            }
            Ok(out)
        }
        ("GET", "/api/workspace") => {
            let frame_name = query(path, "frame").ok_or_else(|| bad("expected ?frame=LINK"))?;
            let model = scene.model();
            let frame = model.frame_id(&frame_name).ok_or_else(|| {
                (
                    404,
                    format!("no link or frame named `{}`", quote(&frame_name)),
                )
            })?;
            let points = workspace_points(model, frame, &scene.q, WORKSPACE_POINTS).map_err(bad)?;
            Ok(json!({"frame": frame_name, "points": points}))
        }
        (_, b) if PATHS.contains(&b) => {
            Err((405, format!("{} is not allowed on {b}", quote(method))))
        }
        _ => Err((404, format!("no such page: {}", quote(base)))),
    }
}

/// `POST /api/ik`: the frame's origin to the target, from the page's `q`.
fn ik(scene: &mut Scene, request: IkRequest) -> Reply {
    let q = checked_q(scene, &request.q)?;
    if request.target.iter().any(|x| !x.is_finite()) {
        return Err(bad("\"target\" must hold three finite numbers"));
    }
    let target = Vec3(request.target);
    let frame_name = request.frame.as_str();
    let frame = scene.model().frame_id(frame_name).ok_or_else(|| {
        (
            404,
            format!("no link or frame named `{}`", quote(frame_name)),
        )
    })?;
    let solver_name = request.solver.as_deref().unwrap_or("auto");
    let solver = Solver::from_name(solver_name)
        .ok_or_else(|| bad(format!("unknown solver `{}`", quote(solver_name))))?;
    let goal = Goal::new(frame, Pose::from_translation(target), GoalKind::Position);
    let options = IkOptions {
        solver,
        max_iterations: 100,
        max_time: Duration::from_millis(20),
        max_restarts: 0,
        ..Default::default()
    };
    let model = scene.model();
    let mut solver = IkSolver::new(model);
    // A floating base stays put unless asked: the limbs reach, the body does not fly.
    let hold = request.hold_base.unwrap_or(true);
    let floating = model
        .joints()
        .iter()
        .position(|j| j.kind == JointKind::Floating);
    if let (true, Some(root)) = (hold, floating) {
        let base = model
            .frames()
            .iter()
            .position(|f| f.parent_joint == root && f.kind == FrameKind::Body);
        solver.set_base(base);
    }
    let report = solver.solve(&[goal], &q, &options);
    let mut out = scene.pose(&report.q)?;
    skin_at_pose(scene, &mut out);
    out["q"] = json!(report.q);
    out["converged"] = json!(report.converged);
    out["status"] = json!(report.status.name());
    out["position_error"] = json!(report.position_error);
    out["iterations"] = json!(report.iterations);
    out["time_us"] = json!(report.time.as_secs_f64() * 1e6);
    Ok(out)
}

/// A skinned glTF's joint matrices at the pose just computed.
fn skin_at_pose(scene: &Scene, out: &mut Value) {
    if let Some(skins) = scene.loaded.skins() {
        out["skin"] = skins.at_pose(scene.model(), &scene.data);
    }
}

/// Positions of `frame` at random configurations within the limits.
/// A floating base stays where `about` puts it: the cloud is the limbs' reach.
fn workspace_points(
    model: &Model,
    frame: usize,
    about: &[Real],
    n: usize,
) -> Result<Vec<[Real; 3]>, String> {
    let mut rng = kinetree::random::Rng::new(7);
    let mut data = Data::new(model);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let mut q = configuration::random(model, &mut rng);
        for j in &model.joints()[1..] {
            if j.kind == JointKind::Floating && about.len() == model.nq() {
                q[j.idx_q..j.idx_q + j.nq].copy_from_slice(&about[j.idx_q..j.idx_q + j.nq]);
            }
        }
        kinetree::kinematics::frames_forward_kinematics(model, &mut data, &q)
            .map_err(|e| e.to_string())?;
        out.push(data.world_from_frame[frame].translation.0);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_values_are_percent_decoded() {
        assert_eq!(
            query("/api/workspace?frame=RThumb%2Fend", "frame").unwrap(),
            "RThumb/end"
        );
        assert_eq!(
            query("/x?a=1&frame=left+hand%3a2", "frame").unwrap(),
            "left hand:2"
        );
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("%zz%4"), "%zz%4");
        assert_eq!(query("/x?a=1", "frame"), None);
    }
}
