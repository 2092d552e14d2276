//! `kinetree view`: a local web page (served by the binary, its own HTML,
//! CSS and JavaScript) showing a model in 3D with joint sliders, a target
//! dragged and solved live by IK, a clip's playback and the workspace.
//!
//! The server listens on 127.0.0.1 only and computes one answer at a time;
//! a malformed or unknown request gets a 4xx status with a JSON message
//! `{"error"}`, and the next request is served as usual.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::{anyhow, Context};
use clap::{Arg, ArgMatches, Command};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::ik::{Goal, GoalKind, IkOptions, IkSolver, Solver};
use kinetree::math::{Real, Vec3};
use kinetree::model::{configuration, JointKind};
use kinetree::spatial::Pose;
use kinetree::{Data, Model};
use serde_json::{json, Value};

use super::render::clip_of;
use crate::args::floating_arg;
use crate::picture::skeleton::skeleton;
use crate::source::{self, Source};

const INDEX: &str = include_str!("../view/index.html");
const SCRIPT: &str = include_str!("../view/app.js");
const STYLE: &str = include_str!("../view/style.css");

/// The model on show and what the page asks of it.
struct Scene {
    src: Source,
    clip: Option<Clip>,
    y_up: bool,
    data: Data,
    /// The models the page may switch to: the one given and the built-ins.
    given: String,
}

impl Scene {
    fn new(spec: &str, floating: bool, up: Option<&str>) -> anyhow::Result<Scene> {
        let src = source::load(spec, floating)?;
        src.print_warnings();
        let clip = clip_of(&src)?;
        let y_up = src.y_up(up);
        let data = Data::new(&src.model);
        Ok(Scene {
            src,
            clip,
            y_up,
            data,
            given: spec.to_string(),
        })
    }

    fn model(&self) -> &Model {
        &self.src.model
    }

    fn describe(&self) -> Value {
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
        let frames: Vec<&str> = model
            .frames()
            .iter()
            .filter(|f| {
                f.parent_joint != 0
                    && matches!(
                        f.kind,
                        kinetree::model::FrameKind::Body | kinetree::model::FrameKind::Operational
                    )
            })
            .map(|f| f.name.as_str())
            .collect();
        json!({
            "name": model.name(),
            "label": self.src.label,
            "nq": model.nq(),
            "joints": joints,
            "frames": frames,
            "q": self.src.start_q(self.clip.as_ref()),
            "up": if self.y_up { "y" } else { "z" },
            "clip": self.clip.as_ref().map(|c| json!({"start": c.start(), "end": c.end()})),
            "solvers": ["auto", "lm", "dls", "adaptive-dls", "pinv", "sdls", "transpose"],
            "models": models(&self.given),
        })
    }

    fn pose(&mut self, q: &[Real]) -> Result<Value, (u16, String)> {
        let s = skeleton(&self.src.model, &mut self.data, q).map_err(|e| (400, e.to_string()))?;
        Ok(json!({
            "points": s.points.iter().map(|p| p.0).collect::<Vec<_>>(),
            "bones": s.bones,
            "root": s.root,
            "names": s.names,
            "axes": s.axes.iter().map(|a| [a[0].0, a[1].0, a[2].0]).collect::<Vec<_>>(),
        }))
    }
}

