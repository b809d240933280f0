//! The served workbench's HTTP side: the page (`assets/web/`, compiled in)
//! and the API — `GET /api/state`, `POST /api/selection`,
//! `GET /api/figure?name=…&format=…`, `GET /api/rrd`. No endpoint takes a
//! path; bodies are capped at [`MAX_BODY_BYTES`]; every error is JSON
//! `{"error":"…"}` with its status; a handler never panics on a request.

use std::io::Read as _;
use std::net::SocketAddr;
use std::sync::Arc;

use tiny_http::{Header, Method, Request, Response, StatusCode};

use super::WebWorkbench;
use super::selection::SelectionPatch;
use super::state::State;
use crate::viz::figures::{self, FigureName, Format};

/// The largest request body taken, bytes.
pub const MAX_BODY_BYTES: usize = 64 * 1024;
/// Threads answering requests (a download or a post waiting for its refit
/// holds one). A request whose body may keep it waiting on its client gets
/// a thread of its own instead (`may_wait_on_client`): tiny_http sets no
/// socket timeouts and takes none (a listener's SO_RCVTIMEO would also time
/// out its accept loop, which then stops), so a client that promises a body
/// and keeps its connection open holds that thread until it sends or hangs
/// up, as it holds the connection's own thread in tiny_http.
pub const HANDLER_THREADS: usize = 8;

/// The page and its two companions, compiled in.
const INDEX_HTML: &str = include_str!("../../assets/web/index.html");
const APP_JS: &str = include_str!("../../assets/web/app.js");
const STYLE_CSS: &str = include_str!("../../assets/web/style.css");

/// Where the page finds Rerun's web viewer and the data, by port (the
/// host is the one the browser reached the page on).
#[derive(Clone, Copy, Debug)]
pub struct ViewerPorts {
    pub viewer: u16,
    pub grpc: u16,
}

/// The HTTP server; stops (its threads end) when dropped.
pub struct WebServer {
    server: Arc<tiny_http::Server>,
    threads: Vec<std::thread::JoinHandle<()>>,
    pub address: SocketAddr,
}

/// Why the page's server could not start.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The address could not be bound.
    #[error("cannot listen: {0}")]
    Bind(Box<dyn std::error::Error + Send + Sync>),
    #[error("not an IP address")]
    NotIp,
    #[error("cannot start a handler thread: {0}")]
    Thread(std::io::Error),
}

impl WebServer {
    /// Binds `address` and answers on [`HANDLER_THREADS`] threads (and
    /// requests with large bodies on threads of their own).
    pub fn start(
        address: SocketAddr,
        workbench: Arc<WebWorkbench>,
        ports: ViewerPorts,
    ) -> Result<Self, ServeError> {
        let server = Arc::new(tiny_http::Server::http(address).map_err(ServeError::Bind)?);
        let address = server.server_addr().to_ip().ok_or(ServeError::NotIp)?;
        let threads = (0..HANDLER_THREADS)
            .map(|i| {
                let (server, workbench) = (server.clone(), workbench.clone());
                std::thread::Builder::new()
                    .name(format!("warpbench-http-{i}"))
                    .spawn(move || {
                        while let Ok(request) = server.recv() {
                            if may_wait_on_client(&request) {
                                spawn_handler(request, &workbench, ports);
                            } else {
                                handle(request, &workbench, ports);
                            }
                        }
                    })
                    .map_err(ServeError::Thread)
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            server,
            threads,
            address,
        })
    }
}

impl Drop for WebServer {
    fn drop(&mut self) {
        for _ in &self.threads {
            self.server.unblock();
        }
        for thread in self.threads.drain(..) {
            let _ = thread.join();
        }
    }
}

type Reply = Response<std::io::Cursor<Vec<u8>>>;

/// `reply` with the header `name: value` (left off if not a valid header).
fn with(reply: Reply, name: &str, value: &str) -> Reply {
    match Header::from_bytes(name.as_bytes(), value.as_bytes()) {
        Ok(h) => reply.with_header(h),
        Err(()) => reply,
    }
}

fn bytes(status: u16, content_type: &str, body: Vec<u8>) -> Reply {
    let reply = Response::from_data(body).with_status_code(StatusCode(status));
    let reply = with(reply, "Content-Type", content_type);
    let reply = with(reply, "Cache-Control", "no-store");
    with(reply, "X-Content-Type-Options", "nosniff")
}

fn json(status: u16, value: &impl serde::Serialize) -> Reply {
    let body = serde_json::to_vec(value)
        .unwrap_or_else(|e| format!("{{\"error\":\"encoding the answer: {e}\"}}").into_bytes());
    bytes(status, "application/json", body)
}

fn error(status: u16, message: impl Into<String>) -> Reply {
    json(status, &serde_json::json!({ "error": message.into() }))
}

