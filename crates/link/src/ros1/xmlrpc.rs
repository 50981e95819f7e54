//! XML-RPC, the subset ROS 1 speaks: calls and responses over HTTP/1.0 POST, values of
//! int, boolean, string, double, array and struct. Every parse is bounded and fallible.

use std::fmt::Write as _;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// An XML-RPC value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Value {
    Int(i32),
    Bool(bool),
    Str(String),
    Double(f64),
    Array(Vec<Value>),
    Struct(Vec<(String, Value)>),
}

impl Value {
    pub(crate) fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }

    pub(crate) fn as_int(&self) -> Option<i32> {
        match self {
            Value::Int(i) => Some(*i),
            _ => None,
        }
    }

    pub(crate) fn as_array(&self) -> Option<&[Value]> {
        match self {
            Value::Array(a) => Some(a),
            _ => None,
        }
    }

    fn write(&self, out: &mut String) {
        out.push_str("<value>");
        match self {
            Value::Int(i) => write!(out, "<int>{i}</int>").expect("writing to a String"),
            Value::Bool(b) => {
                write!(out, "<boolean>{}</boolean>", u8::from(*b)).expect("writing to a String")
            }
            Value::Str(s) => {
                out.push_str("<string>");
                escape(s, out);
                out.push_str("</string>");
            }
            Value::Double(d) => write!(out, "<double>{d}</double>").expect("writing to a String"),
            Value::Array(items) => {
                out.push_str("<array><data>");
                items.iter().for_each(|v| v.write(out));
                out.push_str("</data></array>");
            }
            Value::Struct(members) => {
                out.push_str("<struct>");
                for (name, v) in members {
                    out.push_str("<member><name>");
                    escape(name, out);
                    out.push_str("</name>");
                    v.write(out);
                    out.push_str("</member>");
                }
                out.push_str("</struct>");
            }
        }
        out.push_str("</value>");
    }
}

/// The ROS convention for a reply: `[code, status message, value]`.
pub(crate) fn reply(code: i32, status: &str, value: Value) -> Value {
    Value::Array(vec![
        Value::Int(code),
        Value::Str(status.to_string()),
        value,
    ])
}

fn escape(s: &str, out: &mut String) {
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
}

fn unescape(s: &str) -> Result<String, String> {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(at) = rest.find('&') {
        out.push_str(&rest[..at]);
        let end = rest[at..].find(';').ok_or("an unterminated entity")? + at;
        let entity = &rest[at + 1..end];
        let c = match entity {
            "lt" => '<',
            "gt" => '>',
            "amp" => '&',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = match entity.strip_prefix("#x") {
                    Some(hex) => u32::from_str_radix(hex, 16),
                    None => entity.strip_prefix('#').unwrap_or("?").parse(),
                };
                code.ok()
                    .and_then(char::from_u32)
                    .ok_or_else(|| format!("an unknown entity &{entity};"))?
            }
        };
        out.push(c);
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// A method call's body.
pub(crate) fn call_body(method: &str, params: &[Value]) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?><methodCall><methodName>");
    escape(method, &mut out);
    out.push_str("</methodName><params>");
    for p in params {
        out.push_str("<param>");
        p.write(&mut out);
        out.push_str("</param>");
    }
    out.push_str("</params></methodCall>");
    out
}

/// A response's body.
pub(crate) fn response_body(value: &Value) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?><methodResponse><params><param>");
    value.write(&mut out);
    out.push_str("</param></params></methodResponse>");
    out
}

/// A fault response's body.
pub(crate) fn fault_body(message: &str) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?><methodResponse><fault>");
    Value::Struct(vec![
        ("faultCode".into(), Value::Int(1)),
        ("faultString".into(), Value::Str(message.to_string())),
    ])
    .write(&mut out);
    out.push_str("</fault></methodResponse>");
    out
}

/// Pulls tags and text out of an XML document, in order.
struct Xml<'a> {
    rest: &'a str,
}