fn finite(x: Real) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn models(given: &str) -> Vec<String> {
    let mut out = vec![given.to_string()];
    for n in kinetree::model::builtin::NAMES {
        let b = format!("builtin:{n}");
        if b != given {
            out.push(b);
        }
    }
    out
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

fn query(path: &str, key: &str) -> Option<String> {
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

fn route(scene: &mut Scene, method: &str, path: &str, request_body: &[u8]) -> Reply {
    let base = path.split('?').next().unwrap_or("");
    match (method, base) {
        ("GET", "/api/model") => Ok(scene.describe()),
        ("POST", "/api/load") => {
            let request: LoadRequest = body(request_body)?;
            let name = request.model.as_str();
            if !models(&scene.given).iter().any(|m| m == name) {
                return Err((
                    404,
                    format!(
                        "unknown model `{name}`; the page can show {}",
                        models(&scene.given).join(", ")
                    ),
                ));
            }
            let given = scene.given.clone();
            let mut next = Scene::new(name, false, None).map_err(|e| (404, e.to_string()))?;
            next.given = given;
            *scene = next;
            Ok(scene.describe())
        }
        ("POST", "/api/fk") => {
            let request: FkRequest = body(request_body)?;
            let q = checked_q(scene, &request.q)?;
            scene.pose(&q)
        }
        ("POST", "/api/ik") => {
            let request: IkRequest = body(request_body)?;
            let q = checked_q(scene, &request.q)?;
            if request.target.iter().any(|x| !x.is_finite()) {
                return Err(bad("\"target\" must hold three finite numbers"));
            }
            let target = Vec3(request.target);
            let frame_name = request.frame.as_str();
            let frame = scene
                .model()
                .frame_id(frame_name)
                .ok_or_else(|| (404, format!("no link or frame named `{frame_name}`")))?;
            let solver_name = request.solver.as_deref().unwrap_or("auto");
            let solver = Solver::from_name(solver_name)
                .ok_or_else(|| bad(format!("unknown solver `{solver_name}`")))?;
            let goal = Goal::new(frame, Pose::from_translation(target), GoalKind::Position);
            let options = IkOptions {
                solver,
                max_iterations: 100,
                max_time: Duration::from_millis(20),
                max_restarts: 0,
                ..Default::default()
            };
            // Sized per request: the solver borrows the model, which /api/load replaces.
            let model = scene.model();
            let mut solver = IkSolver::new(model);
            // A floating base stays put unless asked: the limbs reach, the body does not fly.
            let hold = request.hold_base.unwrap_or(true);
            let floating = model
                .joints()
                .iter()
                .position(|j| j.kind == JointKind::Floating);
            if let (true, Some(root)) = (hold, floating) {
                let base = model.frames().iter().position(|f| {
                    f.parent_joint == root && f.kind == kinetree::model::FrameKind::Body
                });
                solver.set_base(base);
            }
            let report = solver.solve(&[goal], &q, &options);
            let mut out = scene.pose(&report.q)?;
            out["q"] = json!(report.q);
            out["converged"] = json!(report.converged);
            out["status"] = json!(report.status.name());
            out["position_error"] = json!(report.position_error);
            out["iterations"] = json!(report.iterations);
            out["time_us"] = json!(report.time.as_secs_f64() * 1e6);
            Ok(out)
        }
        ("GET", "/api/clip") => {
            let t: Real = query(path, "t")
                .ok_or_else(|| bad("expected ?t=SECONDS"))?
                .parse()
                .ok()
                .filter(|t: &Real| t.is_finite())
                .ok_or_else(|| bad("t must be a finite number of seconds"))?;
            let model = scene.src.model.clone();
            let clip = scene
                .clip
                .as_ref()
                .ok_or_else(|| (404, "this model has no clip".to_string()))?;
            let mut q = vec![0.0; model.nq()];
            clip.sample(&model, t, Interpolation::Linear, Wrap::Clamp, &mut q)
                .map_err(|e| bad(e.to_string()))?;
            let mut out = scene.pose(&q)?;
            out["q"] = json!(q);
            out["t"] = json!(t);
            Ok(out)
        }
        ("GET", "/api/workspace") => {
            let frame_name = query(path, "frame").ok_or_else(|| bad("expected ?frame=LINK"))?;
            let model = scene.model();
            let frame = model
                .frame_id(&frame_name)
                .ok_or_else(|| (404, format!("no link or frame named `{frame_name}`")))?;
            let points = workspace_points(model, frame, 4000).map_err(bad)?;
            Ok(json!({"frame": frame_name, "points": points}))
        }
        (
            _,
            "/api/model" | "/api/load" | "/api/fk" | "/api/ik" | "/api/clip" | "/api/workspace",
        ) => Err((405, format!("{method} is not allowed on {base}"))),
        _ => Err((404, format!("no such page: {base}"))),
    }
}

/// Positions of `frame` at random configurations within the limits.
fn workspace_points(model: &Model, frame: usize, n: usize) -> Result<Vec<[Real; 3]>, String> {
    let mut rng = kinetree::random::Rng::new(7);
    let mut data = Data::new(model);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let mut q = configuration::random(model, &mut rng);
        // Keep a floating base where it is: the cloud is the limbs' reach.
        for j in &model.joints()[1..] {
            if j.kind == JointKind::Floating {
                q[j.idx_q..j.idx_q + 3].iter_mut().for_each(|x| *x = 0.0);
            }
        }
        kinetree::kinematics::frames_forward_kinematics(model, &mut data, &q)
            .map_err(|e| e.to_string())?;
        out.push(data.world_from_frame[frame].translation.0);
    }
    Ok(out)
}

fn respond(stream: &mut TcpStream, status: u16, kind: &str, body: &[u8]) -> std::io::Result<()> {
    let reason = match status {
        200 => "OK",
        204 => "No Content",
        400 => "Bad Request",
        404 => "Not Found",
        405 => "Method Not Allowed",
        413 => "Payload Too Large",
        _ => "Error",
    };
    write!(
        stream,
        "HTTP/1.1 {status} {reason}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    stream.write_all(body)?;
    stream.flush()
}

/// Reads one request: method, path and body (at most 1 MB).
fn read_request(stream: &TcpStream) -> Result<(String, String, Vec<u8>), (u16, String)> {
    let mut reader = BufReader::new(stream.try_clone().map_err(|e| bad(e.to_string()))?);
    let mut line = String::new();
    reader
        .read_line(&mut line)
        .map_err(|e| bad(format!("unreadable request: {e}")))?;
    let mut parts = line.split_whitespace();
    let (Some(method), Some(path)) = (parts.next(), parts.next()) else {
        return Err(bad("malformed request line"));
    };
    let (method, path) = (method.to_string(), path.to_string());
    let mut length = 0usize;
    for _ in 0..100 {
        let mut h = String::new();
        if reader.read_line(&mut h).map_err(|e| bad(e.to_string()))? == 0 {
            break;
        }
        let h = h.trim_end();
        if h.is_empty() {
            break;
        }
        if let Some((k, v)) = h.split_once(':') {
            if k.eq_ignore_ascii_case("content-length") {
                length = v
                    .trim()
                    .parse()
                    .map_err(|_| bad("Content-Length is not a number"))?;
            }
        }
    }
    if length > 1 << 20 {
        return Err((413, "the body is over 1 MB".into()));
    }
    let mut body = vec![0; length];
    reader
        .read_exact(&mut body)
        .map_err(|e| bad(format!("the body is shorter than its Content-Length: {e}")))?;
    Ok((method, path, body))
}

fn serve_one(scene: &Mutex<Scene>, mut stream: TcpStream) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(5)))?;
    let (method, path, body) = match read_request(&stream) {
        Ok(r) => r,
        Err((status, msg)) => {
            let body = json!({ "error": msg }).to_string();
            return respond(&mut stream, status, "application/json", body.as_bytes());
        }
    };
    let page = match (method.as_str(), path.split('?').next().unwrap_or("")) {
        ("GET", "/") | ("GET", "/index.html") => Some(("text/html; charset=utf-8", INDEX)),
        ("GET", "/app.js") => Some(("text/javascript; charset=utf-8", SCRIPT)),
        ("GET", "/style.css") => Some(("text/css; charset=utf-8", STYLE)),
        _ => None,
    };
    if let Some((kind, text)) = page {
        return respond(&mut stream, 200, kind, text.as_bytes());
    }
    if path == "/favicon.ico" {
        return respond(&mut stream, 204, "text/plain", b"");
    }
    // A request that panicked before cannot poison the scene for good.
    let mut scene = scene.lock().unwrap_or_else(|p| p.into_inner());
    match route(&mut scene, &method, &path, &body) {
        Ok(v) => respond(
            &mut stream,
            200,
            "application/json",
            v.to_string().as_bytes(),
        ),
        Err((status, msg)) => {
            let body = json!({ "error": msg }).to_string();
            respond(&mut stream, status, "application/json", body.as_bytes())
        }
    }
}

