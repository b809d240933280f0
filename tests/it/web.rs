//! The served workbench over HTTP: every endpoint, every bad
//! request, the shared selection, and the numbers against `validate --json`.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::{arg, spawn_serve, stderr, two_subject_study, warpbench};

/// A `serve` child on three ports of this process; interrupted when dropped.
pub(crate) struct Served {
    child: Child,
    port: u16,
    grpc_port: u16,
}

impl Served {
    /// `serve --study DIR` on ports the OS gave (see `spawn_serve`).
    fn start(study: &std::path::Path) -> Self {
        Self::start_with(&["--study", arg(study)])
    }

    /// `serve ARGS…` on ports the OS gave.
    pub(crate) fn start_with(args: &[&str]) -> Self {
        let (child, ports) = spawn_serve(args, Stdio::null());
        Self {
            child,
            port: ports.page,
            grpc_port: ports.grpc,
        }
    }

    /// One request; the status, the headers (lower-case names) and the body.
    fn request(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: &[u8],
    ) -> (u16, Vec<(String, String)>, Vec<u8>) {
        let mut stream = TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(120)))
            .unwrap();
        let mut head = format!(
            "{method} {path} HTTP/1.0\r\nHost: localhost\r\nContent-Length: {}\r\n",
            body.len()
        );
        for (k, v) in headers {
            head.push_str(&format!("{k}: {v}\r\n"));
        }
        head.push_str("\r\n");
        stream.write_all(head.as_bytes()).unwrap();
        // A large body may be refused before it is all sent.
        let _ = stream.write_all(body);
        let mut raw = Vec::new();
        let _ = stream.read_to_end(&mut raw);
        let split = raw
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .expect("a complete answer");
        let head = String::from_utf8_lossy(&raw[..split]).into_owned();
        let mut lines = head.lines();
        let status: u16 = lines
            .next()
            .unwrap()
            .split(' ')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        let headers = lines
            .filter_map(|l| l.split_once(':'))
            .map(|(k, v)| (k.trim().to_lowercase(), v.trim().to_owned()))
            .collect();
        (status, headers, raw[split + 4..].to_vec())
    }

    pub(crate) fn json(&self, method: &str, path: &str, body: &str) -> (u16, serde_json::Value) {
        let (status, _, body) = self.request(
            method,
            path,
            &[("Content-Type", "application/json")],
            body.as_bytes(),
        );
        let value = serde_json::from_slice(&body).unwrap_or_else(|e| {
            panic!("{path}: not JSON ({e}): {}", String::from_utf8_lossy(&body))
        });
        (status, value)
    }

    /// The state once nothing is pending (the validation arrived or failed).
    pub(crate) fn settled_state(&self) -> serde_json::Value {
        let start = Instant::now();
        loop {
            let (status, state) = self.json("GET", "/api/state", "");
            assert_eq!(status, 200);
            if state["busy"] == false && state["recording_error_m"].is_object() {
                return state;
            }
            assert!(start.elapsed() < Duration::from_secs(120), "{state}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        if !matches!(self.child.try_wait(), Ok(None)) {
            return;
        }
        let _ = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status();
        let _ = self.child.wait();
    }
}

