//! A hostile I++ DME peer for the tests (std only): a proxy between a client and a CMM
//! server that forwards both ways line by line, logs what the client sends, and injects one
//! kind of fault into the replies of chosen `PtMeas` commands (an emergency-stop event, a
//! wild point, a doubled data line, a flood, garbage, silence).

use std::io::{BufRead as _, BufReader, Write as _};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};

/// What the proxy does to the replies of the chosen `PtMeas` commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// `E0000 ! Error(3, 0500, "HealthCheck", "Emergency Stop")` after the `&`.
    EmergencyStop,
    /// An unsolicited error of severity 2 after the `&`.
    ErrorEvent,
    /// The data line's X moved by 586 mm.
    WildPoint,
    /// The data line sent twice.
    DoubledData,
    /// `X(nan)` in the data line.
    NotFinite,
    /// The data line's Y moved by 1.5 mm: near its target, off the plate's face.
    OffPlane,
    /// The data line sent this many times, and the `%` never.
    Flood(usize),
    /// `TAG # X(1, ` instead of the data line.
    Malformed,
    /// The `%` with another transaction's tag.
    OtherTag,
    /// A data line of 70,000 characters.
    Overlong,
    /// A NUL byte in the data line.
    Nul,
    /// A 0xFF byte in the data line.
    ByteFf,
    /// Nothing more of this transaction.
    Silent,
    /// The data line, then nothing (no `%`).
    Trickle,
}

/// The proxy: what the client sent, line by line.
pub struct Proxy {
    pub address: String,
    sent: Arc<Mutex<Vec<String>>>,
}

impl Proxy {
    pub fn sent(&self) -> Vec<String> {
        self.sent.lock().unwrap().clone()
    }
}

/// A proxy in front of `upstream` that injects `fault` into the replies of the `PtMeas`
/// commands numbered `touches` (1-based, in the order sent).
pub fn proxy(upstream: &str, fault: Fault, touches: &[usize]) -> Proxy {
    let touches = touches.to_vec();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let sent = Arc::new(Mutex::new(Vec::new()));
    let upstream = upstream.to_string();
    let log = sent.clone();
    std::thread::spawn(move || {
        let Ok((client, _)) = listener.accept() else {
            return;
        };
        let server = TcpStream::connect(&upstream).unwrap();
        let faulty: Arc<Mutex<Vec<String>>> = Arc::default();
        // Client to server: every line forwarded and logged; the tags of the chosen PtMeas
        // commands noted for the other direction.
        {
            let (mut to_server, from_client) =
                (server.try_clone().unwrap(), client.try_clone().unwrap());
            let faulty = faulty.clone();
            std::thread::spawn(move || {
                let mut pt_meas = 0;
                let mut r = BufReader::new(from_client);
                let mut line = Vec::new();
                while r.read_until(b'\n', &mut line).is_ok_and(|n| n > 0) {
                    let text = String::from_utf8_lossy(&line).trim_end().to_string();
                    if text.contains("PtMeas(") {
                        pt_meas += 1;
                        if touches.contains(&pt_meas) {
                            faulty.lock().unwrap().push(text[..5].to_string());
                        }
                    }
                    log.lock().unwrap().push(text);
                    if to_server.write_all(&line).is_err() {
                        return;
                    }
                    line.clear();
                }
            });
        }
        // Server to client: the chosen transactions' replies changed.
        let mut to_client = client;
        let mut r = BufReader::new(server);
        let mut line = Vec::new();
        let mut silenced: Option<String> = None;
        while r.read_until(b'\n', &mut line).is_ok_and(|n| n > 0) {
            let text = String::from_utf8_lossy(&line).trim_end().to_string();
            let tag = text.get(..5).unwrap_or("").to_string();
            let kind = text.get(6..7).unwrap_or("");
            let out: Vec<u8> = if silenced.as_deref() == Some(tag.as_str()) {
                Vec::new()
            } else if faulty.lock().unwrap().contains(&tag) {
                match inject(fault, &tag, kind, &text, &line) {
                    Injected::Bytes(b) => b,
                    Injected::Silence(b) => {
                        silenced = Some(tag.clone());
                        b
                    }
                    Injected::Flood(data, n) => {
                        silenced = Some(tag.clone());
                        let block = data.repeat(10_000);
                        let mut left = n;
                        while left > 0 {
                            let k = left.min(10_000);
                            if to_client.write_all(&block[..k * data.len()]).is_err() {
                                return;
                            }
                            left -= k;
                        }
                        Vec::new()
                    }
                }
            } else {
                line.clone()
            };
            if to_client.write_all(&out).is_err() {
                return;
            }
            line.clear();
        }
    });
    Proxy { address, sent }
}