/// The `view` subcommand and its arguments.
pub fn view_command() -> Command {
    Command::new("view")
        .about("A live view in the browser on 127.0.0.1: orbit, joint sliders, drag a target solved by IK, play a BVH clip")
        .arg(Arg::new("model").value_name("MODEL").help("a model file (URDF, MJCF, BVH, glTF) or builtin:NAME; a BVH or animated glTF plays as a clip (default builtin:humanoid)"))
        .arg(floating_arg())
        .arg(Arg::new("port").long("port").value_name("N").default_value("8080").value_parser(clap::value_parser!(u16)).help("the port (0: any free one; the address is printed)"))
        .arg(Arg::new("up").long("up").value_parser(["y", "z"]).help("the up axis (default y for BVH and glTF, z otherwise)"))
}

pub fn run_view(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let spec = m
        .get_one::<String>("model")
        .map_or("builtin:humanoid", String::as_str);
    let up = m.get_one::<String>("up").map(String::as_str);
    let scene = Scene::new(spec, m.get_flag("floating-base"), up)?;
    let port = *m.get_one::<u16>("port").unwrap_or(&8080);
    let listener = TcpListener::bind(("127.0.0.1", port))
        .with_context(|| format!("cannot listen on 127.0.0.1:{port}"))?;
    let addr = listener.local_addr()?;
    println!(
        "kinetree view: {} at http://{addr}/ (Ctrl-C to stop)",
        scene.src.label
    );
    std::io::stdout().flush()?;
    let scene = Arc::new(Mutex::new(scene));
    for stream in listener.incoming() {
        match stream {
            // A thread per connection reads its request, so that an idle
            // socket (a browser's preconnect) holds up nobody; answers are
            // computed one at a time under the lock.
            Ok(s) => {
                let scene = Arc::clone(&scene);
                std::thread::spawn(move || {
                    // A client that goes away mid-answer is its own business.
                    let _ = serve_one(&scene, s);
                });
            }
            Err(e) => eprintln!("warning: a connection failed: {e}"),
        }
    }
    Err(anyhow!("the listener stopped"))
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
