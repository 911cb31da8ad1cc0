//! `poppet serve` as a process: it prints its address, answers over a real socket, binds to
//! the loopback address by default and warns loudly when told to bind elsewhere.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};

struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn start(args: &[&str]) -> (Server, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_poppet"))
        .arg("serve")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let addr = line
        .split("http://")
        .nth(1)
        .and_then(|s| s.split('/').next())
        .unwrap_or_default()
        .to_string();
    (Server(child), addr, line)
}

fn http(addr: &str, req: &str) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.write_all(req.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out
}

#[test]
fn serves_on_loopback_by_default_and_answers() {
    let (_server, addr, line) = start(&["--port", "0"]);
    assert!(addr.starts_with("127.0.0.1:"), "{line}");
    let page = http(
        &addr,
        "GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
    );
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");
    assert!(page.contains("poppet explorer"));
    let body = r#"{"q": 2, "delta": 10, "t_end": 50}"#;
    let req = format!(
        "POST /api/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let resp = http(&addr, &req);
    assert!(resp.starts_with("HTTP/1.1 200"), "{resp}");
    assert!(resp.contains("impacting-periodic-1"));
}

#[test]
fn binding_beyond_loopback_is_said_loudly() {
    let (mut server, addr, _) = start(&["--port", "0", "--bind", "0.0.0.0"]);
    assert!(addr.starts_with("0.0.0.0:"));
    let _ = server.0.kill();
    let mut err = String::new();
    server
        .0
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(
        err.contains("WARNING") && err.contains("no authentication"),
        "{err}"
    );
}

#[test]
fn bad_server_flags_are_clear_errors() {
    for args in [
        vec!["--workers", "0"],
        vec!["--time-limit", "-1"],
        vec!["--bind", "not-an-address"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_poppet"))
            .arg("serve")
            .args(&args)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?}");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    }
}