/// The query's value of `key` (percent-decoded; names and formats are plain).
fn query<'a>(url: &'a str, key: &str) -> Option<&'a str> {
    let (_, query) = url.split_once('?')?;
    query
        .split('&')
        .filter_map(|pair| pair.split_once('='))
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v)
}

/// Whether answering `request` may wait on its client: a body over 1 KiB
/// or a chunked one. tiny_http reads bodies up to 1 KiB itself, on the
/// connection's own thread, before a handler sees the request; a larger
/// one is read as the handler reads it, and whatever is left of it is
/// read to its end when the request is dropped, even after the answer.
fn may_wait_on_client(request: &Request) -> bool {
    match request.body_length() {
        Some(n) => n > 1024,
        None => request
            .headers()
            .iter()
            .any(|h| h.field.equiv("Transfer-Encoding")),
    }
}

/// `request` answered on a thread of its own (see [`may_wait_on_client`]).
fn spawn_handler(request: Request, workbench: &Arc<WebWorkbench>, ports: ViewerPorts) {
    let workbench = workbench.clone();
    let spawned = std::thread::Builder::new()
        .name("warpbench-http-body".to_owned())
        .spawn(move || handle(request, &workbench, ports));
    // The request went down with the closure (tiny_http answers 500).
    if let Err(e) = spawned {
        eprintln!("warpbench serve: no thread for a request with a body: {e}");
    }
}

fn handle(mut request: Request, workbench: &WebWorkbench, ports: ViewerPorts) {
    let url = request.url().to_owned();
    let path = url.split('?').next().unwrap_or("").to_owned();
    let method = request.method().clone();
    let client = request
        .headers()
        .iter()
        .find(|h| h.field.equiv("X-Warpbench-Client"))
        .map(|h| h.value.as_str().chars().take(64).collect::<String>());
    let reply = match (&method, path.as_str()) {
        (Method::Get, "/") => bytes(200, "text/html; charset=utf-8", INDEX_HTML.into()),
        (Method::Get, "/app.js") => bytes(200, "text/javascript; charset=utf-8", APP_JS.into()),
        (Method::Get, "/style.css") => bytes(200, "text/css; charset=utf-8", STYLE_CSS.into()),
        (Method::Get, "/api/state") => state_reply(workbench, ports),
        (Method::Post, "/api/selection") => match read_body(&mut request) {
            Ok(body) => post_selection(workbench, &body, client, ports),
            Err(reply) => reply,
        },
        (Method::Post, "/api/robot") => match read_body(&mut request) {
            Ok(body) => post_robot(workbench, &body, ports),
            Err(reply) => reply,
        },
        (Method::Get, "/api/figure") => figure_reply(workbench, &url),
        (Method::Get, "/api/rrd") => rrd_reply(workbench),
        (_, "/" | "/app.js" | "/style.css" | "/api/state" | "/api/figure" | "/api/rrd") => {
            error(405, format!("{method} is not allowed on {path}"))
        }
        (_, "/api/selection" | "/api/robot") => {
            error(405, format!("{method} is not allowed on {path}: POST"))
        }
        _ => error(404, format!("no such page: {path}")),
    };
    // A client gone mid-answer is its own business; the server goes on.
    let _ = request.respond(reply);
}

/// The body, or 413 past [`MAX_BODY_BYTES`].
fn read_body(request: &mut Request) -> Result<Vec<u8>, Reply> {
    if request.body_length().is_some_and(|n| n > MAX_BODY_BYTES) {
        return Err(error(
            413,
            format!("the body is over {MAX_BODY_BYTES} bytes"),
        ));
    }
    let mut body = Vec::new();
    let read = request
        .as_reader()
        .take(MAX_BODY_BYTES as u64 + 1)
        .read_to_end(&mut body);
    match read {
        Err(e) => Err(error(400, format!("reading the body: {e}"))),
        Ok(_) if body.len() > MAX_BODY_BYTES => Err(error(
            413,
            format!("the body is over {MAX_BODY_BYTES} bytes"),
        )),
        Ok(_) => Ok(body),
    }
}

#[derive(serde::Serialize)]
struct StateReply {
    #[serde(flatten)]
    state: State,
    viewer_port: u16,
    grpc_port: u16,
}

/// The state as JSON, serialised once per change of it (many clients poll).
fn state_reply(workbench: &WebWorkbench, ports: ViewerPorts) -> Reply {
    let mut s = workbench.lock();
    let answer = match &s.state_answer {
        Some((version, answer)) if *version == s.version => answer.clone(),
        _ => {
            let reply = StateReply {
                state: State::of(&s),
                viewer_port: ports.viewer,
                grpc_port: ports.grpc,
            };
            let answer = std::sync::Arc::new(serde_json::to_vec(&reply).unwrap_or_else(|e| {
                format!("{{\"error\":\"encoding the state: {e}\"}}").into_bytes()
            }));
            s.state_answer = Some((s.version, answer.clone()));
            answer
        }
    };
    drop(s);
    bytes(200, "application/json", answer.to_vec())
}

