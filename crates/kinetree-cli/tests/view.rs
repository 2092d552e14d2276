//! `kinetree view`: the HTTP server answers bad requests and keeps serving.

#![allow(clippy::unwrap_used)]

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::Value;

/// Starts `kinetree view` on a free port; returns the child and the port.
fn start_view(args: &[&str]) -> (std::process::Child, u16) {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_kinetree"))
        .arg("view")
        .args(args)
        .args(["--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port = line
        .split("127.0.0.1:")
        .nth(1)
        .and_then(|r| r.split('/').next())
        .and_then(|p| p.parse().ok())
        .unwrap_or_else(|| panic!("no address in {line:?}"));
    (child, port)
}

/// One raw HTTP exchange: the status code and the body.
fn http(port: u16, request: &str) -> (u16, String) {
    use std::io::Read;
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.write_all(request.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let status = out
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = out.split("\r\n\r\n").nth(1).unwrap_or("").to_string();
    (status, body)
}

fn post(port: u16, path: &str, body: &str) -> (u16, String) {
    http(
        port,
        &format!(
            "POST {path} HTTP/1.1\r\nHost: x\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        ),
    )
}

#[test]
fn the_view_server_answers_bad_requests_and_keeps_serving() {
    let (mut child, port) = start_view(&["builtin:planar2"]);
    let (status, page) = http(port, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
    assert_eq!(status, 200);
    assert!(page.contains("<canvas"), "{page}");
    let (status, model) = http(port, "GET /api/model HTTP/1.1\r\n\r\n");
    assert_eq!(status, 200);
    let model: Value = serde_json::from_str(&model).unwrap();
    assert_eq!(model["nq"], 2);
    // Malformed and unknown requests: 4xx with a message, then service goes on.
    for (req, code, needle) in [
        (post(port, "/api/fk", "{not json"), 400, "invalid JSON"),
        (post(port, "/api/fk", r#"{"q": [0]}"#), 400, "needs 2"),
        (
            post(
                port,
                "/api/ik",
                r#"{"q": [0, 0], "frame": "tip", "target": [1, "NaN", 0]}"#,
            ),
            400,
            "target[1]: invalid type",
        ),
        (
            post(
                port,
                "/api/ik",
                r#"{"q": [0, 0], "frame": "tip", "target": [1, 0, 0], "solvr": "lm"}"#,
            ),
            400,
            "unknown field `solvr`, expected one of `q`, `frame`, `target`, `solver`, `hold_base`; did you mean `solver`?",
        ),
        (post(port, "/api/load", r#"{"modle": "builtin:arm6"}"#), 400, "did you mean `model`?"),
        (
            post(
                port,
                "/api/ik",
                r#"{"q": [0, 0], "frame": "nose", "target": [1, 0, 0]}"#,
            ),
            404,
            "nose",
        ),
        (
            post(port, "/api/load", r#"{"model": "builtin:nope"}"#),
            404,
            "unknown model",
        ),
        (
            http(port, "GET /api/clip?t=0 HTTP/1.1\r\n\r\n"),
            404,
            "no clip",
        ),
        (
            http(port, "DELETE /api/model HTTP/1.1\r\n\r\n"),
            405,
            "not allowed",
        ),
        (
            http(port, "GET /secret HTTP/1.1\r\n\r\n"),
            404,
            "no such page",
        ),
        (http(port, "garbage\r\n\r\n"), 400, "malformed"),
    ] {
        let (status, body) = req;
        assert_eq!(status, code, "{body}");
        let v: Value = serde_json::from_str(&body).unwrap();
        assert!(v["error"].as_str().unwrap().contains(needle), "{body}");
    }
    // Still serving: FK and IK answer.
    let (status, fk) = post(port, "/api/fk", r#"{"q": [0, 0]}"#);
    assert_eq!(status, 200, "{fk}");
    let fk: Value = serde_json::from_str(&fk).unwrap();
    let tip = fk["points"].as_array().unwrap().last().unwrap().clone();
    assert!((tip[0].as_f64().unwrap() - 2.0).abs() < 1e-12, "{fk}");
    let (status, ik) = post(
        port,
        "/api/ik",
        r#"{"q": [0.1, 0.2], "frame": "tip", "target": [1, 1, 0], "solver": "dls"}"#,
    );
    assert_eq!(status, 200, "{ik}");
    let ik: Value = serde_json::from_str(&ik).unwrap();
    assert_eq!(ik["converged"], true, "{ik}");
    assert!(ik["position_error"].as_f64().unwrap() < 1e-5);
    child.kill().unwrap();
    let _ = child.wait();
}
