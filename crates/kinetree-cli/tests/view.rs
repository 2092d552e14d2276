//! `kinetree view`: the HTTP server answers bad requests and keeps serving,
//! and enforces every rule of its guard (hosts, origins, token, media type,
//! sizes, deadlines, connection cap), each checked on raw sockets.

#![allow(clippy::unwrap_used)]

mod common;

use std::io::{BufRead, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// A running `kinetree view` and what its printed URL says.
struct View {
    child: Child,
    port: u16,
    token: Option<String>,
}

impl Drop for View {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `kinetree view ARGS --port 0` (under `sh -c PREFIX` when given,
/// to set a limit first); stderr goes to `stderr` when given.
fn start_with(args: &[&str], prefix: Option<&str>, stderr: Option<std::fs::File>) -> View {
    let mut command = match prefix {
        Some(p) => {
            let mut c = Command::new("sh");
            let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
            c.arg("-c").arg(format!(
                "{p} && exec '{}' view {} --port 0",
                env!("CARGO_BIN_EXE_kinetree"),
                quoted.join(" ")
            ));
            c
        }
        None => {
            let mut c = Command::new(env!("CARGO_BIN_EXE_kinetree"));
            c.arg("view").args(args).args(["--port", "0"]);
            c
        }
    };
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(stderr.map_or_else(Stdio::null, Stdio::from))
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://127.0.0.1:"))
        .unwrap_or_else(|| panic!("no address in {line:?}"))
        .to_string();
    let rest = url.trim_start_matches("http://127.0.0.1:");
    let port = rest.split('/').next().unwrap().parse().unwrap();
    let token = rest.split_once("?token=").map(|(_, t)| t.to_string());
    View { child, port, token }
}

fn start(args: &[&str]) -> View {
    start_with(args, None, None)
}

/// An answer: status, head and body (as text, and as the bytes sent).
struct Answer {
    status: u16,
    head: String,
    body: String,
    bytes: Vec<u8>,
}

impl Answer {
    fn json(&self) -> Value {
        serde_json::from_str(&self.body).unwrap_or_else(|e| panic!("{e}: {}", self.body))
    }
    fn error(&self) -> String {
        self.json()["error"].as_str().unwrap().to_string()
    }
}

fn parse(raw: &[u8]) -> Answer {
    let bytes = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .map_or_else(Vec::new, |i| raw[i + 4..].to_vec());
    let out = String::from_utf8_lossy(raw);
    let (head, body) = out.split_once("\r\n\r\n").unwrap_or((&out, ""));
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    Answer {
        status,
        head: head.to_string(),
        body: body.to_string(),
        bytes,
    }
}

/// One raw exchange on a fresh connection: one answer, read by its
/// `Content-Length` (the connection may stay open) or to its close.
fn raw(port: u16, request: &[u8]) -> Answer {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    // The server may answer and close before it has read everything.
    let _ = s.write_all(request);
    let mut out = Vec::new();
    let mut chunk = [0u8; 4096];
    loop {
        if let Some(end) = out.windows(4).position(|w| w == b"\r\n\r\n") {
            let head = String::from_utf8_lossy(&out[..end]).to_string();
            let length = head
                .lines()
                .find_map(|l| l.strip_prefix("Content-Length: "))
                .and_then(|n| n.trim().parse::<usize>().ok());
            if length.is_some_and(|n| out.len() >= end + 4 + n) {
                break;
            }
        }
        match s.read(&mut chunk) {
            Ok(0) | Err(_) => break,
            Ok(n) => out.extend_from_slice(&chunk[..n]),
        }
    }
    parse(&out)
}

impl View {
    fn host(&self) -> String {
        format!("127.0.0.1:{}", self.port)
    }

    fn auth(&self) -> String {
        self.token
            .as_ref()
            .map_or(String::new(), |t| format!("X-Kinetree-Token: {t}\r\n"))
    }

    fn get(&self, path: &str) -> Answer {
        let r = format!(
            "GET {path} HTTP/1.1\r\nHost: {}\r\n{}Connection: close\r\n\r\n",
            self.host(),
            self.auth()
        );
        raw(self.port, r.as_bytes())
    }

    fn post_as(&self, session: &str, path: &str, body: &str) -> Answer {
        raw(
            self.port,
            self.post_request(session, path, body, false).as_bytes(),
        )
    }

    fn post(&self, path: &str, body: &str) -> Answer {
        self.post_as("t1", path, body)
    }

    fn post_request(&self, session: &str, path: &str, body: &str, keep: bool) -> String {
        format!(
            "POST {path} HTTP/1.1\r\nHost: {}\r\n{}X-Kinetree-Session: {session}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: {}\r\n\r\n{body}",
            self.host(),
            self.auth(),
            body.len(),
            if keep { "keep-alive" } else { "close" },
        )
    }
}

/// Reads one answer with a `Content-Length` from a kept-alive connection.
fn read_answer(s: &mut TcpStream) -> Answer {
    let mut buf = Vec::new();
    let mut byte = [0u8; 1];
    while !buf.ends_with(b"\r\n\r\n") {
        assert_eq!(s.read(&mut byte).unwrap(), 1, "the server closed");
        buf.push(byte[0]);
    }
    let head = String::from_utf8_lossy(&buf).to_string();
    let length: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("Content-Length: "))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let mut body = vec![0; length];
    s.read_exact(&mut body).unwrap();
    buf.extend_from_slice(&body);
    parse(&buf)
}

#[test]
fn the_view_server_answers_bad_requests_and_keeps_serving() {
    let v = start(&["builtin:planar2"]);
    let page = v.get("/");
    assert_eq!(page.status, 200);
    assert!(page.body.contains("<canvas"), "{}", page.body);
    let model = v.get("/api/model");
    assert_eq!(model.status, 200, "{}", model.body);
    assert_eq!(model.json()["nq"], 2);
    // Malformed and unknown requests: 4xx with a message, then service goes on.
    for (answer, code, needle) in [
        (v.post("/api/fk", "{not json"), 400, "invalid JSON"),
        (v.post("/api/fk", r#"{"q": [0]}"#), 400, "needs 2"),
        (
            v.post(
                "/api/ik",
                r#"{"q": [0, 0], "frame": "tip", "target": [1, "NaN", 0]}"#,
            ),
            400,
            "target[1]: invalid type",
        ),
        (
            v.post(
                "/api/ik",
                r#"{"q": [0, 0], "frame": "tip", "target": [1, 0, 0], "solvr": "lm"}"#,
            ),
            400,
            "unknown field `solvr`, expected one of `q`, `frame`, `target`, `solver`, `hold_base`; did you mean `solver`?",
        ),
        (v.post("/api/load", r#"{"modle": "builtin:arm6"}"#), 400, "did you mean `model`?"),
        (
            v.post("/api/ik", r#"{"q": [0, 0], "frame": "nose", "target": [1, 0, 0]}"#),
            404,
            "nose",
        ),
        (v.post("/api/load", r#"{"model": "builtin:nope"}"#), 404, "unknown model"),
        (v.get("/api/clip?t=0"), 404, "no clip"),
        (
            raw(
                v.port,
                format!("DELETE /api/model HTTP/1.1\r\nHost: {}\r\n{}\r\n", v.host(), v.auth())
                    .as_bytes(),
            ),
            405,
            "not allowed",
        ),
        (v.get("/secret"), 404, "no such page"),
        (raw(v.port, b"garbage\r\n\r\n"), 400, "malformed"),
    ] {
        assert_eq!(answer.status, code, "{}", answer.body);
        assert!(answer.error().contains(needle), "{}", answer.body);
    }
    // Still serving: FK and IK answer.
    let fk = v.post("/api/fk", r#"{"q": [0, 0]}"#);
    assert_eq!(fk.status, 200, "{}", fk.body);
    let fk = fk.json();
    let tip = fk["points"].as_array().unwrap().last().unwrap().clone();
    assert!((tip[0].as_f64().unwrap() - 2.0).abs() < 1e-12, "{fk}");
    let ik = v.post(
        "/api/ik",
        r#"{"q": [0.1, 0.2], "frame": "tip", "target": [1, 1, 0], "solver": "dls"}"#,
    );
    assert_eq!(ik.status, 200, "{}", ik.body);
    let ik = ik.json();
    assert_eq!(ik["converged"], true, "{ik}");
    assert!(ik["position_error"].as_f64().unwrap() < 1e-5);
}

#[test]
fn only_loopback_hosts_and_our_origin_are_served() {
    let v = start(&["builtin:planar2"]);
    let p = v.port;
    for host in [
        format!("evil.example:{p}"),
        format!("127.0.0.1:{}", p.wrapping_add(1)),
        "127.0.0.1".to_string(),
        format!("127.0.0.1.nip.io:{p}"),
    ] {
        // A DNS-rebinding page reaches us under its own name.
        let a = raw(
            p,
            format!(
                "GET /api/model HTTP/1.1\r\nHost: {host}\r\n{}\r\n",
                v.auth()
            )
            .as_bytes(),
        );
        assert_eq!(a.status, 421, "{host}: {}", a.body);
        assert!(!a.body.contains("\"nq\""));
    }
    let no_host = raw(p, b"GET / HTTP/1.1\r\n\r\n");
    assert_eq!(no_host.status, 421);
    for host in [
        format!("localhost:{p}"),
        format!("LOCALHOST:{p}"),
        format!("[::1]:{p}"),
    ] {
        let a = raw(
            p,
            format!(
                "GET /api/model HTTP/1.1\r\nHost: {host}\r\n{}Connection: close\r\n\r\n",
                v.auth()
            )
            .as_bytes(),
        );
        assert_eq!(a.status, 200, "{host}");
    }
    // A cross-site POST, even with the token, is refused by its Origin.
    let body = r#"{"model": "builtin:arm6"}"#;
    let a = raw(
        p,
        format!(
            "POST /api/load HTTP/1.1\r\nHost: {}\r\nOrigin: http://evil.example\r\n{}Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
            v.host(), v.auth(), body.len()
        )
        .as_bytes(),
    );
    assert_eq!(a.status, 403, "{}", a.body);
    let same = raw(
        p,
        format!(
            "POST /api/load HTTP/1.1\r\nHost: {h}\r\nOrigin: http://{h}\r\n{}Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            v.auth(), body.len(), h = v.host()
        )
        .as_bytes(),
    );
    assert_eq!(same.status, 200, "{}", same.body);
}

#[test]
fn the_api_needs_the_token_and_json_bodies() {
    let v = start(&["builtin:planar2"]);
    let token = v.token.clone().expect("the printed URL carries a token");
    assert_eq!(token.len(), 32);
    let host = v.host();
    // The page itself loads without it; the API does not answer without it.
    let page = raw(
        v.port,
        format!("GET / HTTP/1.1\r\nHost: {host}\r\n\r\n").as_bytes(),
    );
    assert_eq!(page.status, 200);
    assert!(
        !page.body.contains(&token),
        "the page must not embed the token"
    );
    for auth in [String::new(), "X-Kinetree-Token: 0123\r\n".to_string()] {
        let a = raw(
            v.port,
            format!("GET /api/model HTTP/1.1\r\nHost: {host}\r\n{auth}\r\n").as_bytes(),
        );
        assert_eq!(a.status, 403, "{}", a.body);
        assert!(a.error().contains("token"));
    }
    let by_query = raw(
        v.port,
        format!("GET /api/model?token={token} HTTP/1.1\r\nHost: {host}\r\n\r\n").as_bytes(),
    );
    assert_eq!(by_query.status, 200);
    // A text/plain POST (what a cross-site fetch may send without a preflight): 415.
    let body = r#"{"model": "builtin:arm6"}"#;
    for kind in ["text/plain", "application/x-www-form-urlencoded", ""] {
        let a = raw(
            v.port,
            format!(
                "POST /api/load HTTP/1.1\r\nHost: {host}\r\n{}Content-Type: {kind}\r\nContent-Length: {}\r\n\r\n{body}",
                v.auth(), body.len()
            )
            .as_bytes(),
        );
        assert_eq!(a.status, 415, "{kind}: {}", a.body);
    }
    assert_eq!(
        v.get("/api/model").json()["nq"],
        2,
        "the model was not switched"
    );
    // --no-token: no token in the URL and none asked.
    let open = start(&["builtin:planar2", "--no-token"]);
    assert!(open.token.is_none());
    assert_eq!(open.get("/api/model").status, 200);
}

#[test]
fn oversized_requests_get_their_status_without_an_echo() {
    let v = start(&["builtin:planar2"]);
    let host = v.host();
    let long_path = format!("/{}", "a".repeat(9 * 1024));
    let a = raw(
        v.port,
        format!("GET {long_path} HTTP/1.1\r\nHost: {host}\r\n\r\n").as_bytes(),
    );
    assert_eq!(a.status, 414);
    assert!(a.body.len() < 300, "{}", a.body.len());
    // A 200 MB request line is refused at 8 KiB, not read whole.
    let mut s = TcpStream::connect(("127.0.0.1", v.port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let chunk = vec![b'a'; 1 << 20];
    let _ = s.write_all(b"GET /");
    let mut sent = 0;
    for _ in 0..200 {
        if s.write_all(&chunk).is_err() {
            break;
        }
        sent += 1;
    }
    assert!(sent < 200, "the server read all 200 MB");
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    // The 414 may be lost when the server closes a socket with unread input (a reset).
    if !out.is_empty() {
        assert_eq!(parse(&out).status, 414);
    }
    let many = format!("X-Filler: {}\r\n", "b".repeat(1000)).repeat(70);
    let a = raw(
        v.port,
        format!("GET / HTTP/1.1\r\nHost: {host}\r\n{many}\r\n").as_bytes(),
    );
    assert_eq!(a.status, 431);
    let a = raw(
        v.port,
        format!(
            "POST /api/fk HTTP/1.1\r\nHost: {host}\r\n{}Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
            v.auth(),
            17 << 20
        )
        .as_bytes(),
    );
    assert_eq!(a.status, 413);
    let a = raw(
        v.port,
        format!(
            "POST /api/fk HTTP/1.1\r\nHost: {host}\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n"
        )
        .as_bytes(),
    );
    assert_eq!(a.status, 411);
    // Unknown names are quoted short.
    let name = "x".repeat(5000);
    let a = v.post("/api/load", &format!(r#"{{"model": "{name}"}}"#));
    assert_eq!(a.status, 404);
    assert!(a.body.len() < 1000, "{}", a.body.len());
    // And the server still serves.
    assert_eq!(v.get("/api/model").status, 200);
}

#[test]
fn a_slow_request_is_cut_off_at_its_deadline() {
    let v = start(&["builtin:planar2", "--request-timeout", "0.5"]);
    let mut s = TcpStream::connect(("127.0.0.1", v.port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    // A byte every 100 ms: each read comes in time, the whole never does.
    let mut cut = false;
    for b in
        b"GET /api/model HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
    {
        if s.write_all(&[*b]).is_err() {
            cut = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    assert!(
        cut || parse(&out).status == 408,
        "{}",
        String::from_utf8_lossy(&out)
    );
    assert_eq!(v.get("/api/model").status, 200);
}

#[test]
fn answers_carry_security_headers_and_no_absolute_paths() {
    let dir = std::fs::canonicalize(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/urdf"
    ))
    .unwrap();
    let file = dir.join("branching_arm.urdf");
    let v = start(&[file.to_str().unwrap()]);
    for a in [
        v.get("/"),
        v.get("/app.js"),
        v.get("/api/model"),
        v.get("/nope"),
    ] {
        assert!(
            a.head.contains("X-Content-Type-Options: nosniff"),
            "{}",
            a.head
        );
        assert!(
            a.head
                .contains("Content-Security-Policy: default-src 'self'"),
            "{}",
            a.head
        );
        assert!(a.head.contains("frame-ancestors 'none'"), "{}", a.head);
        assert!(!a.body.contains(dir.to_str().unwrap()), "{}", a.body);
    }
    let model = v.get("/api/model").json();
    assert_eq!(model["label"], "branching_arm.urdf");
    assert_eq!(model["models"][0], "branching_arm.urdf");
}

#[test]
fn each_tab_has_its_own_scene_and_the_launch_options_stay() {
    let v = start(&["builtin:planar2", "--floating-base"]);
    let nq = |session: &str| {
        let a = raw(
            v.port,
            format!(
                "GET /api/model HTTP/1.1\r\nHost: {}\r\n{}X-Kinetree-Session: {session}\r\nConnection: close\r\n\r\n",
                v.host(),
                v.auth()
            )
            .as_bytes(),
        );
        a.json()["nq"].as_u64().unwrap()
    };
    assert_eq!(nq("a"), 9, "planar2 on a floating base: 7 + 2");
    let load = v.post_as("a", "/api/load", r#"{"model": "builtin:arm6"}"#);
    assert_eq!(load.status, 200, "{}", load.body);
    assert_eq!(nq("a"), 6);
    assert_eq!(nq("b"), 9, "another tab still shows the launch model");
    let back = v.post_as("a", "/api/load", r#"{"model": "builtin:planar2"}"#);
    assert_eq!(back.json()["nq"], 9, "switching back keeps --floating-base");
    let bad = raw(
        v.port,
        format!(
            "GET /api/model HTTP/1.1\r\nHost: {}\r\n{}X-Kinetree-Session: ../x\r\n\r\n",
            v.host(),
            v.auth()
        )
        .as_bytes(),
    );
    assert_eq!(bad.status, 400);
}

#[test]
fn a_client_that_never_reads_holds_up_no_one() {
    let v = start(&["builtin:humanoid"]);
    // Tab one asks for workspace clouds (about 100 kB each) and reads nothing.
    let mut stuck = TcpStream::connect(("127.0.0.1", v.port)).unwrap();
    let ask = format!(
        "GET /api/workspace?frame=right_hand HTTP/1.1\r\nHost: {}\r\n{}X-Kinetree-Session: same\r\n\r\n",
        v.host(),
        v.auth()
    );
    stuck
        .set_write_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    for _ in 0..40 {
        if stuck.write_all(ask.as_bytes()).is_err() {
            break;
        }
    }
    // The same session on another connection drags IK without delay, on one kept-alive socket.
    let mut s = TcpStream::connect(("127.0.0.1", v.port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let q = v.get("/api/model").json()["q"].clone();
    let mut slowest = Duration::ZERO;
    for k in 0..100 {
        let x = 0.2 + 0.001 * k as f64;
        let body = format!(r#"{{"q": {q}, "frame": "right_hand", "target": [{x}, -0.3, 1.0]}}"#);
        let t = Instant::now();
        s.write_all(v.post_request("same", "/api/ik", &body, true).as_bytes())
            .unwrap();
        let a = read_answer(&mut s);
        slowest = slowest.max(t.elapsed());
        assert_eq!(a.status, 200, "{}", a.body);
        assert!(a.head.contains("Connection: keep-alive"));
    }
    // Far below the 5 s the stuck writer may block for.
    assert!(slowest < Duration::from_secs(2), "{slowest:?}");
    drop(stuck);
}

#[test]
fn six_hundred_idle_connections_at_a_1024_file_limit() {
    let log = common::scratch("view-idle").join("stderr.log");
    let v = start_with(
        &["builtin:planar2"],
        Some("ulimit -n 1024"),
        Some(std::fs::File::create(&log).unwrap()),
    );
    let idle: Vec<TcpStream> = (0..600)
        .map(|_| TcpStream::connect(("127.0.0.1", v.port)).unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    // A tab still gets its answers: idle connections make room.
    for _ in 0..5 {
        let a = v.get("/api/model");
        assert_eq!(a.status, 200, "{}", a.body);
    }
    drop(idle);
    // At a limit too low for the cap, accept() fails: the server backs off
    // (a few lines, not a flood) and serves again once files are free.
    let log2 = common::scratch("view-emfile").join("stderr.log");
    let tight = start_with(
        &["builtin:planar2"],
        Some("ulimit -n 40"),
        Some(std::fs::File::create(&log2).unwrap()),
    );
    let idle: Vec<TcpStream> = (0..100)
        .map(|_| TcpStream::connect(("127.0.0.1", tight.port)).unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(500));
    let a = tight.get("/api/model");
    assert_eq!(a.status, 200, "{}", a.body);
    drop(idle);
    let lines = std::fs::read_to_string(&log2).unwrap().lines().count();
    assert!(lines < 20, "{lines} log lines");
    assert!(std::fs::read_to_string(&log).unwrap().lines().count() < 20);
}

#[test]
fn shapes_and_meshes_are_served_for_the_3d_layer() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/urdf/visual_arm.urdf"
    );
    let v = start(&[file]);
    let shapes = v.get("/api/shapes?layer=visual").json();
    let visuals = shapes["visuals"].as_array().unwrap();
    assert_eq!(visuals.len(), 8, "{shapes}");
    let geometries = shapes["geometries"].as_array().unwrap();
    for (k, g) in geometries.iter().enumerate() {
        let (nv, nt) = (
            g["vertices"].as_u64().unwrap(),
            g["triangles"].as_u64().unwrap(),
        );
        let r = format!(
            "GET /api/geometry?layer=visual&id={k} HTTP/1.1\r\nHost: {}\r\n{}\r\n",
            v.host(),
            v.auth()
        );
        let mut s = TcpStream::connect(("127.0.0.1", v.port)).unwrap();
        s.write_all(r.as_bytes()).unwrap();
        let a = read_answer(&mut s);
        assert_eq!(a.status, 200);
        assert!(a.head.contains("application/octet-stream"));
        let length: u64 = a
            .head
            .lines()
            .find_map(|l| l.strip_prefix("Content-Length: "))
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(length, 8 + 12 * nv + 12 * nt, "geometry {k}");
    }
    let n = geometries.len();
    assert_eq!(v.get(&format!("/api/geometry?id={n}")).status, 404);
    // With a budget (software graphics): the mesh simplified to at most that
    // many triangles, its indices inside its vertices; bad budgets refused.
    let triangles = |k: usize| geometries[k]["triangles"].as_u64().unwrap();
    let biggest = (0..n).max_by_key(|&k| triangles(k)).unwrap();
    let budget = triangles(biggest) / 3;
    assert!(budget >= 20, "{}", triangles(biggest));
    let a = v.get(&format!("/api/geometry?id={biggest}&triangles={budget}"));
    assert_eq!(a.status, 200);
    let word = |i: usize| u32::from_le_bytes(a.bytes[4 * i..4 * i + 4].try_into().unwrap());
    let (nv, nt) = (word(0) as usize, word(1) as usize);
    assert!(
        nt as u64 <= budget && nt > 0,
        "{nt} triangles for a budget of {budget}"
    );
    assert_eq!(a.bytes.len(), 8 + 12 * nv + 12 * nt);
    assert!((0..3 * nt).all(|i| (word(2 + 3 * nv + i) as usize) < nv));
    for bad in ["0", "-3", "many", "1e3"] {
        let a = v.get(&format!("/api/geometry?id={biggest}&triangles={bad}"));
        assert_eq!(a.status, 400, "{bad}");
        assert!(a.body.contains("?triangles="), "{}", a.body);
    }
    assert_eq!(v.get("/api/shapes?layer=nope").status, 400);
    assert_eq!(
        v.get("/api/shapes?layer=collision").json()["visuals"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    // Each pose carries every joint's world pose, for placing the shapes.
    let fk = v.post("/api/fk", r#"{"q": [0.5, 0]}"#).json();
    let poses = fk["joint_poses"].as_array().unwrap();
    assert_eq!(poses.len(), 3);
    // The elbow sits 0.5 m up the upper arm, turned 0.5 rad about y.
    let elbow: Vec<f64> = poses[2]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!((elbow[3] - 0.5 * 0.5f64.sin()).abs() < 1e-12, "{elbow:?}");
    assert!(
        (elbow[11] - (0.1 + 0.5 * 0.5f64.cos())).abs() < 1e-12,
        "{elbow:?}"
    );
    // A skeleton without shapes: shaded bones, one geometry each.
    let bones = start(&["builtin:humanoid"]);
    let shapes = bones.get("/api/shapes").json();
    assert!(shapes["visuals"].as_array().unwrap().len() > 20);
    assert_eq!(bones.get("/api/skin?id=0").status, 404);
}

#[test]
fn a_skinned_gltf_sends_its_mesh_and_the_matrices_of_kinetree_skin() {
    let Some(corpus) = common::corpus() else {
        return;
    };
    let fox = corpus.join("gltf/Fox.gltf");
    let v = start(&[fox.to_str().unwrap()]);
    let model = v.get("/api/model").json();
    assert_eq!(model["skinned"], true);
    let skins = v.get("/api/shapes").json()["skins"].clone();
    let joints = skins[0]["joints"].as_u64().unwrap();
    let nv = skins[0]["vertices"].as_u64().unwrap();
    let nt = skins[0]["triangles"].as_u64().unwrap();
    let mut s = TcpStream::connect(("127.0.0.1", v.port)).unwrap();
    s.write_all(
        format!(
            "GET /api/skin?id=0 HTTP/1.1\r\nHost: {}\r\n{}\r\n",
            v.host(),
            v.auth()
        )
        .as_bytes(),
    )
    .unwrap();
    let a = read_answer(&mut s);
    let b = &a.bytes;
    // The Fox has texture coordinates: 2 floats a vertex after the weights.
    assert_eq!(skins[0]["textured"], true);
    assert_eq!(
        b.len() as u64,
        12 + 12 * nv + 16 * nv + 16 * nv + 8 * nv + 12 * nt
    );
    let float = |i: usize| f64::from(f32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]));
    let nv = nv as usize;
    let position = [float(12), float(16), float(20)];
    let joint = |k: usize| float(12 + 12 * nv + 4 * k) as usize;
    let weight = |k: usize| float(12 + 28 * nv + 4 * k);
    // Its texture is the PNG the file names.
    let mut s = TcpStream::connect(("127.0.0.1", v.port)).unwrap();
    s.write_all(
        format!(
            "GET /api/texture?id=0 HTTP/1.1\r\nHost: {}\r\n{}\r\n",
            v.host(),
            v.auth()
        )
        .as_bytes(),
    )
    .unwrap();
    let png = read_answer(&mut s);
    assert_eq!(&png.bytes[..4], b"\x89PNG");
    assert_eq!(
        png.bytes,
        std::fs::read(corpus.join("gltf/Texture.png")).unwrap()
    );
    // The clip's joint matrices skin vertex 0 where `kinetree skin` puts it.
    let clip = v.get("/api/clip?t=1").json();
    let matrices: Vec<f64> = clip["skin"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(matrices.len() as u64, 16 * joints);
    let o = common::kinetree(
        &[
            "skin",
            fox.to_str().unwrap(),
            "--times",
            "1",
            "--vertices",
            "0",
        ],
        None,
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let skinned: Value = serde_json::from_str(&common::stdout(&o)).unwrap();
    let want: Vec<f64> = skinned["frames"][0]["positions"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(want.len(), 3, "{skinned}");
    // Linear blend of vertex 0 with the served matrices (f32 positions).
    let mut got = [0.0; 3];
    for k in 0..4 {
        let m = &matrices[16 * joint(k)..16 * joint(k) + 16];
        for r in 0..3 {
            let row = m[4 * r] * position[0]
                + m[4 * r + 1] * position[1]
                + m[4 * r + 2] * position[2]
                + m[4 * r + 3];
            got[r] += weight(k) * row;
        }
    }
    for r in 0..3 {
        assert!((got[r] - want[r]).abs() < 1e-3, "{got:?} vs {want:?}");
    }
}

#[test]
fn keys_play_as_a_spline_and_export_as_files() {
    let v = start(&["builtin:planar2"]);
    let keys = r#"[{"t": 0, "q": [0, 0]}, {"t": 1, "q": [1, -1]}, {"t": 2, "q": [0, 0.5]}]"#;
    // Through the keys at the keys' times, between them in between.
    for (t, want) in [(1.0, [1.0, -1.0]), (2.0, [0.0, 0.5]), (5.0, [0.0, 0.5])] {
        let a = v.post("/api/spline", &format!(r#"{{"keys": {keys}, "t": {t}}}"#));
        assert_eq!(a.status, 200, "{}", a.body);
        let q: Vec<f64> = a.json()["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(
            (q[0] - want[0]).abs() < 1e-12 && (q[1] - want[1]).abs() < 1e-12,
            "{t}: {q:?}"
        );
    }
    let mid = v
        .post("/api/spline", &format!(r#"{{"keys": {keys}, "t": 0.5}}"#))
        .json();
    let q0 = mid["q"][0].as_f64().unwrap();
    assert!(q0 > 0.3 && q0 < 1.0, "{mid}");
    for (body, needle) in [
        (r#"{"keys": [], "t": 0}"#.to_string(), "set a key first"),
        (
            r#"{"keys": [{"t": 1, "q": [0, 0]}, {"t": 1, "q": [1, 1]}], "t": 0}"#.to_string(),
            "two keys at 1 s",
        ),
        (
            r#"{"keys": [{"t": 0, "q": [0]}], "t": 0}"#.to_string(),
            "must hold 2 finite numbers",
        ),
        (
            r#"{"keys": [{"t": -1, "q": [0, 0]}], "t": 0}"#.to_string(),
            "finite time",
        ),
        (
            format!(r#"{{"keys": {keys}, "t": 0, "extra": 1}}"#),
            "unknown field `extra`",
        ),
    ] {
        let a = v.post("/api/spline", &body);
        assert_eq!(a.status, 400, "{body}: {}", a.body);
        assert!(a.error().contains(needle), "{needle}: {}", a.body);
    }
    let bvh = v.post(
        "/api/export",
        &format!(r#"{{"keys": {keys}, "format": "bvh", "fps": 10}}"#),
    );
    assert_eq!(bvh.status, 200, "{}", bvh.body);
    assert!(
        bvh.body.starts_with("HIERARCHY"),
        "{}",
        &bvh.body[..40.min(bvh.body.len())]
    );
    assert!(bvh.body.contains("Frames: 21"), "2 s at 10 fps, both ends");
    let glb = v.post(
        "/api/export",
        &format!(r#"{{"keys": {keys}, "format": "glb"}}"#),
    );
    assert_eq!(glb.status, 200);
    assert_eq!(&glb.bytes[..4], b"glTF");
    let bad = v.post(
        "/api/export",
        &format!(r#"{{"keys": {keys}, "format": "fbx"}}"#),
    );
    assert_eq!(bad.status, 400);
    assert!(bad.error().contains("bvh or glb"));
    let bad = v.post(
        "/api/export",
        &format!(r#"{{"keys": {keys}, "format": "bvh", "fps": 0}}"#),
    );
    assert_eq!(bad.status, 400);
}

#[test]
fn a_simulated_motion_plays_with_its_contacts() {
    let dir = common::scratch("view-motion");
    let motion = dir.join("drop.jsonl");
    let o = common::kinetree(
        &[
            "simulate",
            "builtin:humanoid",
            "--floating-base",
            "--ground",
            "--drop",
            "1.0",
            "--duration",
            "0.4",
            "--dt",
            "0.002",
        ],
        None,
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    std::fs::write(&motion, &o.stdout).unwrap();
    let lines: Vec<Value> = common::stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let touching = lines
        .iter()
        .find(|l| l["contacts"].as_array().is_some_and(|c| !c.is_empty()))
        .unwrap();
    let t = touching["t"].as_f64().unwrap();
    let v = start(&[
        "builtin:humanoid",
        "--floating-base",
        "--motion",
        motion.to_str().unwrap(),
    ]);
    let model = v.get("/api/model").json();
    assert_eq!(
        model["clip"]["end"].as_f64().unwrap(),
        lines.last().unwrap()["t"].as_f64().unwrap()
    );
    let at = v.get(&format!("/api/clip?t={t}")).json();
    assert_eq!(
        at["contacts"], touching["contacts"],
        "the line's own contacts"
    );
    // The pose is the line's: the root where the file puts it.
    let root = &touching["q"]["root_joint"];
    for k in 0..3 {
        let got = at["q"][k].as_f64().unwrap();
        assert!(
            (got - root[k].as_f64().unwrap()).abs() < 1e-12,
            "{k}: {got}"
        );
    }
    // A motion that is not one: the command says which line.
    let bad = dir.join("bad.jsonl");
    std::fs::write(&bad, "{\"t\": 0, \"q\": {}}\n{\"t\": \"x\"}\n").unwrap();
    let o = common::kinetree(
        &[
            "view",
            "builtin:humanoid",
            "--motion",
            bad.to_str().unwrap(),
            "--port",
            "0",
        ],
        None,
    );
    assert!(!o.status.success());
    assert!(
        common::stderr(&o).contains("line 2"),
        "{}",
        common::stderr(&o)
    );
}

/// `--beside`: the source of a retargeted motion plays next to the result,
/// in the model's up axis, at its height, on its ground and to its side.
#[test]
fn a_source_motion_plays_beside_its_retargeted_result() {
    let dir = common::scratch("view-beside");
    let walk = format!(
        "{}/bvh/walk.bvh",
        kinetree_testkit::repository_data().display()
    );
    let motion = dir.join("h.jsonl");
    let o = common::kinetree(
        &[
            "retarget",
            &walk,
            "--to",
            "builtin:humanoid",
            "--out",
            motion.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let v = start(&[
        "builtin:humanoid",
        "--motion",
        motion.to_str().unwrap(),
        "--beside",
        &walk,
    ]);
    let model = v.get("/api/model").json();
    assert_eq!(model["beside"], "walk.bvh", "the name, not the path");
    let at = |t: f64| v.get(&format!("/api/clip?t={t}")).json();
    let (a, b) = (at(0.0), at(1.0));
    let pts = |v: &Value| -> Vec<[f64; 3]> {
        v.as_array()
            .unwrap()
            .iter()
            .skip(1)
            .map(|p| [0, 1, 2].map(|k| p[k].as_f64().unwrap()))
            .collect()
    };
    let (robot, beside) = (pts(&a["points"]), pts(&a["beside"]["points"]));
    let span = |p: &[[f64; 3]], k: usize| {
        let lo = p.iter().map(|x| x[k]).fold(f64::INFINITY, f64::min);
        let hi = p.iter().map(|x| x[k]).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    // z up: the walk (y up, cm) is turned and scaled to the humanoid.
    let ((rlo, rhi), (blo, bhi)) = (span(&robot, 2), span(&beside, 2));
    let height = rhi - rlo;
    assert!(height > 1.0, "{height}");
    assert!(
        (bhi - blo - height).abs() < 0.15 * height,
        "{blo}..{bhi} beside {rlo}..{rhi}"
    );
    assert!(
        blo > rlo - 0.1 * height && blo < rlo + 0.1 * height,
        "on the same ground"
    );
    // To the side, not inside the model.
    let root = |p: &[[f64; 3]]| p[0];
    let (r, s) = (root(&robot), root(&beside));
    let apart = ((r[0] - s[0]).powi(2) + (r[1] - s[1]).powi(2)).sqrt();
    assert!(
        apart > 0.5 * height && apart < 1.2 * height,
        "{apart} apart"
    );
    // It plays: a second later the walk has moved on.
    let later = pts(&b["beside"]["points"]);
    let moved = (0..3)
        .map(|k| (later[0][k] - s[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(moved > 0.1 * height, "moved {moved}");
    // A tree's bones: one fewer than its joints, each between two of its points.
    let bones = a["beside"]["bones"].as_array().unwrap();
    assert_eq!(bones.len(), beside.len() - 1);
    for bone in bones {
        for end in bone.as_array().unwrap() {
            assert!((end.as_u64().unwrap() as usize) <= beside.len(), "{bone}");
        }
    }
    drop(v);
    // Beside a model with no motion, or a file with none: refused.
    common::fails_with(
        &["view", "builtin:humanoid", "--beside", &walk, "--port", "0"],
        None,
        &["no motion to play it beside"],
    );
    let urdf = format!(
        "{}/urdf/branching_arm.urdf",
        kinetree_testkit::repository_data().display()
    );
    common::fails_with(
        &["view", &walk, "--beside", &urdf, "--port", "0"],
        None,
        &["no motion to play"],
    );
}