fn post_selection(
    workbench: &WebWorkbench,
    body: &[u8],
    client: Option<String>,
    ports: ViewerPorts,
) -> Reply {
    let patch = match SelectionPatch::parse(body) {
        Ok(patch) => patch,
        Err(e) => return error(400, e.to_string()),
    };
    match workbench.post(&patch, client) {
        Ok(s) => state_json(s, ports),
        Err(e) => error(400, e.to_string()),
    }
}

/// The state under `s` as the posts answer it (200).
fn state_json(s: std::sync::MutexGuard<'_, crate::web::Shared>, ports: ViewerPorts) -> Reply {
    let state = State::of(&s);
    drop(s);
    json(
        200,
        &StateReply {
            state,
            viewer_port: ports.viewer,
            grpc_port: ports.grpc,
        },
    )
}

/// `POST /api/robot`'s body: the description on the server's disk and the
/// chain's ends; no `urdf`: the built-in PR2.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotPost {
    urdf: Option<std::path::PathBuf>,
    #[serde(default)]
    base_link: Option<String>,
    #[serde(default)]
    tip_link: Option<String>,
}

/// The reach views of the posted robot; the state, or a 400 naming the
/// file and the problem (the views stay as they were).
fn post_robot(workbench: &WebWorkbench, body: &[u8], ports: ViewerPorts) -> Reply {
    let posted: RobotPost = match serde_json::from_slice(body) {
        Ok(posted) => posted,
        Err(e) => {
            return error(
                400,
                format!(
                    "the robot: {e} (send {{\"urdf\": \"path/to/robot.urdf\"}}, or {{}} for the built-in PR2)"
                ),
            );
        }
    };
    let chain = match &posted.urdf {
        None => None,
        Some(urdf) => {
            let spec = crate::robot::urdf::ChainSpec {
                base_link: posted.base_link.clone().filter(|l| !l.is_empty()),
                tip_link: posted.tip_link.clone().filter(|l| !l.is_empty()),
                ..Default::default()
            };
            match crate::io::urdf::load_chain(urdf, &spec) {
                Ok(chain) => Some(chain),
                Err(e) => return error(400, e.to_string()),
            }
        }
    };
    match workbench.set_robot(chain) {
        Ok(_) => state_json(workbench.lock(), ports),
        Err(e) => error(400, e),
    }
}

/// `name` (`table1`, `fig1`, `fig3`–`fig11`) in `format` (`svg`, `pdf`,
/// `png`) of the current selection, as a download.
fn figure_reply(workbench: &WebWorkbench, url: &str) -> Reply {
    let Some(name) = query(url, "name") else {
        return error(400, format!("name=…: one of {}", figures::valid_names()));
    };
    let figure = match FigureName::parse(name) {
        Ok(figure) => figure,
        Err(e) => return error(400, e.to_string()),
    };
    let format = match query(url, "format").unwrap_or("svg") {
        "svg" => Format::Svg,
        "pdf" => Format::Pdf,
        "png" => Format::Png,
        other => return error(400, format!("format={other}: svg, pdf or png")),
    };
    let Some(refit) = workbench.lock().refit.clone() else {
        return error(503, "nothing fitted yet: the study is still loading");
    };
    let drawn =
        crate::live::figure_export::draw_for_refit(&refit, figure).and_then(|(stem, drawn)| {
            figures::encode(&drawn.svg, format, figures::export::DEFAULT_DPI)
                .map(|bytes| (stem, bytes))
        });
    match drawn {
        Ok((stem, body)) => {
            let content_type = match format {
                Format::Svg => "image/svg+xml",
                Format::Pdf => "application/pdf",
                Format::Png => "image/png",
            };
            // Subject ids come from file names: only safe characters in the header.
            let stem: String = stem
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                        c
                    } else {
                        '_'
                    }
                })
                .collect();
            let file = format!("{stem}.{}", format.extension());
            with(
                bytes(200, content_type, body),
                "Content-Disposition",
                &format!("inline; filename=\"{file}\""),
            )
        }
        Err(e) => error(400, format!("{}: {e}", figure.label())),
    }
}

/// The study as `warpbench log` writes it, for the current trim and segment length.
fn rrd_reply(workbench: &WebWorkbench) -> Reply {
    let Some(refit) = workbench.lock().refit.clone() else {
        return error(503, "nothing fitted yet: the study is still loading");
    };
    match crate::live::views::study_rrd_of(&refit) {
        Ok(body) => with(
            bytes(200, "application/octet-stream", body),
            "Content-Disposition",
            "attachment; filename=\"warpbench-study.rrd\"",
        ),
        Err(e) => error(500, format!("writing the .rrd: {e}")),
    }
}