enum Injected {
    Bytes(Vec<u8>),
    /// These bytes, then nothing more of the transaction.
    Silence(Vec<u8>),
    /// This line `n` times, then nothing more.
    Flood(Vec<u8>, usize),
}

fn inject(fault: Fault, tag: &str, kind: &str, text: &str, line: &[u8]) -> Injected {
    let event = |sev: u8, code: &str, text: &str| {
        format!("E0000 ! Error({sev}, {code}, \"HealthCheck\", \"{text}\")\r\n").into_bytes()
    };
    let data = kind == "#";
    let same = || Injected::Bytes(line.to_vec());
    match fault {
        Fault::EmergencyStop if kind == "&" => {
            Injected::Bytes([line.to_vec(), event(3, "0500", "Emergency Stop")].concat())
        }
        Fault::ErrorEvent if kind == "&" => {
            Injected::Bytes([line.to_vec(), event(2, "0006", "Collision")].concat())
        }
        Fault::WildPoint if data => Injected::Bytes(with(text, "X(", |x| format!("{}", x + 586.0))),
        Fault::OffPlane if data => Injected::Bytes(with(text, "Y(", |y| format!("{}", y + 1.5))),
        Fault::DoubledData if data => Injected::Bytes(line.repeat(2)),
        Fault::NotFinite if data => Injected::Bytes(with(text, "X(", |_| "nan".into())),
        Fault::Flood(n) if data => Injected::Flood(line.to_vec(), n),
        Fault::Malformed if data => Injected::Silence(format!("{tag} # X(1, \r\n").into_bytes()),
        Fault::OtherTag if kind == "%" => Injected::Bytes(
            format!(
                "{:05} %\r\n",
                (tag.parse::<u32>().unwrap_or(1) + 7) % 99_999
            )
            .into_bytes(),
        ),
        Fault::Overlong if data => Injected::Silence(
            [
                format!("{tag} # X(").into_bytes(),
                vec![b'1'; 70_000],
                b")\r\n".to_vec(),
            ]
            .concat(),
        ),
        Fault::Nul if data => Injected::Silence(format!("{tag} # X(1\0)\r\n").into_bytes()),
        Fault::ByteFf if data => Injected::Silence(
            [
                format!("{tag} # X(1").into_bytes(),
                vec![0xFF],
                b")\r\n".to_vec(),
            ]
            .concat(),
        ),
        Fault::Silent if kind == "&" => Injected::Silence(Vec::new()),
        Fault::Trickle if data => Injected::Silence(line.to_vec()),
        _ => same(),
    }
}

/// `text` with the number in its `key` (`X(`, `Y(`) replaced by `f(value)`, as a line.
fn with(text: &str, key: &str, f: impl Fn(f64) -> String) -> Vec<u8> {
    let start = text.find(key).unwrap() + key.len();
    let end = start + text[start..].find(')').unwrap();
    let v: f64 = text[start..end].trim().parse().unwrap();
    format!("{}{}{}\r\n", &text[..start], f(v), &text[end..]).into_bytes()
}
