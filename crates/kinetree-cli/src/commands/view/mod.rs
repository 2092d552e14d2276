//! `kinetree view`: a local web page (served by the binary, its own HTML,
//! CSS and JavaScript) showing a model with joint sliders, a target dragged
//! and solved live by IK, a clip's playback and the workspace.
//!
//! The server listens on 127.0.0.1 only. Each connection has a thread and
//! is kept alive between requests; each tab has its own scene, locked while
//! an answer is computed and released before it is written. What may reach
//! the API, and how much of it, is in `guard` and `http`.

mod api;
mod beside;
mod connections;
mod guard;
mod http;
mod keys;
mod look;
mod scene;

use std::io::Write;
use std::net::{TcpListener, TcpStream};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Arg, ArgMatches, Command};

use crate::args::floating_arg;
use connections::{Connections, Ticket};
use guard::{Guard, Redactor};
use http::{error_response, read_request, response, write_all, ReadError, Request};
use scene::{valid_session_id, Catalog, Scene, Sessions};

const INDEX: &str = include_str!("page/index.html");
const SCRIPT: &str = include_str!("page/app.js");
const RENDERER: &str = include_str!("page/gl.js");
const STYLE: &str = include_str!("page/style.css");

/// The header a tab names itself by; calls without one share one scene.
const SESSION_HEADER: &str = "x-kinetree-session";
/// The longest message an error answer carries.
const MAX_ERROR_MESSAGE: usize = 400;
/// The first and the longest pause after `accept()` fails (out of file
/// descriptors, say), so that the loop waits instead of spinning.
const ACCEPT_BACKOFF: (Duration, Duration) = (Duration::from_millis(5), Duration::from_millis(500));
/// How often a failing `accept()` is reported.
const ACCEPT_REPORT_EVERY: Duration = Duration::from_secs(10);

/// Everything a connection thread needs.
struct Server {
    catalog: Catalog,
    sessions: Sessions,
    guard: Guard,
    redactor: Redactor,
    /// How long a request may take to arrive.
    deadline: Duration,
}

impl Server {
    /// One request's answer (the bytes to write) and whether to keep the
    /// connection; no lock is held once this returns.
    fn answer(&self, request: &Request) -> (Vec<u8>, bool) {
        let keep = request.keep_alive;
        if let Err((status, msg)) = self.guard.check_origin(request) {
            return (error_response(status, &msg, false), false);
        }
        let page = match (request.method.as_str(), request.path()) {
            ("GET", "/") | ("GET", "/index.html") => Some(("text/html; charset=utf-8", INDEX)),
            ("GET", "/app.js") => Some(("text/javascript; charset=utf-8", SCRIPT)),
            ("GET", "/gl.js") => Some(("text/javascript; charset=utf-8", RENDERER)),
            ("GET", "/style.css") => Some(("text/css; charset=utf-8", STYLE)),
            ("GET", "/favicon.ico") => Some(("image/x-icon", "")),
            _ => None,
        };
        if let Some((kind, text)) = page {
            let status = if text.is_empty() { 204 } else { 200 };
            return (response(status, kind, text.as_bytes(), keep), keep);
        }
        if !request.path().starts_with("/api/") {
            let msg = format!("no such page: {}", http::quote(request.path()));
            return (error_response(404, &msg, keep), keep);
        }
        if let Err((status, msg)) = self.guard.check_api(request) {
            return (error_response(status, &msg, keep), keep);
        }
        let id = request.header(SESSION_HEADER).unwrap_or("default");
        if !valid_session_id(id) {
            let msg = format!("{SESSION_HEADER} must be 1 to 64 letters, digits, - or _");
            return (error_response(400, &msg, keep), keep);
        }
        let scene = self.sessions.get(id, || self.fresh_scene());
        let reply = {
            // A request that panicked before cannot poison the tab for good.
            let mut scene = scene.lock().unwrap_or_else(|p| p.into_inner());
            api::route(
                &mut scene,
                &self.catalog,
                &request.method,
                &request.target,
                &request.body,
            )
        };
        match reply {
            Ok(api::Body::Json(v)) => (
                response(200, "application/json", v.to_string().as_bytes(), keep),
                keep,
            ),
            Ok(api::Body::Binary(b)) => (response(200, "application/octet-stream", &b, keep), keep),
            Err((status, msg)) => (error_response(status, &self.public(&msg), keep), keep),
        }
    }

    fn fresh_scene(&self) -> Scene {
        Scene::new(self.catalog.launch())
    }

    /// An error message fit to leave the machine: no directories, not too long.
    fn public(&self, msg: &str) -> String {
        let clean = self.redactor.clean(msg);
        match clean.char_indices().nth(MAX_ERROR_MESSAGE) {
            Some((i, _)) => format!("{}…", &clean[..i]),
            None => clean,
        }
    }

