//! The bfuse web app: drive the simulated robot from a browser, see live what every behavior
//! primitive proposes, record a demonstration, learn from it, and watch the learned
//! controller drive.
//!
//! [`serve`] answers on one listener: `/` is the page (embedded in the binary: no CDN, works
//! offline), `/map/N.png` the map of world N alone (a pixel per cell, no axes or legend: the
//! page lays it on the world with the map's origin and resolution, so the robot is drawn
//! where it is), `/ws` the WebSocket of one [`Session`] per tab. No other path exists: nothing on disk is served. The session's loop steps the robot
//! at 10 Hz in real time (one simulator step of 0.1 s each tick) and sends its state; the
//! page's messages
//! are checked ([`protocol`]) and a bad one is answered with an error and ignored.
//!
//! With the binary, this crate is the edge: it alone (beside the binary) touches the
//! network, and it writes recordings and learned controllers into the folder it is given
//! (created with the first recording). With [`Options::log`] it says on stderr what happens:
//! each request, each session opened and closed, each recording and each controller learned.

pub mod protocol;
mod session;

pub use session::{Session, World};

use axum::Router;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path as UrlPath, Request, State};
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use protocol::{ClientMessage, ServerMessage};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// The page: HTML, style and script in one file.
const PAGE: &str = include_str!("../assets/index.html");

/// The WebSocket frames a page may send are capped here (beside the message check).
const MAX_FRAME_BYTES: usize = 16 * 1024;

/// How the app runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// Where recordings and learned controllers go.
    pub dir: PathBuf,
    /// Wall time per simulated step: 0.1 s (the simulator's `dt`) is real time; tests step
    /// faster.
    pub tick: Duration,
    /// Whether to log requests, sessions, recordings and learning to stderr, one line each.
    pub log: bool,
}

/// What every connection shares.
struct Shared {
    worlds: &'static [World],
    options: Options,
    next_session: AtomicU64,
}

impl Shared {
    /// One log line, stamped with the UTC time of day.
    fn log(&self, text: &str) {
        if self.options.log {
            let seconds = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs());
            let (h, m, s) = (seconds / 3600 % 24, seconds / 60 % 60, seconds % 60);
            eprintln!("{h:02}:{m:02}:{s:02} {text}");
        }
    }
}

/// Logs every request with the status it got.
async fn log_request(State(shared): State<Arc<Shared>>, request: Request, next: Next) -> Response {
    let (method, path) = (request.method().clone(), request.uri().path().to_string());
    let response = next.run(request).await;
    shared.log(&format!("{method} {path} {}", response.status().as_u16()));
    response
}

/// Serves the app on `listener` until the process ends: worlds from `worlds`, recordings
/// and learned controllers into `options.dir`.
pub async fn serve(
    listener: tokio::net::TcpListener,
    worlds: &'static [World],
    options: Options,
) -> std::io::Result<()> {
    let shared = Arc::new(Shared {
        worlds,
        options,
        next_session: AtomicU64::new(1),
    });
    let app = Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route("/map/{file}", get(map_picture))
        .route("/ws", get(upgrade))
        .fallback(|| async { (StatusCode::NOT_FOUND, "not found") })
        .layer(axum::middleware::from_fn_with_state(
            shared.clone(),
            log_request,
        ))
        .with_state(shared);
    axum::serve(listener, app).await
}

async fn map_picture(
    State(shared): State<Arc<Shared>>,
    UrlPath(file): UrlPath<String>,
) -> Response {
    let world = file
        .strip_suffix(".png")
        .and_then(|n| n.parse::<usize>().ok())
        .and_then(|n| shared.worlds.get(n));
    match world {
        Some(w) => ([(header::CONTENT_TYPE, "image/png")], w.picture.clone()).into_response(),
        None => (StatusCode::NOT_FOUND, "not found").into_response(),
    }
}

async fn upgrade(ws: WebSocketUpgrade, State(shared): State<Arc<Shared>>) -> Response {
    ws.max_message_size(MAX_FRAME_BYTES)
        .max_frame_size(MAX_FRAME_BYTES)
        .on_upgrade(move |socket| connection(socket, shared))
}

async fn send(socket: &mut WebSocket, message: &ServerMessage) -> bool {
    match serde_json::to_string(message) {
        Ok(text) => socket.send(Message::Text(text.into())).await.is_ok(),
        Err(_) => false,
    }
}

/// One tab: its session, stepped at 10 Hz, and its messages.
async fn connection(mut socket: WebSocket, shared: Arc<Shared>) {
    let id = shared.next_session.fetch_add(1, Ordering::Relaxed);
    let mut session = Session::new(shared.worlds, &shared.options.dir, id);
    shared.log(&format!("session {id} opened"));
    let opened = std::time::Instant::now();
    if send(&mut socket, &session.hello()).await && send(&mut socket, &session.recordings()).await {
        talk(&mut socket, &mut session, &shared).await;
    }
    if let Some(file) = session.recording_file() {
        shared.log(&format!("session {id}: {file} closed with the tab"));
    }
    shared.log(&format!(
        "session {id} closed after {:.0} s",
        opened.elapsed().as_secs_f64()
    ));
}

/// The tab's messages and the session's ticks, until the tab goes away.
async fn talk(socket: &mut WebSocket, session: &mut Session<'_>, shared: &Shared) {
    let id = session.id();
    let mut ticker = tokio::time::interval(shared.options.tick);
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        let recording = session.recording_file().map(str::to_string);
        let replies = tokio::select! {
            _ = ticker.tick() => tokio::task::block_in_place(|| session.tick()),
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Text(text))) => match ClientMessage::parse(text.as_str()) {
                    // Learning takes a while: off the async workers' hands.
                    Ok(message) => tokio::task::block_in_place(|| session.handle(message)),
                    Err(e) => vec![ServerMessage::Error { message: e.to_string() }],
                },
                Some(Ok(Message::Binary(_))) => vec![ServerMessage::Error {
                    message: "messages are JSON text".to_string(),
                }],
                Some(Ok(_)) => Vec::new(),
                // Closed or broken: the session ends, closing any recording.
                _ => break,
            },
        };
        log_outcome(shared, id, recording, session, &replies);
        for reply in &replies {
            if !send(socket, reply).await {
                return;
            }
        }
    }
}

/// Logs what a message did: a recording started or finished, a controller learned, a
/// problem answered.
fn log_outcome(
    shared: &Shared,
    id: u64,
    recording_before: Option<String>,
    session: &Session,
    replies: &[ServerMessage],
) {
    match (recording_before, session.recording_file()) {
        (None, Some(file)) => shared.log(&format!("session {id}: recording {file}")),
        (Some(file), None) => shared.log(&format!("session {id}: recorded {file}")),
        _ => {}
    }
    for reply in replies {
        match reply {
            ServerMessage::Learned {
                file, controller, ..
            } => shared.log(&format!("session {id}: learned {controller} from {file}")),
            ServerMessage::Error { message } => {
                shared.log(&format!("session {id}: refused: {message}"))
            }
            _ => {}
        }
    }
}