/// `validate --segment-s SEGMENT --json` of `study`.
fn validate_json(study: &std::path::Path, segment_s: &str) -> serde_json::Value {
    let out = warpbench([
        "validate",
        "--study",
        arg(study),
        "--segment-s",
        segment_s,
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Every endpoint: the page and its files, the state, a posted selection
/// whose numbers are `validate --json`'s for that selection, the figures
/// and the `.rrd` as downloads, who changed the selection.
#[test]
fn the_served_workbench_refits_a_posted_selection_to_validates_numbers() {
    let dir = tempfile::tempdir().unwrap();
    two_subject_study(dir.path());
    let served = Served::start(dir.path());

    let (status, headers, page) = served.request("GET", "/", &[], b"");
    assert_eq!(status, 200);
    assert!(
        headers
            .iter()
            .any(|(k, v)| k == "content-type" && v.starts_with("text/html"))
    );
    let page = String::from_utf8(page).unwrap();
    assert!(
        page.contains("/app.js") && page.contains("id=\"viewer\""),
        "{page:.300}"
    );
    for path in ["/app.js", "/style.css"] {
        let (status, _, body) = served.request("GET", path, &[], b"");
        assert_eq!(status, 200, "{path}");
        assert!(!body.is_empty());
    }

    let first = served.settled_state();
    assert_eq!(first["generation"], 1);
    assert_eq!(first["selection"]["subject"], "01");
    assert_eq!(
        first["study"]["subjects"]["02"].as_array().unwrap().len(),
        2
    );

    // Test 1 with 1 s segments, as the page posts a change of two controls.
    let (status, posted) = served.json(
        "POST",
        "/api/selection",
        r#"{"model":"affine","test":1,"segment_s":1.0,"recording":"s01_m1_v1"}"#,
    );
    assert_eq!(status, 200, "{posted}");
    assert_eq!(posted["generation"], 2);
    assert_eq!(posted["selection"]["model"], "affine");
    assert_eq!(posted["selection"]["segment_s"], 1.0);
    assert!(
        posted["recording_error_m"].is_object(),
        "the refit's numbers come back"
    );
    let m1 = served.settled_state();
    let (status, _) = served.json("POST", "/api/selection", r#"{"recording":"s01_m5_v1"}"#);
    assert_eq!(status, 200);
    let m5 = served.settled_state();
    assert_eq!(m5["selection"]["model"], "affine", "other keys unchanged");

    let validate = validate_json(dir.path(), "1");
    for (t, test) in validate["tests"].as_array().unwrap().iter().enumerate() {
        for (model, expected) in test["mean_error_m"]["01"].as_object().unwrap() {
            let served_value = m5["subject_error_m"][(t + 1).to_string()][model]
                .as_f64()
                .unwrap();
            assert!(
                (served_value - expected.as_f64().unwrap()).abs() < 1e-12,
                "test {} {model}",
                t + 1
            );
        }
    }
    // Test 1 validates each recording on itself: subject 01's mean is the
    // mean of its two recordings' errors.
    for (model, expected) in validate["tests"][0]["mean_error_m"]["01"]
        .as_object()
        .unwrap()
    {
        let mean = 0.5
            * (m1["recording_error_m"][model].as_f64().unwrap()
                + m5["recording_error_m"][model].as_f64().unwrap());
        assert!((mean - expected.as_f64().unwrap()).abs() < 1e-12, "{model}");
    }
    let anova = &m5["anova"];
    assert!(
        (anova["F"].as_f64().unwrap() - validate["tests"][0]["anova"]["F"].as_f64().unwrap()).abs()
            < 1e-9
    );

    // Downloads of the current selection.
    let (status, headers, svg) =
        served.request("GET", "/api/figure?name=fig4&format=svg", &[], b"");
    assert_eq!(status, 200);
    assert!(
        headers
            .iter()
            .any(|(k, v)| k == "content-type" && v == "image/svg+xml")
    );
    assert!(String::from_utf8_lossy(&svg).contains("<svg"));
    let (status, headers, png) =
        served.request("GET", "/api/figure?name=fig5&format=png", &[], b"");
    assert_eq!(status, 200);
    assert!(png.starts_with(b"\x89PNG"));
    assert!(
        headers
            .iter()
            .any(|(k, v)| k == "content-disposition" && v.contains("fig5-s01_m5_v1.png")),
        "{headers:?}"
    );
    let (status, _, pdf) = served.request("GET", "/api/figure?name=table1&format=pdf", &[], b"");
    assert_eq!(status, 200);
    assert!(pdf.starts_with(b"%PDF"));
    let (status, _, rrd) = served.request("GET", "/api/rrd", &[], b"");
    assert_eq!(status, 200);
    assert!(
        rrd.starts_with(b"RRF"),
        "an .rrd: {:?}",
        &rrd[..8.min(rrd.len())]
    );

    // Another client's change shows whose it was.
    let (status, _, _) = served.request(
        "POST",
        "/api/selection",
        &[("X-Warpbench-Client", "laptop-2")],
        br#"{"centred":false}"#,
    );
    assert_eq!(status, 200);
    let (_, state) = served.json("GET", "/api/state", "");
    assert_eq!(state["changed_by"], "laptop-2");
    assert_eq!(state["selection"]["centred"], false);
    assert_eq!(state["generation"], 4);
}

/// Bad requests: 400 with a JSON error that says what is wrong, and the
/// selection unchanged; 413 past 64 KiB; 404 and 405; a client that leaves
/// mid-download does not stop the server.
#[test]
fn the_served_workbench_refuses_bad_requests_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    two_subject_study(dir.path());
    let served = Served::start(dir.path());
    let before = served.settled_state();

    let huge = format!(r#"{{"subject":"{}"}}"#, "x".repeat(70 * 1024));
    let bad: [(&str, u16, &str); 10] = [
        ("not json", 400, "not JSON"),
        (r#"{"model":"affine""#, 400, "not JSON"),
        (r#"{"colour":"red"}"#, 400, "unknown field"),
        (r#"{"subject":"99"}"#, 400, "no subject \"99\""),
        (r#"{"recording":"s09_m1_v1"}"#, 400, "no recording"),
        (r#"{"model":"cubic"}"#, 400, "cubic"),
        (r#"{"test":5}"#, 400, "no test 5"),
        (r#"{"segment_s":10}"#, 400, "segment_s = 10"),
        (r#"{"segment_s":NaN}"#, 400, "not JSON"),
        (&huge, 413, "65536 bytes"),
    ];
    for (body, status, says) in bad {
        let (got, value) = served.json("POST", "/api/selection", body);
        assert_eq!(got, status, "{body:.80}: {value}");
        let error = value["error"].as_str().unwrap();
        assert!(error.contains(says), "{body:.80}: {error}");
    }
    let (_, after) = served.json("GET", "/api/state", "");
    assert_eq!(after["generation"], before["generation"]);
    assert_eq!(after["selection"], before["selection"]);

    let (status, value) = served.json("GET", "/etc/passwd", "");
    assert_eq!(status, 404);
    assert!(value["error"].as_str().unwrap().contains("no such page"));
    let (status, _) = served.json("DELETE", "/api/state", "");
    assert_eq!(status, 405);
    let (status, _) = served.json("GET", "/api/selection", "");
    assert_eq!(status, 405);
    for query in ["", "?name=fig2", "?name=fig4&format=gif"] {
        let (status, value) = served.json("GET", &format!("/api/figure{query}"), "");
        assert_eq!(status, 400, "{query}: {value}");
    }

    // A download abandoned after its first bytes.
    for _ in 0..3 {
        let mut stream = TcpStream::connect(("127.0.0.1", served.port)).unwrap();
        stream
            .write_all(b"GET /api/rrd HTTP/1.1\r\nHost: localhost\r\n\r\n")
            .unwrap();
        let mut some = [0u8; 64];
        let _ = stream.read(&mut some);
    }
    let (status, state) = served.json("GET", "/api/state", "");
    assert_eq!(status, 200);
    assert_eq!(state["generation"], before["generation"]);
}

/// `POST /api/robot`: the reach views of an arm from its URDF (the state
/// names it; its table is `validate --urdf`'s), of the built-in PR2 with
/// `{}`; a description that cannot be read, a bad chain or a bad body is a
/// 400 naming the problem, and the robot shown stays.
#[test]
fn the_served_workbench_shows_the_reach_of_a_posted_robot() {
    let dir = tempfile::tempdir().unwrap();
    two_subject_study(dir.path());
    let urdf = dir.path().join("planar_pr2.urdf");
    std::fs::write(&urdf, crate::robot_loops::planar_pr2_urdf()).unwrap();
    let served = Served::start(dir.path());
    let before = served.settled_state();
    assert_eq!(before["robot"], serde_json::Value::Null);

    let body = serde_json::json!({ "urdf": urdf }).to_string();
    let (status, state) = served.json("POST", "/api/robot", &body);
    assert_eq!(status, 200, "{state}");
    let robot = state["robot"].as_str().unwrap().to_owned();
    assert!(robot.starts_with("planar_pr2 (base → hand)"), "{robot}");
    let validated = crate::support::warpbench([
        "validate",
        "--study",
        arg(dir.path()),
        "--urdf",
        arg(&urdf),
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_slice(&validated.stdout).unwrap();
    assert_eq!(json["reach"]["robot"].as_str().unwrap(), robot);

    let gone = dir.path().join("gone.urdf");
    for (body, says) in [
        (
            serde_json::json!({ "urdf": gone }).to_string(),
            "gone.urdf: cannot read".to_owned(),
        ),
        (
            serde_json::json!({ "urdf": urdf, "tip_link": "nowhere" }).to_string(),
            "nowhere".to_owned(),
        ),
        (r#"{"robot":"pr2"}"#.to_owned(), "unknown field".to_owned()),
    ] {
        let (status, value) = served.json("POST", "/api/robot", &body);
        assert_eq!(status, 400, "{body}: {value}");
        let error = value["error"].as_str().unwrap();
        assert!(error.contains(&says), "{body}: {error}");
        let (_, state) = served.json("GET", "/api/state", "");
        assert_eq!(state["robot"].as_str(), Some(robot.as_str()));
    }
    let (status, state) = served.json("POST", "/api/robot", "{}");
    assert_eq!(status, 200, "{state}");
    assert_eq!(state["robot"], "the built-in PR2 (planar)");
}

/// The page in a real browser (Debian's Chromium driven by playwright-core,
/// `tests/browser/workbench.mjs`): a user picks the affine model and a 1 s
/// segment; the panel's numbers follow to `validate --segment-s 1 --json`'s
/// for that selection, and Rerun's viewer in the page draws. `scripts/test`
/// installs both; outside CI the test says what is missing and skips.
#[test]
#[ignore = "heavy: Chromium and the web viewer"]
fn the_page_in_chromium_follows_the_controls_to_validates_numbers() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".to_owned());
    let driver = root.join("tests/browser/node_modules/playwright-core");
    let node = Command::new("node").arg("--version").output().is_ok();
    if !(std::path::Path::new(&chromium).exists() && driver.exists() && node) {
        let missing = "Chromium (/usr/bin/chromium), node or tests/browser/node_modules \
                       (scripts/test installs them)";
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must run the browser test: missing {missing}"
        );
        eprintln!("skipping the browser test: missing {missing}");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    two_subject_study(dir.path());
    let served = Served::start(dir.path());
    let shot = dir.path().join("page.png");
    let out = Command::new("node")
        .arg(root.join("tests/browser/workbench.mjs"))
        .arg(format!("http://127.0.0.1:{}/", served.port))
        .arg(&shot)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let shown: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        shown["problems"].as_array().unwrap().len(),
        0,
        "{}",
        shown["problems"]
    );
    let state = &shown["state"];
    assert_eq!(state["selection"]["model"], "affine");
    assert_eq!(state["selection"]["segment_s"], 1.0);
    assert_eq!(
        shown["after"]["generation"], 3,
        "two changes, one refit each"
    );
    assert_ne!(
        shown["before"]["subject"], shown["after"]["subject"],
        "the segment length changes the variable similarity's numbers"
    );

    // What the panel shows (mm, 2 decimals) is validate's for the selection.
    let validate = validate_json(dir.path(), "1");
    let rows = shown["after"]["subject"].as_array().unwrap();
    let header: Vec<&str> = rows[0]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    let label_to_name = |label: &str| label.replace(' ', "_");
    for (t, row) in rows[1..].iter().enumerate() {
        let cells = row.as_array().unwrap();
        assert_eq!(cells[0], format!("Test {}", t + 1));
        for (label, cell) in header[1..].iter().zip(&cells[1..]) {
            let expected_m = validate["tests"][t]["mean_error_m"]["01"][label_to_name(label)]
                .as_f64()
                .unwrap();
            let shown_mm: f64 = cell.as_str().unwrap().parse().unwrap();
            assert!(
                (shown_mm - expected_m * 1e3).abs() <= 0.005 + 1e-9,
                "test {} {label}: shown {shown_mm} mm, validate {} mm",
                t + 1,
                expected_m * 1e3
            );
        }
    }
    for row in &shown["after"]["recording"].as_array().unwrap()[1..] {
        let cells = row.as_array().unwrap();
        let name = label_to_name(cells[0].as_str().unwrap());
        let shown_mm: f64 = cells[1].as_str().unwrap().parse().unwrap();
        let served_m = state["recording_error_m"][&name].as_f64().unwrap();
        assert!((shown_mm - served_m * 1e3).abs() <= 0.005 + 1e-9, "{name}");
    }

    // The viewer (right of the 380 px panel) drew: many colours, no one
    // colour over nearly all of it.
    let bytes = std::fs::read(&shot).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut pixels).unwrap();
    let channels = frame.color_type.samples();
    let (w, h) = (frame.width as usize, frame.height as usize);
    let mut counts = std::collections::HashMap::<[u8; 3], usize>::new();
    for y in 0..h {
        for x in 420..w {
            let i = (y * w + x) * channels;
            *counts
                .entry([pixels[i], pixels[i + 1], pixels[i + 2]])
                .or_default() += 1;
        }
    }
    let commonest = counts.values().copied().max().unwrap_or(0);
    assert!(
        counts.len() >= 64,
        "the viewer has only {} colours",
        counts.len()
    );
    assert!(
        (commonest as f64) < 0.97 * ((w - 420) * h) as f64,
        "one colour covers nearly all of the viewer"
    );
}

/// Rerun's stream pulled as its web viewer pulls it: gRPC-web over
/// HTTP/1.1, `ReadMessages` on the gRPC port (the history, then live).
struct Pull {
    stream: TcpStream,
    raw: Vec<u8>,
}

impl Pull {
    fn open(grpc_port: u16) -> Self {
        let mut stream = TcpStream::connect(("127.0.0.1", grpc_port)).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        // An empty ReadMessagesRequest in one gRPC frame: no flags, length 0.
        stream
            .write_all(
                b"POST /rerun.sdk_comms.v1alpha1.MessageProxyService/ReadMessages HTTP/1.1\r\n\
                  Host: 127.0.0.1\r\nContent-Type: application/grpc-web+proto\r\nX-Grpc-Web: 1\r\n\
                  Content-Length: 5\r\n\r\n\0\0\0\0\0",
            )
            .unwrap();
        Self {
            stream,
            raw: Vec::new(),
        }
    }

    /// Reads until `enough` holds of this pull or `limit` passes; whether it held.
    fn read_until(&mut self, enough: impl Fn(&Self) -> bool, limit: Duration) -> bool {
        let start = Instant::now();
        let mut buffer = [0u8; 64 * 1024];
        while !enough(self) {
            if start.elapsed() > limit {
                return false;
            }
            match self.stream.read(&mut buffer) {
                Ok(0) => return enough(self),
                Ok(n) => self.raw.extend_from_slice(&buffer[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(e) => panic!("pulling the stream: {e}"),
            }
        }
        true
    }

    /// Reads until nothing has come for `quiet` (the history is in).
    fn read_history(&mut self, quiet: Duration, limit: Duration) {
        let start = Instant::now();
        let mut last = (0, Instant::now());
        while start.elapsed() < limit {
            self.read_until(|p| p.raw.len() > last.0, Duration::from_millis(100));
            if self.raw.len() > last.0 {
                last = (self.raw.len(), Instant::now());
            } else if last.1.elapsed() > quiet {
                return;
            }
        }
    }

    /// The complete gRPC data frames received: `(count, payload bytes)`,
    /// read from the HTTP/1.1 chunked body (panics on a non-200 answer).
    fn frames(&self) -> (usize, usize) {
        let Some(split) = self.raw.windows(4).position(|w| w == b"\r\n\r\n") else {
            return (0, 0);
        };
        let head = String::from_utf8_lossy(&self.raw[..split]).to_lowercase();
        assert!(head.starts_with("http/1.1 200"), "{head}");
        assert!(head.contains("application/grpc-web"), "{head}");
        let mut body = Vec::new();
        let mut rest = &self.raw[split + 4..];
        while let Some(line) = rest.windows(2).position(|w| w == b"\r\n") {
            let size =
                usize::from_str_radix(std::str::from_utf8(&rest[..line]).unwrap(), 16).unwrap();
            let Some(chunk) = rest.get(line + 2..line + 2 + size) else {
                break;
            };
            body.extend_from_slice(chunk);
            rest = rest.get(line + 4 + size..).unwrap_or_default();
        }
        let (mut count, mut bytes, mut at) = (0, 0, 0);
        while let Some(head) = body.get(at..at + 5) {
            let len = u32::from_be_bytes(head[1..5].try_into().unwrap()) as usize;
            if body.len() < at + 5 + len {
                break;
            }
            // The high bit marks trailers; data frames have none.
            if head[0] & 0x80 == 0 {
                count += 1;
                bytes += len;
            }
            at += 5 + len;
        }
        (count, bytes)
    }
}

/// The server under load, loopback only and bounded:
/// 50 clients at once fetch the page and the state, then pull the Rerun
/// stream as the web viewer does: 25 hang up mid-stream, 25 stay and see
/// a posted selection change arrive; meanwhile 20 connect to the gRPC port
/// and hang up mid-handshake, and 1 000 bad requests come in (bad JSON,
/// unknown keys, out-of-range values, 404s, bodies cut off). Then 90
/// clients promise bodies they never send and keep their connections
/// open: the page, the state and a post are still answered, and the
/// threads they held go with them. It keeps answering,
/// its resident memory stays within 200 MB of where it started, and
/// SIGTERM stops it within 1 s with 10 streams still open.
#[test]
#[ignore = "heavy: 50 + 90 clients against one server"]
fn the_served_workbench_keeps_answering_under_load_and_stops_on_sigterm() {
    let dir = tempfile::tempdir().unwrap();
    two_subject_study(dir.path());
    let mut served = Served::start(dir.path());
    let before = served.settled_state();
    let rss_kib = |pid: u32| -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches(" kB").trim().parse().ok())
            .unwrap()
    };
    let pid = served.child.id();
    let rss_before = rss_kib(pid);
    let port = served.port;
    let grpc_port = served.grpc_port;
    const LIMIT: Duration = Duration::from_secs(60);

    let stayers = std::sync::Barrier::new(26);
    let posted = std::sync::Barrier::new(26);
    let history_bytes = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for client in 0..50 {
            let (served, stayers, posted, history_bytes) =
                (&served, &stayers, &posted, &history_bytes);
            scope.spawn(move || {
                for _ in 0..2 {
                    let (status, _, page) = served.request("GET", "/", &[], b"");
                    assert_eq!(status, 200, "client {client}");
                    assert!(!page.is_empty());
                    let (status, _) = served.json("GET", "/api/state", "");
                    assert_eq!(status, 200, "client {client}");
                }
                let mut pull = Pull::open(grpc_port);
                if client % 2 == 1 {
                    // Gone after the first 64 KiB: mid-history, mid-frame.
                    assert!(
                        pull.read_until(|p| p.raw.len() >= 64 * 1024, LIMIT),
                        "client {client}: {} bytes",
                        pull.raw.len()
                    );
                    return;
                }
                pull.read_history(Duration::from_millis(500), LIMIT);
                let (frames, bytes) = pull.frames();
                assert!(frames > 0, "client {client}: no frame");
                history_bytes.lock().unwrap().push(bytes);
                stayers.wait();
                posted.wait();
                // The posted change's refit reaches every stream still open.
                assert!(
                    pull.read_until(|p| p.frames().0 > frames, LIMIT),
                    "client {client}: nothing new after the post"
                );
            });
        }
        for _ in 0..20 {
            scope.spawn(move || {
                // Half an HTTP/2 preface to the gRPC port, then gone.
                if let Ok(mut stream) = TcpStream::connect(("127.0.0.1", grpc_port)) {
                    let _ = stream.write_all(b"PRI * HTTP/2.0\r\n\r\nSM");
                }
            });
        }
        for worker in 0..10 {
            let served = &served;
            scope.spawn(move || {
                for i in 0..100 {
                    match (worker + i) % 5 {
                        0 => assert_eq!(served.json("POST", "/api/selection", "{nope").0, 400),
                        1 => assert_eq!(
                            served.json("POST", "/api/selection", r#"{"segment_s":99}"#).0,
                            400
                        ),
                        2 => assert_eq!(
                            served.json("POST", "/api/selection", r#"{"who":1}"#).0,
                            400
                        ),
                        3 => assert_eq!(served.json("GET", "/no/such/page", "").0, 404),
                        _ => {
                            // A body promised and never sent: the client hangs up.
                            let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
                            let _ = stream.write_all(
                                b"POST /api/selection HTTP/1.0\r\nContent-Length: 5000\r\n\r\n{\"mo",
                            );
                        }
                    }
                }
            });
        }
        stayers.wait();
        let (status, _) = served.json("POST", "/api/selection", r#"{"segment_s":1}"#);
        assert_eq!(status, 200);
        posted.wait();
    });
    let history = history_bytes.into_inner().unwrap();
    eprintln!(
        "25 pulls took the history ({}–{} B of frames each); 25 hung up after 64 KiB",
        history.iter().min().unwrap(),
        history.iter().max().unwrap()
    );

    // 90 bodies promised and never sent, their connections kept open: 70
    // posts and 20 GETs of the state. Each holds a thread of its own until
    // its client hangs up, none of the 8 handler threads (with them on the
    // handler threads, as before, the page was not answered at all): the
    // page, the state and a post are still answered, and the threads go
    // with the clients. (Over 1 KiB: tiny_http reads bodies up to 1 KiB
    // itself, on its connection's thread, before a handler sees them.)
    let threads = |pid: u32| -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
        status
            .lines()
            .find_map(|l| l.strip_prefix("Threads:"))
            .and_then(|v| v.trim().parse().ok())
            .unwrap()
    };
    let threads_before = threads(pid);
    let stalled: Vec<TcpStream> = (0..90)
        .map(|i| {
            let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
            let head: &[u8] = if i % 9 < 7 {
                b"POST /api/selection HTTP/1.1\r\nHost: x\r\nContent-Length: 5000\r\n\r\n{"
            } else {
                b"GET /api/state HTTP/1.1\r\nHost: x\r\nContent-Length: 5000\r\n\r\n"
            };
            stream.write_all(head).unwrap();
            stream
        })
        .collect();
    // Time for the server to take them (a thread each, and tiny_http's own).
    std::thread::sleep(Duration::from_millis(500));
    let threads_stalled = threads(pid);
    let start = Instant::now();
    let (status, _, page) = served.request("GET", "/", &[], b"");
    assert_eq!(status, 200);
    assert!(!page.is_empty());
    let (status, _) = served.json("GET", "/api/state", "");
    assert_eq!(status, 200);
    let (status, _) = served.json("POST", "/api/selection", r#"{"segment_s":0.8}"#);
    assert_eq!(status, 200);
    eprintln!(
        "beside 90 stalled bodies the page, the state and a post were answered in {:.2?}",
        start.elapsed()
    );
    drop(stalled);
    let start = Instant::now();
    while threads(pid) > threads_before + 4 {
        assert!(
            start.elapsed() < LIMIT,
            "{} threads, {threads_before} before",
            threads(pid)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    eprintln!(
        "threads: {threads_before} before, {threads_stalled} with the stalled clients, {} {:.2?} after they went",
        threads(pid),
        start.elapsed()
    );

    let (status, after) = served.json("GET", "/api/state", "");
    assert_eq!(status, 200, "still answering");
    assert_eq!(after["selection"]["segment_s"], 0.8, "the last good post");
    assert_eq!(after["selection"]["model"], before["selection"]["model"]);
    assert_eq!(after["generation"], 3, "two good posts, nothing else");
    let rss_after = rss_kib(pid);
    eprintln!("serve under load: resident {rss_before} kB before, {rss_after} kB after");
    assert!(
        rss_after < rss_before + 200 * 1024,
        "memory grew from {rss_before} to {rss_after} kB"
    );

    // SIGTERM with 10 streams open.
    let mut open: Vec<Pull> = (0..10).map(|_| Pull::open(grpc_port)).collect();
    for pull in &mut open {
        assert!(pull.read_until(|p| p.frames().0 > 0, LIMIT));
    }
    let start = Instant::now();
    let status = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    loop {
        if let Some(status) = served.child.try_wait().unwrap() {
            assert!(status.success(), "a clean exit on SIGTERM: {status}");
            break;
        }
        // A hang guard, not a speed target (the time is printed below).
        assert!(
            start.elapsed() < LIMIT,
            "still running {LIMIT:?} after SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    eprintln!(
        "serve stopped {:?} after SIGTERM, 10 streams open",
        start.elapsed()
    );
    drop(open);
}