    /// Serves requests on one connection until it closes, idles out or breaks a rule.
    fn serve(&self, mut stream: TcpStream, ticket: &Ticket) {
        let _ = stream.set_nodelay(true);
        let mut pending = Vec::new();
        loop {
            ticket.set_idle(true);
            let request = match read_request(&mut stream, &mut pending, self.deadline) {
                Ok(r) => r,
                Err(ReadError::Closed) => return,
                Err(ReadError::Refused(status, msg)) => {
                    let _ = write_all(&mut stream, &error_response(status, &msg, false));
                    return;
                }
            };
            ticket.set_idle(false);
            let (bytes, keep) = self.answer(&request);
            if write_all(&mut stream, &bytes).is_err() || !keep {
                return;
            }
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
        .arg(Arg::new("beside").long("beside").value_name("SOURCE").help("a BVH or animated glTF played beside the model, turned to its up axis, scaled to its height and set to the side: the source of a retargeted --motion next to the result"))
        .arg(Arg::new("motion").long("motion").value_name("FILE.jsonl").help("play a motion of the model: timed JSON lines {\"t\", \"q\"}, as `simulate` writes them, with their contacts drawn"))
        .arg(Arg::new("request-timeout").long("request-timeout").value_name("SECONDS").value_parser(clap::value_parser!(f64)).help("how long a request may take to arrive, from its first byte; a slow client is cut off with 408 (default 10)"))
        .arg(Arg::new("no-token").long("no-token").action(clap::ArgAction::SetTrue).help("serve the API without the random token in the printed URL (any local program, and any page that guesses the port, can then use it)"))
}

pub fn run_view(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let spec = m
        .get_one::<String>("model")
        .map_or("builtin:humanoid", String::as_str);
    let up = m.get_one::<String>("up").map(String::as_str);
    let motion = m.get_one::<String>("motion").map(String::as_str);
    let beside = m.get_one::<String>("beside").map(String::as_str);
    let catalog = Catalog::new(spec, m.get_flag("floating-base"), up, motion, beside)?;
    let port = *m.get_one::<u16>("port").unwrap_or(&8080);
    let listener = TcpListener::bind(("127.0.0.1", port))
        .with_context(|| format!("cannot listen on 127.0.0.1:{port}"))?;
    let addr = listener.local_addr()?;
    let token = (!m.get_flag("no-token")).then(guard::new_token);
    let deadline = match m.get_one::<f64>("request-timeout") {
        None => http::REQUEST_DEADLINE,
        Some(&s) => Duration::try_from_secs_f64(s)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| {
                anyhow::anyhow!("--request-timeout: expected a positive number of seconds, got {s}")
            })?,
    };
    let url = match &token {
        Some(t) => format!("http://{addr}/?token={t}"),
        None => format!("http://{addr}/"),
    };
    println!(
        "kinetree view: {} at {url} (Ctrl-C to stop)",
        catalog.label()
    );
    std::io::stdout().flush()?;
    let server = Arc::new(Server {
        redactor: Redactor::new(spec),
        catalog,
        sessions: Sessions::new(),
        guard: Guard::new(addr.port(), token),
        deadline,
    });
    accept_loop(&listener, &server)
}

fn accept_loop(listener: &TcpListener, server: &Arc<Server>) -> anyhow::Result<ExitCode> {
    let connections = Connections::new();
    let mut backoff = ACCEPT_BACKOFF.0;
    let mut last_report: Option<Instant> = None;
    let mut failures = 0u64;
    loop {
        let stream = match listener.accept() {
            Ok((s, _)) => {
                backoff = ACCEPT_BACKOFF.0;
                s
            }
            Err(e) => {
                failures += 1;
                // Out of files: an idle keep-alive connection gives its up.
                connections.close_idle();
                if last_report.is_none_or(|t| t.elapsed() >= ACCEPT_REPORT_EVERY) {
                    eprintln!(
                        "warning: accepting a connection failed ({failures} time(s) so far): {e}; waiting {} ms",
                        backoff.as_millis()
                    );
                    last_report = Some(Instant::now());
                }
                std::thread::sleep(backoff);
                backoff = (backoff * 2).min(ACCEPT_BACKOFF.1);
                continue;
            }
        };
        let Some(ticket) = connections.admit(&stream) else {
            turn_away(stream, connections.len());
            continue;
        };
        let server = Arc::clone(server);
        let spawned = std::thread::Builder::new()
            .name("kinetree-view".into())
            .spawn(move || {
                server.serve(stream, &ticket);
                drop(ticket);
            });
        if let Err(e) = spawned {
            eprintln!("warning: no thread for a connection: {e}");
        }
    }
}

/// A 503 to a connection beyond the cap, written without waiting on it.
fn turn_away(mut stream: TcpStream, open: usize) {
    let msg = format!("the server is busy ({open} connections); try again");
    let _ = stream.set_nonblocking(true);
    let _ = stream.write_all(&error_response(503, &msg, false));
}
