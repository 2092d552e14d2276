//! Who may talk to the server. It listens on loopback, but any page the
//! browser opens can send requests there, so: the `Host` must name loopback
//! (a DNS-rebinding page names its own host), an `Origin` must be ours, API
//! calls carry the token printed in the URL (as Jupyter's do), and POST
//! bodies must be JSON (an HTML form or a `text/plain` fetch cannot send
//! that cross-site without a preflight the server never grants).

use super::http::Request;

/// The API's access rule: the token from the printed URL, or none at all.
#[derive(Clone, Debug)]
pub struct Guard {
    port: u16,
    token: Option<String>,
}

/// The header the page sends its token in; `?token=` works too, for curl.
pub const TOKEN_HEADER: &str = "x-kinetree-token";

impl Guard {
    pub fn new(port: u16, token: Option<String>) -> Guard {
        Guard { port, token }
    }

    /// Refuses a request whose `Host` or `Origin` is not this server's
    /// loopback address (421 and 403).
    pub fn check_origin(&self, request: &Request) -> Result<(), (u16, String)> {
        let host = request.header("host").unwrap_or("");
        if !self.is_our_host(host) {
            return Err((
                421,
                format!(
                    "this server answers only to Host 127.0.0.1:{p} or localhost:{p}",
                    p = self.port
                ),
            ));
        }
        if let Some(origin) = request.header("origin") {
            let ours = origin
                .strip_prefix("http://")
                .is_some_and(|h| self.is_our_host(h));
            if !ours {
                return Err((403, "cross-origin requests are refused".into()));
            }
        }
        Ok(())
    }

    /// Refuses an API call without the token (403) or a POST whose body is
    /// not declared JSON (415).
    pub fn check_api(&self, request: &Request) -> Result<(), (u16, String)> {
        if let Some(token) = &self.token {
            let given = request
                .header(TOKEN_HEADER)
                .map(str::to_string)
                .or_else(|| super::api::query(&request.target, "token"));
            if !given.is_some_and(|g| same(g.as_bytes(), token.as_bytes())) {
                return Err((
                    403,
                    "missing or wrong token: open the URL `kinetree view` printed".into(),
                ));
            }
        }
        if request.method == "POST" {
            let kind = request.header("content-type").unwrap_or("");
            let media = kind.split(';').next().unwrap_or("").trim();
            if !media.eq_ignore_ascii_case("application/json") {
                return Err((415, "POST bodies must be sent as application/json".into()));
            }
        }
        Ok(())
    }

    fn is_our_host(&self, host: &str) -> bool {
        let host = host.to_ascii_lowercase();
        let (name, port) = match host.rsplit_once(':') {
            Some((n, p)) if !n.ends_with(':') && (n.starts_with('[') == n.ends_with(']')) => {
                (n.to_string(), p.parse::<u16>().ok())
            }
            _ => (host.clone(), Some(80)),
        };
        port == Some(self.port) && matches!(name.as_str(), "127.0.0.1" | "localhost" | "[::1]")
    }
}

/// Compares in time that does not depend on where the strings differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// 32 random hex digits from the system's random source, or, where it
/// cannot be read, from the standard library's per-process hash keys.
pub fn new_token() -> String {
    use std::io::Read;
    let mut bytes = [0u8; 16];
    let read = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut bytes));
    if read.is_err() {
        use std::hash::{BuildHasher, Hasher};
        for (k, chunk) in bytes.chunks_mut(8).enumerate() {
            let mut h = std::collections::hash_map::RandomState::new().build_hasher();
            h.write_usize(k);
            h.write_u128(
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_nanos()),
            );
            chunk.copy_from_slice(&h.finish().to_le_bytes());
        }
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Error messages without the machine's directories: each known absolute
/// prefix (the working directory, the model's folder, the home folder)
/// is cut from a message before it leaves the server.
#[derive(Clone, Debug, Default)]
pub struct Redactor {
    prefixes: Vec<String>,
}

