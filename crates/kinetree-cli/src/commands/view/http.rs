//! HTTP/1.1 on a blocking socket, with every size and time capped: one
//! request read from a connection that may carry several (keep-alive), and
//! one answer written with the headers that keep a page from being framed,
//! sniffed or scripted from elsewhere.

use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// The most a request line may hold (414 beyond it).
pub const MAX_REQUEST_LINE: usize = 8 * 1024;
/// The most the request line and headers together may hold (431 beyond).
pub const MAX_HEAD: usize = 64 * 1024;
/// The largest body read (413 beyond it).
pub const MAX_BODY: usize = 16 << 20;
/// A whole request, from its first byte to its last, must arrive within
/// this (408) unless `--request-timeout` says otherwise.
pub const REQUEST_DEADLINE: Duration = Duration::from_secs(10);
/// How long a kept-alive connection may wait for its next request.
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(30);
/// How long one write may block on a client that does not read.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(5);
/// How many characters of the client's input an error message quotes.
pub const QUOTED_INPUT: usize = 120;

/// The page's security policy: its own scripts, styles and images only
/// (`data:`/`blob:` for screenshots), and never inside another page's frame.
const SECURITY_HEADERS: &str = "X-Content-Type-Options: nosniff\r\n\
Content-Security-Policy: default-src 'self'; img-src 'self' data: blob:; base-uri 'none'; form-action 'none'; frame-ancestors 'none'\r\n\
X-Frame-Options: DENY\r\n\
Referrer-Policy: no-referrer\r\n\
Cache-Control: no-store\r\n";

/// One request as read.
#[derive(Debug)]
pub struct Request {
    pub method: String,
    /// The request target: path and query.
    pub target: String,
    /// Header names in lower case, values trimmed.
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
    /// Whether the client lets the connection serve another request.
    pub keep_alive: bool,
}

impl Request {
    /// The first value of header `name` (lower case).
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The path without its query.
    pub fn path(&self) -> &str {
        self.target.split('?').next().unwrap_or("")
    }
}

/// Why no request came: the connection ended or idled out (close quietly),
/// or what came breaks a rule (answer with the status, then close).
#[derive(Debug)]
pub enum ReadError {
    Closed,
    Refused(u16, String),
}

fn refused(status: u16, msg: impl Into<String>) -> ReadError {
    ReadError::Refused(status, msg.into())
}

/// Reads the next request from `stream`; `pending` holds bytes read past the
/// previous request (a pipelining client) and keeps those past this one.
/// The whole request must arrive within `deadline` of its first byte.
pub fn read_request(
    stream: &mut TcpStream,
    pending: &mut Vec<u8>,
    deadline: Duration,
) -> Result<Request, ReadError> {
    let mut started = (!pending.is_empty()).then(Instant::now);
    let head_end = loop {
        if let Some(end) = find(pending, b"\r\n\r\n") {
            break end;
        }
        let line_done = find(pending, b"\r\n").is_some();
        if !line_done && pending.len() > MAX_REQUEST_LINE {
            return Err(refused(
                414,
                format!("the request line is over {MAX_REQUEST_LINE} bytes"),
            ));
        }
        if pending.len() > MAX_HEAD {
            return Err(refused(
                431,
                format!("the headers are over {MAX_HEAD} bytes"),
            ));
        }
        match fill(stream, pending, started, deadline)? {
            0 if pending.is_empty() => return Err(ReadError::Closed),
            0 => return Err(refused(400, "the request ends before its headers do")),
            _ => {
                started.get_or_insert_with(Instant::now);
            }
        }
    };
    if head_end + 4 > MAX_HEAD {
        return Err(refused(
            431,
            format!("the headers are over {MAX_HEAD} bytes"),
        ));
    }
    let started = started.unwrap_or_else(Instant::now);
    let head = String::from_utf8_lossy(&pending[..head_end]).into_owned();
    pending.drain(..head_end + 4);
    let mut lines = head.split("\r\n");
    let line = lines.next().unwrap_or("");
    if line.len() > MAX_REQUEST_LINE {
        return Err(refused(
            414,
            format!("the request line is over {MAX_REQUEST_LINE} bytes"),
        ));
    }
    let mut parts = line.split(' ');
    let (Some(method), Some(target), Some(version), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(refused(
            400,
            "malformed request line: expected METHOD TARGET HTTP/1.1",
        ));
    };
    if !version.starts_with("HTTP/1.") || method.is_empty() || !target.starts_with('/') {
        return Err(refused(
            400,
            "malformed request line: expected METHOD /PATH HTTP/1.1",
        ));
    }
    let mut headers = Vec::new();
    for h in lines {
        let Some((k, v)) = h.split_once(':') else {
            return Err(refused(
                400,
                format!("malformed header line `{}`", quote(h)),
            ));
        };
        headers.push((k.trim().to_ascii_lowercase(), v.trim().to_string()));
    }
    let mut request = Request {
        method: method.to_string(),
        target: target.to_string(),
        keep_alive: version == "HTTP/1.1",
        headers,
        body: Vec::new(),
    };
    if let Some(c) = request.header("connection") {
        let c = c.to_ascii_lowercase();
        if c.contains("close") {
            request.keep_alive = false;
        } else if c.contains("keep-alive") {
            request.keep_alive = true;
        }
    }
    if request.header("transfer-encoding").is_some() {
        return Err(refused(
            411,
            "chunked bodies are not read; send a Content-Length",
        ));
    }
    let length = match request.header("content-length") {
        None => 0,
        Some(v) => v.parse::<u64>().map_err(|_| {
            refused(
                400,
                format!("Content-Length `{}` is not a number", quote(v)),
            )
        })?,
    };
    if length > MAX_BODY as u64 {
        return Err(refused(
            413,
            format!("the body is over {} MiB", MAX_BODY >> 20),
        ));
    }
    let length = length as usize;
    while pending.len() < length {
        if fill(stream, pending, Some(started), deadline)? == 0 {
            return Err(refused(400, "the body is shorter than its Content-Length"));
        }
    }
    request.body = pending.drain(..length).collect();
    Ok(request)
}

