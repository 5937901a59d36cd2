//! The server's HTTP/1.1, as little as an OpenAI client needs and nothing a hostile
//! one can stretch: one request per connection (`Connection: close`), a bounded head
//! and body, a `Content-Length` body only, and a deadline on every read.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// The most bytes of request line and headers together.
pub const MAX_HEAD: usize = 16 * 1024;

/// The most headers.
const MAX_HEADERS: usize = 64;

/// How a connection may be read.
#[derive(Clone, Copy, Debug)]
pub struct ReadLimits {
    /// The most body bytes.
    pub max_body: usize,
    /// The longest wait for the next bytes.
    pub idle: Duration,
    /// The longest the whole request may take to arrive.
    pub total: Duration,
}

/// A request as read.
#[derive(Debug)]
pub struct Request {
    /// `GET`, `POST`, …
    pub method: String,
    /// The path, without the query.
    pub path: String,
    /// Headers, names in lower case.
    pub headers: Vec<(String, String)>,
    /// The body.
    pub body: Vec<u8>,
}

impl Request {
    /// The first header called `name` (lower case).
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }
}

/// Why a request could not be read: each maps to the status answered.
#[derive(Debug, PartialEq, Eq)]
pub enum ReadError {
    /// The client sent nothing more in time (408).
    Timeout,
    /// The head or body is over its limit (431 or 413).
    TooLarge(u16, String),
    /// Not HTTP as this server reads it (400, 411, 501, 505).
    Bad(u16, String),
    /// The client closed before a whole request.
    Closed,
}

impl ReadError {
    /// The status and message to answer with (none when the client is gone).
    pub fn response(&self) -> Option<(u16, String)> {
        match self {
            ReadError::Timeout => Some((408, "the request did not arrive in time".into())),
            ReadError::TooLarge(s, m) | ReadError::Bad(s, m) => Some((*s, m.clone())),
            ReadError::Closed => None,
        }
    }
}

/// Reads one request from `stream` within `limits`. `Expect: 100-continue` is
/// answered before the body is read.
pub fn read_request(stream: &mut TcpStream, limits: &ReadLimits) -> Result<Request, ReadError> {
    let start = Instant::now();
    let _ = stream.set_read_timeout(Some(limits.idle));
    let mut buf = Vec::with_capacity(1024);
    // Where the search for the blank line resumes: only the bytes that arrived since
    // (and the three before them) are looked at again, so a client sending its head
    // a byte at a time costs a scan of each byte, not of the whole head each time.
    let mut searched = 0;
    let head_end = loop {
        if let Some(i) = find(&buf[searched..], b"\r\n\r\n") {
            break searched + i;
        }
        searched = buf.len().saturating_sub(3);
        if buf.len() > MAX_HEAD {
            return Err(ReadError::TooLarge(
                431,
                format!("the request's head is over {MAX_HEAD} bytes"),
            ));
        }
        read_some(stream, &mut buf, start, limits)?;
    };
    let mut req = parse_head(&buf[..head_end])?;
    let length = body_length(&req, limits)?;
    if req
        .header("expect")
        .is_some_and(|e| e.eq_ignore_ascii_case("100-continue"))
    {
        let _ = stream.write_all(b"HTTP/1.1 100 Continue\r\n\r\n");
    }
    let mut body = buf.split_off(head_end + 4);
    while body.len() < length {
        read_some(stream, &mut body, start, limits)?;
    }
    body.truncate(length);
    req.body = body;
    Ok(req)
}

