//! The session's access rules. The server listens on 127.0.0.1 by default; every API and
//! WebSocket request (and the page itself) must carry the session token, which only the URL
//! printed at start-up holds (128 random bits, compared in constant time); the `Host` header
//! must name an IP address or `localhost` with the server's port, and an `Origin` header, when
//! present, must be this same origin — so a page on another site, even one whose DNS name
//! is made to resolve to 127.0.0.1 (DNS rebinding), cannot read or drive the session.

use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::net::IpAddr;
use std::sync::Arc;

/// Name of the query parameter (or `x-vsamesh-token` header) that carries the token.
pub const TOKEN_PARAM: &str = "token";

/// Who may talk to the server.
#[derive(Debug, Clone)]
pub struct Guard {
    /// The session token (32 lowercase hex digits).
    pub token: String,
    /// The port the server listens on.
    pub port: u16,
}

/// A fresh session token from the operating system's random source.
pub fn new_token() -> Result<String, String> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| format!("no random source for the token: {e}"))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// `a == b` in time independent of where they differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Whether `host` (a `Host` header value) is an IP literal or `localhost`, with `port`.
fn host_ok(host: &str, port: u16) -> bool {
    let (name, p) = match host.rsplit_once(':') {
        Some((n, p)) if !p.contains(']') => (n, p),
        _ => return false,
    };
    if p.parse::<u16>().ok() != Some(port) {
        return false;
    }
    if name.eq_ignore_ascii_case("localhost") {
        return true;
    }
    let bare = name
        .strip_prefix('[')
        .and_then(|n| n.strip_suffix(']'))
        .unwrap_or(name);
    bare.parse::<IpAddr>().is_ok()
}

/// The token a request carries, from its query string or its `x-vsamesh-token` header.
fn request_token<'a>(query: Option<&'a str>, headers: &'a HeaderMap) -> Option<&'a str> {
    if let Some(v) = headers.get("x-vsamesh-token").and_then(|v| v.to_str().ok()) {
        return Some(v);
    }
    query?.split('&').find_map(|kv| {
        let (k, v) = kv.split_once('=')?;
        (k == TOKEN_PARAM).then_some(v)
    })
}

impl Guard {
    /// Why a request with these parts is refused, or `None` when it may proceed. Static files
    /// (`/static/…`: the page's scripts, which hold no session data) need no token.
    pub fn refuse(&self, path: &str, query: Option<&str>, headers: &HeaderMap) -> Option<String> {
        let Some(host) = headers.get(header::HOST).and_then(|h| h.to_str().ok()) else {
            return Some("missing Host header".into());
        };
        if !host_ok(host, self.port) {
            return Some(format!(
                "Host {host:?} refused: use the address printed by vsamesh view"
            ));
        }
        if let Some(origin) = headers.get(header::ORIGIN) {
            let expected = format!("http://{host}");
            if !same(origin.as_bytes(), expected.as_bytes()) {
                return Some(format!(
                    "Origin {:?} refused: only the page served here may call the API",
                    String::from_utf8_lossy(origin.as_bytes())
                ));
            }
        }
        if path.starts_with("/static/") {
            return None;
        }
        match request_token(query, headers) {
            Some(t) if same(t.as_bytes(), self.token.as_bytes()) => None,
            Some(_) => Some("wrong session token".into()),
            None => Some(
                "missing session token: open the URL printed by vsamesh view (it carries ?token=…)"
                    .into(),
            ),
        }
    }
}

/// The middleware: 403 with the reason for refused requests; security headers on every
/// response.
pub async fn guard(State(g): State<Arc<Guard>>, req: Request, next: Next) -> Response {
    let uri = req.uri();
    if let Some(why) = g.refuse(uri.path(), uri.query(), req.headers()) {
        return (StatusCode::FORBIDDEN, why).into_response();
    }
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert("referrer-policy", HeaderValue::from_static("no-referrer"));
    h.insert(
        "x-content-type-options",
        HeaderValue::from_static("nosniff"),
    );
    h.insert("x-frame-options", HeaderValue::from_static("DENY"));
    h.insert(
        "content-security-policy",
        HeaderValue::from_static("frame-ancestors 'none'"),
    );
    h.entry(header::CACHE_CONTROL)
        .or_insert(HeaderValue::from_static("no-store"));
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(&'static str, &'static str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(*k, HeaderValue::from_static(v));
        }
        h
    }

    fn guard() -> Guard {
        Guard {
            token: "0123456789abcdef0123456789abcdef".into(),
            port: 8123,
        }
    }

    const TOKEN: &str = "token=0123456789abcdef0123456789abcdef";

    #[test]
    fn hosts_must_be_ip_literals_or_localhost_on_our_port() {
        for ok in [
            "127.0.0.1:8123",
            "localhost:8123",
            "[::1]:8123",
            "10.1.2.3:8123",
        ] {
            assert!(host_ok(ok, 8123), "{ok}");
        }
        for bad in [
            "evil.example:8123",
            "127.0.0.1:80",
            "127.0.0.1",
            "[::1]",
            "localhost.evil:8123",
            "",
        ] {
            assert!(!host_ok(bad, 8123), "{bad}");
        }
    }

    #[test]
    fn token_host_and_origin_are_all_checked() {
        let g = guard();
        let h = headers(&[("host", "127.0.0.1:8123")]);
        assert_eq!(g.refuse("/api/state", Some(TOKEN), &h), None);
        assert!(g.refuse("/api/state", None, &h).is_some());
        assert!(g.refuse("/api/state", Some("token=00"), &h).is_some());
        assert!(g.refuse("/", Some("x=1"), &h).is_some());
        assert_eq!(g.refuse("/static/app.js", None, &h), None);
        let rebinding = headers(&[("host", "evil.example:8123")]);
        assert!(g
            .refuse("/static/app.js", Some(TOKEN), &rebinding)
            .is_some());
        let cross = headers(&[
            ("host", "127.0.0.1:8123"),
            ("origin", "http://evil.example"),
        ]);
        assert!(g.refuse("/api/state", Some(TOKEN), &cross).is_some());
        let same_origin = headers(&[
            ("host", "127.0.0.1:8123"),
            ("origin", "http://127.0.0.1:8123"),
        ]);
        assert_eq!(g.refuse("/api/state", Some(TOKEN), &same_origin), None);
        let header_token = headers(&[
            ("host", "localhost:8123"),
            ("x-vsamesh-token", "0123456789abcdef0123456789abcdef"),
        ]);
        assert_eq!(g.refuse("/api/op", None, &header_token), None);
    }

    #[test]
    fn tokens_are_fresh_hex() {
        let (a, b) = (
            new_token().unwrap_or_default(),
            new_token().unwrap_or_default(),
        );
        assert_eq!(a.len(), 32);
        assert_ne!(a, b);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()));
    }
}