impl Redactor {
    /// Prefixes from the working directory, `$HOME` and the folder of `spec`.
    pub fn new(spec: &str) -> Redactor {
        let mut prefixes = Vec::new();
        let mut add = |p: std::path::PathBuf| {
            let s = p.to_string_lossy().trim_end_matches('/').to_string();
            if s.len() > 1 {
                prefixes.push(format!("{s}/"));
            }
        };
        let spec_path = std::path::Path::new(spec);
        if let Some(dir) = spec_path.parent() {
            if let Ok(abs) = std::fs::canonicalize(dir) {
                add(abs);
            }
            if dir.is_absolute() {
                add(dir.to_path_buf());
            }
        }
        if let Ok(cwd) = std::env::current_dir() {
            add(cwd);
        }
        if let Some(home) = std::env::var_os("HOME") {
            add(home.into());
        }
        // The longest first, so that a folder inside another goes whole.
        prefixes.sort_by_key(|p| std::cmp::Reverse(p.len()));
        Redactor { prefixes }
    }

    /// `msg` with every known prefix removed and any other absolute path cut
    /// to its file name.
    pub fn clean(&self, msg: &str) -> String {
        let mut out = msg.to_string();
        for p in &self.prefixes {
            out = out.replace(p.as_str(), "");
        }
        out.split(' ')
            .map(|word| {
                let trimmed = word.trim_start_matches(['`', '"', '\'', '(']);
                if trimmed.starts_with('/') && trimmed[1..].contains('/') {
                    let lead = &word[..word.len() - trimmed.len()];
                    let name = trimmed.rsplit('/').next().unwrap_or("");
                    format!("{lead}{name}")
                } else {
                    word.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join(" ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(method: &str, headers: &[(&str, &str)]) -> Request {
        Request {
            method: method.into(),
            target: "/api/fk".into(),
            headers: headers
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            body: Vec::new(),
            keep_alive: true,
        }
    }

    #[test]
    fn only_loopback_hosts_with_our_port_pass() {
        let g = Guard::new(8123, Some("abc".into()));
        for ok in [
            "127.0.0.1:8123",
            "localhost:8123",
            "LOCALHOST:8123",
            "[::1]:8123",
        ] {
            assert!(
                g.check_origin(&request("GET", &[("host", ok)])).is_ok(),
                "{ok}"
            );
        }
        for bad in [
            "",
            "evil.example:8123",
            "127.0.0.1:8124",
            "127.0.0.1",
            "localhost.evil:8123",
        ] {
            let e = g
                .check_origin(&request("GET", &[("host", bad)]))
                .unwrap_err();
            assert_eq!(e.0, 421, "{bad}");
        }
        let g80 = Guard::new(80, None);
        assert!(g80
            .check_origin(&request("GET", &[("host", "localhost")]))
            .is_ok());
        let cross = request(
            "POST",
            &[
                ("host", "127.0.0.1:8123"),
                ("origin", "http://evil.example"),
            ],
        );
        assert_eq!(g.check_origin(&cross).unwrap_err().0, 403);
    }

    #[test]
    fn api_calls_need_the_token_and_json() {
        let g = Guard::new(1, Some("abc".into()));
        let json = ("content-type", "application/json; charset=utf-8");
        assert_eq!(g.check_api(&request("POST", &[json])).unwrap_err().0, 403);
        assert_eq!(
            g.check_api(&request("POST", &[(TOKEN_HEADER, "abd"), json]))
                .unwrap_err()
                .0,
            403
        );
        assert!(g
            .check_api(&request("POST", &[(TOKEN_HEADER, "abc"), json]))
            .is_ok());
        let plain = ("content-type", "text/plain");
        assert_eq!(
            g.check_api(&request("POST", &[(TOKEN_HEADER, "abc"), plain]))
                .unwrap_err()
                .0,
            415
        );
        assert!(Guard::new(1, None).check_api(&request("GET", &[])).is_ok());
        assert_eq!(new_token().len(), 32);
        assert_ne!(new_token(), new_token());
    }

    #[test]
    fn messages_lose_their_directories() {
        let r = Redactor {
            prefixes: vec!["/home/me/robots/".into()],
        };
        assert_eq!(
            r.clean("/home/me/robots/arm.urdf: line 3: bad"),
            "arm.urdf: line 3: bad"
        );
        assert_eq!(
            r.clean("cannot read `/etc/secret/key.pem` now"),
            "cannot read `key.pem` now"
        );
    }
}