/// One read into `buf`: until the request's deadline once it has started,
/// else for as long as an idle connection may wait.
fn fill(
    stream: &mut TcpStream,
    buf: &mut Vec<u8>,
    started: Option<Instant>,
    deadline: Duration,
) -> Result<usize, ReadError> {
    let wait = match started {
        Some(t) => deadline
            .checked_sub(t.elapsed())
            .filter(|d| !d.is_zero())
            .ok_or_else(|| request_timeout(deadline))?,
        None => IDLE_TIMEOUT,
    };
    stream
        .set_read_timeout(Some(wait))
        .map_err(|_| ReadError::Closed)?;
    let mut chunk = [0u8; 16 * 1024];
    match stream.read(&mut chunk) {
        Ok(n) => {
            buf.extend_from_slice(&chunk[..n]);
            Ok(n)
        }
        Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
            if started.is_some() {
                Err(request_timeout(deadline))
            } else {
                Err(ReadError::Closed)
            }
        }
        Err(e) if e.kind() == ErrorKind::Interrupted => fill(stream, buf, started, deadline),
        Err(_) => Err(ReadError::Closed),
    }
}

fn request_timeout(deadline: Duration) -> ReadError {
    refused(
        408,
        format!(
            "the request did not arrive within {} s",
            deadline.as_secs_f64()
        ),
    )
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// At most [`QUOTED_INPUT`] characters of `s`, for an error message.
pub fn quote(s: &str) -> String {
    match s.char_indices().nth(QUOTED_INPUT) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// The reason phrase of a status code.
fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        204 => "No Content",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        411 => "Length Required",
        413 => "Content Too Large",
        414 => "URI Too Long",
        415 => "Unsupported Media Type",
        421 => "Misdirected Request",
        431 => "Request Header Fields Too Large",
        503 => "Service Unavailable",
        _ => "Error",
    }
}

/// The bytes of a whole answer, built before anything is written so that no
/// lock is held while a slow client reads it.
pub fn response(status: u16, kind: &str, body: &[u8], keep_alive: bool) -> Vec<u8> {
    let mut out = format!(
        "HTTP/1.1 {status} {}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n{SECURITY_HEADERS}Connection: {}\r\n",
        reason(status),
        body.len(),
        if keep_alive { "keep-alive" } else { "close" },
    );
    if status == 503 {
        out.push_str("Retry-After: 1\r\n");
    }
    out.push_str("\r\n");
    let mut bytes = out.into_bytes();
    bytes.extend_from_slice(body);
    bytes
}

/// A JSON error answer `{"error": msg}`.
pub fn error_response(status: u16, msg: &str, keep_alive: bool) -> Vec<u8> {
    let body = serde_json::json!({ "error": msg }).to_string();
    response(status, "application/json", body.as_bytes(), keep_alive)
}

/// Writes an answer; a client that reads nothing for [`WRITE_TIMEOUT`] is dropped.
pub fn write_all(stream: &mut TcpStream, bytes: &[u8]) -> std::io::Result<()> {
    stream.set_write_timeout(Some(WRITE_TIMEOUT))?;
    stream.write_all(bytes)?;
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_are_cut_at_a_character_boundary() {
        assert_eq!(quote("short"), "short");
        let long = "é".repeat(QUOTED_INPUT + 5);
        let q = quote(&long);
        assert_eq!(q.chars().count(), QUOTED_INPUT + 1);
        assert!(q.ends_with('…'));
    }

    #[test]
    fn answers_carry_the_security_headers() {
        let r = String::from_utf8(response(200, "text/html", b"hi", true)).unwrap();
        assert!(r.starts_with("HTTP/1.1 200 OK\r\n"));
        assert!(r.contains("X-Content-Type-Options: nosniff\r\n"));
        assert!(r.contains("frame-ancestors 'none'"));
        assert!(r.contains("default-src 'self'"));
        assert!(r.contains("Content-Length: 2\r\n"));
        assert!(r.contains("Connection: keep-alive\r\n"));
        assert!(r.ends_with("\r\n\r\nhi"));
    }
}