#[derive(Debug, PartialEq)]
enum Token<'a> {
    Open(&'a str),
    Close(&'a str),
    /// `<tag/>`
    Empty(&'a str),
    Text(&'a str),
}

impl<'a> Xml<'a> {
    fn new(text: &'a str) -> Xml<'a> {
        Xml { rest: text }
    }

    fn next(&mut self) -> Result<Token<'a>, String> {
        loop {
            if self.rest.is_empty() {
                return Err("the document ends early".into());
            }
            if let Some(after) = self.rest.strip_prefix('<') {
                let end = after.find('>').ok_or("an unterminated tag")?;
                let tag = &after[..end];
                self.rest = &after[end + 1..];
                if tag.starts_with('?') || tag.starts_with('!') {
                    continue;
                }
                let name = |t: &'a str| t.split_whitespace().next().unwrap_or("");
                return Ok(if let Some(t) = tag.strip_prefix('/') {
                    Token::Close(name(t))
                } else if let Some(t) = tag.strip_suffix('/') {
                    Token::Empty(name(t))
                } else {
                    Token::Open(name(tag))
                });
            }
            let end = self.rest.find('<').unwrap_or(self.rest.len());
            let text = &self.rest[..end];
            self.rest = &self.rest[end..];
            return Ok(Token::Text(text));
        }
    }

    /// The next tag, skipping whitespace between tags.
    fn tag(&mut self) -> Result<Token<'a>, String> {
        loop {
            match self.next()? {
                Token::Text(t) if t.trim().is_empty() => {}
                Token::Text(t) => return Err(format!("unexpected text {:?}", truncate(t))),
                tag => return Ok(tag),
            }
        }
    }

    fn expect_open(&mut self, name: &str) -> Result<(), String> {
        match self.tag()? {
            Token::Open(n) if n == name => Ok(()),
            other => Err(format!("expected <{name}>, found {other:?}")),
        }
    }

    fn expect_close(&mut self, name: &str) -> Result<(), String> {
        match self.tag()? {
            Token::Close(n) if n == name => Ok(()),
            other => Err(format!("expected </{name}>, found {other:?}")),
        }
    }

    /// Text up to the closing tag `name` (empty if it follows at once).
    fn text_until(&mut self, name: &str) -> Result<String, String> {
        let text = match self.next()? {
            Token::Text(t) => {
                let t = unescape(t)?;
                self.expect_close(name)?;
                t
            }
            Token::Close(n) if n == name => String::new(),
            other => return Err(format!("expected text in <{name}>, found {other:?}")),
        };
        Ok(text)
    }

    /// A `<value>…</value>`, its opening tag already read; `depth` bounds nesting.
    fn value(&mut self, depth: usize) -> Result<Value, String> {
        if depth > 32 {
            return Err("values nested too deep".into());
        }
        let token = self.next()?;
        let (value, closed) = match token {
            // A bare text value is a string; whitespace before a tag is not.
            Token::Text(t) => match self.next()? {
                Token::Close("value") => (Value::Str(unescape(t)?), true),
                Token::Open(tag) if t.trim().is_empty() => (self.typed(tag, depth)?, false),
                other => return Err(format!("unexpected {other:?} in a value")),
            },
            Token::Close("value") => (Value::Str(String::new()), true),
            Token::Open(tag) => (self.typed(tag, depth)?, false),
            Token::Empty("string") => (Value::Str(String::new()), false),
            Token::Empty("nil") => (Value::Int(0), false),
            other => return Err(format!("unexpected {other:?} in a value")),
        };
        if !closed {
            self.expect_close("value")?;
        }
        Ok(value)
    }

    fn typed(&mut self, tag: &str, depth: usize) -> Result<Value, String> {
        Ok(match tag {
            "string" => Value::Str(self.text_until("string")?),
            "int" | "i4" => {
                let t = self.text_until(tag)?;
                Value::Int(t.trim().parse().map_err(|_| format!("not an int: {t:?}"))?)
            }
            "boolean" => Value::Bool(self.text_until("boolean")?.trim() == "1"),
            "double" => {
                let t = self.text_until("double")?;
                Value::Double(
                    t.trim()
                        .parse()
                        .map_err(|_| format!("not a double: {t:?}"))?,
                )
            }
            "array" => {
                let mut items = Vec::new();
                match self.tag()? {
                    Token::Empty("data") => {}
                    Token::Open("data") => loop {
                        match self.tag()? {
                            Token::Open("value") => items.push(self.value(depth + 1)?),
                            Token::Close("data") => break,
                            other => return Err(format!("unexpected {other:?} in an array")),
                        }
                    },
                    other => return Err(format!("expected <data>, found {other:?}")),
                }
                self.expect_close("array")?;
                Value::Array(items)
            }
            "struct" => {
                let mut members = Vec::new();
                loop {
                    match self.tag()? {
                        Token::Open("member") => {
                            self.expect_open("name")?;
                            let name = self.text_until("name")?;
                            self.expect_open("value")?;
                            members.push((name, self.value(depth + 1)?));
                            self.expect_close("member")?;
                        }
                        Token::Close("struct") => break,
                        other => return Err(format!("unexpected {other:?} in a struct")),
                    }
                }
                Value::Struct(members)
            }
            other => return Err(format!("a value of unknown type <{other}>")),
        })
    }

    /// `<params><param><value>…` up to `</params>`.
    fn params(&mut self) -> Result<Vec<Value>, String> {
        let mut out = Vec::new();
        match self.tag()? {
            Token::Empty("params") => return Ok(out),
            Token::Open("params") => {}
            other => return Err(format!("expected <params>, found {other:?}")),
        }
        loop {
            match self.tag()? {
                Token::Open("param") => {
                    self.expect_open("value")?;
                    out.push(self.value(0)?);
                    self.expect_close("param")?;
                }
                Token::Close("params") => return Ok(out),
                other => return Err(format!("unexpected {other:?} in <params>")),
            }
        }
    }
}

fn truncate(t: &str) -> &str {
    &t[..t.char_indices().nth(40).map_or(t.len(), |(i, _)| i)]
}

/// A method call: its name and parameters.
pub(crate) fn parse_call(body: &str) -> Result<(String, Vec<Value>), String> {
    let mut xml = Xml::new(body);
    xml.expect_open("methodCall")?;
    xml.expect_open("methodName")?;
    let name = xml.text_until("methodName")?;
    let params = xml.params()?;
    Ok((name, params))
}

/// A response's value; a fault is an error with its message.
pub(crate) fn parse_response(body: &str) -> Result<Value, String> {
    let mut xml = Xml::new(body);
    xml.expect_open("methodResponse")?;
    match xml.tag()? {
        Token::Open("fault") => {
            xml.expect_open("value")?;
            let fault = xml.value(0)?;
            Err(format!("the call failed: {fault:?}"))
        }
        Token::Open("params") => {
            xml.expect_open("param")?;
            xml.expect_open("value")?;
            xml.value(0)
        }
        other => Err(format!("expected <params> or <fault>, found {other:?}")),
    }
}

/// The most an HTTP message may hold, bytes: a ROS call is a few kilobytes.
pub(crate) const MAX_HTTP: usize = 1 << 20;

/// Reads one HTTP message (request or response): its first line and body.
pub(crate) fn read_http(stream: &mut impl Read) -> Result<(String, String), String> {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    let header_end = loop {
        if let Some(at) = find(&buf, b"\r\n\r\n") {
            break at;
        }
        let n = stream.read(&mut chunk).map_err(|e| e.to_string())?;
        if n == 0 {
            return Err("the connection closed before the HTTP header ended".into());
        }
        buf.extend_from_slice(&chunk[..n]);
        if buf.len() > MAX_HTTP {
            return Err("an HTTP header over 1 MB".into());
        }
    };
    let head = String::from_utf8_lossy(&buf[..header_end]).into_owned();
    let length = head
        .lines()
        .filter_map(|l| l.split_once(':'))
        .find(|(k, _)| k.trim().eq_ignore_ascii_case("content-length"))
        .map(|(_, v)| v.trim().parse::<usize>())
        .transpose()
        .map_err(|_| "a bad Content-Length")?;
    let mut body = buf[header_end + 4..].to_vec();
    match length {
        Some(n) if n > MAX_HTTP => return Err("an HTTP body over 1 MB".into()),
        Some(n) => {
            while body.len() < n {
                let got = stream.read(&mut chunk).map_err(|e| e.to_string())?;
                if got == 0 {
                    return Err("the connection closed inside the HTTP body".into());
                }
                body.extend_from_slice(&chunk[..got]);
            }
            body.truncate(n);
        }
        None => {
            stream
                .take(MAX_HTTP as u64)
                .read_to_end(&mut body)
                .map_err(|e| e.to_string())?;
        }
    }
    let first = head.lines().next().unwrap_or("").to_string();
    let body = String::from_utf8(body).map_err(|_| "an HTTP body that is not UTF-8")?;
    Ok((first, body))
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// Host and port of an `http://host:port/` URI.
pub(crate) fn host_port(uri: &str) -> Result<(String, u16), String> {
    let rest = uri
        .strip_prefix("http://")
        .ok_or_else(|| format!("{uri:?} is not an http:// URI"))?;
    let authority = rest.split('/').next().unwrap_or("");
    let (host, port) = authority
        .rsplit_once(':')
        .ok_or_else(|| format!("{uri:?} has no port"))?;
    let port = port
        .parse()
        .map_err(|_| format!("{uri:?}: {port:?} is not a port"))?;
    Ok((host.trim_matches(['[', ']']).to_string(), port))
}

/// How long one XML-RPC call may take.
pub(crate) const CALL_TIMEOUT: Duration = Duration::from_secs(5);

/// Calls `method` on the XML-RPC server at `uri`.
pub(crate) fn call(uri: &str, method: &str, params: &[Value]) -> Result<Value, String> {
    let (host, port) = host_port(uri)?;
    let body = call_body(method, params);
    let addr = std::net::ToSocketAddrs::to_socket_addrs(&(host.as_str(), port))
        .map_err(|e| format!("{uri}: {e}"))?
        .next()
        .ok_or_else(|| format!("{uri}: no address"))?;
    let mut stream = TcpStream::connect_timeout(&addr, CALL_TIMEOUT)
        .map_err(|e| format!("cannot reach {uri}: {e}"))?;
    stream.set_read_timeout(Some(CALL_TIMEOUT)).ok();
    stream.set_write_timeout(Some(CALL_TIMEOUT)).ok();
    let request = format!(
        "POST / HTTP/1.0\r\nHost: {host}:{port}\r\nUser-Agent: bfuse\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    stream
        .write_all(request.as_bytes())
        .map_err(|e| format!("{uri}: {e}"))?;
    let (status, body) = read_http(&mut stream).map_err(|e| format!("{uri}: {e}"))?;
    if !status.contains(" 200") {
        return Err(format!("{uri} answered {status:?}"));
    }
    parse_response(&body).map_err(|e| format!("{uri} ({method}): {e}"))
}

/// Writes an HTTP 200 response carrying `body`.
pub(crate) fn write_response(stream: &mut impl Write, body: &str) -> std::io::Result<()> {
    let response = format!(
        "HTTP/1.0 200 OK\r\nServer: bfuse\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(response.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_call_round_trips() {
        let params = vec![
            Value::Str("/bfuse <&> \"x\"".into()),
            Value::Array(vec![Value::Array(vec![Value::Str("TCPROS".into())])]),
            Value::Int(-3),
            Value::Bool(true),
            Value::Double(0.25),
            Value::Struct(vec![("a".into(), Value::Int(1))]),
        ];
        let (name, back) = parse_call(&call_body("requestTopic", &params)).unwrap();
        assert_eq!(name, "requestTopic");
        assert_eq!(back, params);
    }

    #[test]
    fn rosmaster_style_responses_parse() {
        // Python's xmlrpc writes untyped strings, <i4> and whitespace between tags.
        let body = "<?xml version='1.0'?>\n<methodResponse>\n<params>\n<param>\n<value><array><data>\n<value><int>1</int></value>\n<value><string>ok</string></value>\n<value><array><data>\n<value>http://127.0.0.1:4000/</value>\n</data></array></value>\n</data></array></value>\n</param>\n</params>\n</methodResponse>\n";
        let v = parse_response(body).unwrap();
        let a = v.as_array().unwrap();
        assert_eq!(a[0].as_int(), Some(1));
        assert_eq!(
            a[2].as_array().unwrap()[0].as_str(),
            Some("http://127.0.0.1:4000/")
        );
        let fault = response_body(&Value::Int(0)).replace("<params><param>", "<fault>");
        assert!(parse_response(&fault).is_err());
        assert!(parse_response(&fault_body("no")).is_err());
    }

    #[test]
    fn uris_split_into_host_and_port() {
        assert_eq!(
            host_port("http://127.0.0.1:11311/").unwrap(),
            ("127.0.0.1".into(), 11311)
        );
        assert_eq!(host_port("http://robot:40/").unwrap(), ("robot".into(), 40));
        assert!(host_port("robot:40").is_err());
        assert!(host_port("http://robot/").is_err());
    }

    #[test]
    fn http_messages_read_by_length() {
        let raw = b"HTTP/1.0 200 OK\r\nContent-Length: 5\r\n\r\nhelloEXTRA";
        let (first, body) = read_http(&mut &raw[..]).unwrap();
        assert_eq!(first, "HTTP/1.0 200 OK");
        assert_eq!(body, "hello");
        assert!(read_http(&mut &b"HTTP/1.0 200 OK\r\nContent-Length: 9\r\n\r\nab"[..]).is_err());
    }

    proptest! {
        /// No bytes make the parsers panic.
        #[test]
        fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
            let _ = parse_call(&text);
            let _ = parse_response(&text);
            let _ = read_http(&mut text.as_bytes());
        }

        /// Nor do well-formed prefixes of a real call.
        #[test]
        fn cut_calls_are_errors(cut in 0usize..200) {
            let body = call_body("publisherUpdate", &[Value::Str("/a".into()), Value::Array(vec![Value::Int(1)])]);
            let cut = cut.min(body.len());
            if cut < body.len() {
                prop_assert!(parse_call(&body[..cut]).is_err());
            }
        }
    }
}