/// Appends what the socket has (at most 64 KiB) to `buf`.
fn read_some(
    stream: &mut TcpStream,
    buf: &mut Vec<u8>,
    start: Instant,
    limits: &ReadLimits,
) -> Result<(), ReadError> {
    if start.elapsed() > limits.total {
        return Err(ReadError::Timeout);
    }
    let mut chunk = [0u8; 64 * 1024];
    match stream.read(&mut chunk) {
        Ok(0) => Err(ReadError::Closed),
        Ok(n) => {
            buf.extend_from_slice(&chunk[..n]);
            Ok(())
        }
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
            ) =>
        {
            Err(ReadError::Timeout)
        }
        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(()),
        Err(_) => Err(ReadError::Closed),
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// The request line and headers.
fn parse_head(head: &[u8]) -> Result<Request, ReadError> {
    let bad = |m: &str| ReadError::Bad(400, m.to_string());
    let text = std::str::from_utf8(head).map_err(|_| bad("the request's head is not UTF-8"))?;
    let mut lines = text.split("\r\n");
    let line = lines.next().unwrap_or("");
    let parts: Vec<&str> = line.split(' ').collect();
    let [method, target, version] = parts[..] else {
        return Err(bad("the request line is not `METHOD PATH HTTP/1.1`"));
    };
    if !version.starts_with("HTTP/1.") {
        return Err(ReadError::Bad(
            505,
            format!("{version} is not supported (HTTP/1.1 is)"),
        ));
    }
    let mut headers = Vec::new();
    for l in lines {
        let Some((name, value)) = l.split_once(':') else {
            return Err(bad("a header line has no `:`"));
        };
        if headers.len() == MAX_HEADERS {
            return Err(ReadError::TooLarge(
                431,
                format!("more than {MAX_HEADERS} headers"),
            ));
        }
        headers.push((name.trim().to_ascii_lowercase(), value.trim().to_string()));
    }
    Ok(Request {
        method: method.to_string(),
        path: target.split('?').next().unwrap_or("").to_string(),
        headers,
        body: Vec::new(),
    })
}

/// The body's length from `Content-Length`, checked against the limit before any of
/// it is read.
fn body_length(req: &Request, limits: &ReadLimits) -> Result<usize, ReadError> {
    if req.header("transfer-encoding").is_some() {
        return Err(ReadError::Bad(
            411,
            "chunked bodies are not supported: send Content-Length".into(),
        ));
    }
    let Some(v) = req.header("content-length") else {
        return Ok(0);
    };
    let n: usize = v
        .parse()
        .map_err(|_| ReadError::Bad(400, format!("Content-Length `{v}` is not a number")))?;
    if n > limits.max_body {
        return Err(ReadError::TooLarge(
            413,
            format!(
                "the body is {n} bytes; this server takes at most {} (--max-body-bytes)",
                limits.max_body
            ),
        ));
    }
    Ok(n)
}

/// Writes a whole response and closes the exchange.
pub fn write_response(stream: &mut TcpStream, status: u16, extra: &[(&str, String)], body: &str) {
    let _ = stream.set_write_timeout(Some(Duration::from_secs(10)));
    let mut head = format!(
        "HTTP/1.1 {status} {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n",
        reason(status),
        body.len()
    );
    for (k, v) in extra {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str("\r\n");
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(body.as_bytes());
    let _ = stream.flush();
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        401 => "Unauthorized",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        411 => "Length Required",
        413 => "Payload Too Large",
        431 => "Request Header Fields Too Large",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        505 => "HTTP Version Not Supported",
        _ => "Error",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> ReadLimits {
        ReadLimits {
            max_body: 100,
            idle: Duration::from_secs(1),
            total: Duration::from_secs(2),
        }
    }

    #[test]
    fn heads_parse_and_limits_hold() {
        let r =
            parse_head(b"POST /v1/chat/completions?x=1 HTTP/1.1\r\nContent-Length: 5\r\nX-A:  b ")
                .unwrap();
        assert_eq!(r.method, "POST");
        assert_eq!(r.path, "/v1/chat/completions");
        assert_eq!(r.header("x-a"), Some("b"));
        assert_eq!(body_length(&r, &limits()), Ok(5));
        let big = parse_head(b"POST / HTTP/1.1\r\nContent-Length: 101").unwrap();
        assert!(matches!(
            body_length(&big, &limits()),
            Err(ReadError::TooLarge(413, _))
        ));
        let chunked = parse_head(b"POST / HTTP/1.1\r\nTransfer-Encoding: chunked").unwrap();
        assert!(matches!(
            body_length(&chunked, &limits()),
            Err(ReadError::Bad(411, _))
        ));
        assert!(matches!(parse_head(b"GET /"), Err(ReadError::Bad(400, _))));
        assert!(matches!(
            parse_head(b"GET / HTTP/2"),
            Err(ReadError::Bad(505, _))
        ));
        assert!(matches!(
            parse_head(b"GET / HTTP/1.1\r\nno colon"),
            Err(ReadError::Bad(400, _))
        ));
        let many: String = (0..70).map(|i| format!("\r\nh{i}: v")).collect();
        assert!(matches!(
            parse_head(format!("GET / HTTP/1.1{many}").as_bytes()),
            Err(ReadError::TooLarge(431, _))
        ));
    }
}
