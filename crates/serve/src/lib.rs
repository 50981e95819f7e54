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
//!
//! Load is bounded. At most [`Options::max_sessions`] tabs have a session at once (each runs
//! a simulator); one more is refused with the limit and the flag that sets it, as a `503` page
//! on `/` and as an `error` message and a close frame (code 1013, try again later) on `/ws`.
//! A tab that stops reading is dropped: the server pings every quarter of
//! [`Options::patience`], and a tab that sends nothing (not even the pong a browser sends by
//! itself) for that long, or takes that long to take one message, loses its session; each
//! session is its own task, so the others are not held up meanwhile.

pub mod load;
pub mod protocol;
mod session;

pub use session::{Session, World};

use axum::Router;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade, close_code};
use axum::extract::{Path as UrlPath, Request, State};
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use protocol::{ClientMessage, ServerMessage};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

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
    /// The most sessions (tabs) open at once; one more is refused.
    pub max_sessions: usize,
    /// How long a tab may stay silent (no message, no pong) or take to take one message
    /// before its session is dropped.
    pub patience: Duration,
}

/// The flag that sets [`Options::max_sessions`], named in the refusal.
pub const MAX_SESSIONS_FLAG: &str = "--max-sessions";

/// What a tab over the limit is told: the limit and the flag that sets it.
pub fn refusal(max_sessions: usize) -> String {
    format!(
        "bfuse serve is full: {max_sessions} sessions open, the most {MAX_SESSIONS_FLAG} allows; close a tab or restart the server with a larger {MAX_SESSIONS_FLAG}"
    )
}

/// What every connection shares.
struct Shared {
    worlds: &'static [World],
    options: Options,
    next_session: AtomicU64,
    /// One permit per session that may still open.
    sessions: Arc<Semaphore>,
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
        sessions: Arc::new(Semaphore::new(options.max_sessions)),
        options,
        next_session: AtomicU64::new(1),
    });
    let app = Router::new()
        .route("/", get(page))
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

/// The page, or the refusal page when no session could open.
async fn page(State(shared): State<Arc<Shared>>) -> Response {
    if shared.sessions.available_permits() > 0 {
        return Html(PAGE).into_response();
    }
    let text = refusal(shared.options.max_sessions);
    let html =
        format!("<!doctype html><meta charset=\"utf-8\"><title>bfuse: full</title><p>{text}.</p>");
    (StatusCode::SERVICE_UNAVAILABLE, Html(html)).into_response()
}

async fn upgrade(ws: WebSocketUpgrade, State(shared): State<Arc<Shared>>) -> Response {
    let permit = shared.sessions.clone().try_acquire_owned().ok();
    ws.max_message_size(MAX_FRAME_BYTES)
        .max_frame_size(MAX_FRAME_BYTES)
        .on_upgrade(move |socket| async move {
            match permit {
                Some(permit) => connection(socket, shared, permit).await,
                None => refuse(socket, &shared).await,
            }
        })
}

/// A tab over the limit: told why in an `error` message and in the close frame.
async fn refuse(mut socket: WebSocket, shared: &Shared) {
    let message = refusal(shared.options.max_sessions);
    shared.log(&format!("a tab refused: {message}"));
    let error = ServerMessage::Error {
        message: message.clone(),
    };
    let patience = shared.options.patience;
    let told = async {
        if send(&mut socket, &error).await {
            // A close frame's reason holds at most 123 bytes: the limit and the flag fit.
            let reason = format!(
                "full: {} sessions open, the most {MAX_SESSIONS_FLAG} allows",
                shared.options.max_sessions
            );
            let frame = CloseFrame {
                code: close_code::AGAIN,
                reason: reason.into(),
            };
            let _ = socket.send(Message::Close(Some(frame))).await;
        }
    };
    let _ = tokio::time::timeout(patience, told).await;
}

async fn send(socket: &mut WebSocket, message: &ServerMessage) -> bool {
    match serde_json::to_string(message) {
        Ok(text) => socket.send(Message::Text(text.into())).await.is_ok(),
        Err(_) => false,
    }
}

/// One tab: its session, stepped at 10 Hz, and its messages; `_permit` is its place under
/// the limit, given back when the tab goes.
async fn connection(mut socket: WebSocket, shared: Arc<Shared>, _permit: OwnedSemaphorePermit) {
    let id = shared.next_session.fetch_add(1, Ordering::Relaxed);
    let mut session = Session::new(shared.worlds, &shared.options.dir, id);
    shared.log(&format!("session {id} opened"));
    let opened = std::time::Instant::now();
    let patience = shared.options.patience;
    let (hello, recordings) = (session.hello(), session.recordings());
    let greeted = async { send(&mut socket, &hello).await && send(&mut socket, &recordings).await };
    if tokio::time::timeout(patience, greeted).await == Ok(true)
        && let Err(dropped) = talk(&mut socket, &mut session, &shared).await
    {
        shared.log(&format!("session {id} dropped: {dropped}"));
    }
    if let Some(file) = session.recording_file() {
        shared.log(&format!("session {id}: {file} closed with the tab"));
    }
    shared.log(&format!(
        "session {id} closed after {:.0} s",
        opened.elapsed().as_secs_f64()
    ));
}

/// Why a tab lost its session while still connected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
enum Dropped {
    /// Nothing came from it for the patience.
    #[error("the tab sent nothing, not even a pong, for {0:?}")]
    Silent(Duration),
    /// A message took the patience to go out: it does not read.
    #[error("the tab took no message for {0:?}")]
    NotReading(Duration),
}

/// The tab's messages and the session's ticks, until the tab goes away (`Ok`) or is dropped
/// for not keeping up (`Err`).
async fn talk(
    socket: &mut WebSocket,
    session: &mut Session<'_>,
    shared: &Shared,
) -> Result<(), Dropped> {
    let id = session.id();
    let patience = shared.options.patience;
    let mut ticker = tokio::time::interval(shared.options.tick);
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut pinger = tokio::time::interval(patience / 4);
    pinger.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut heard = Instant::now();
    loop {
        let recording = session.recording_file().map(str::to_string);
        let replies = tokio::select! {
            _ = ticker.tick() => tokio::task::block_in_place(|| session.tick()),
            _ = pinger.tick() => {
                if heard.elapsed() >= patience {
                    return Err(Dropped::Silent(patience));
                }
                match tokio::time::timeout(patience, socket.send(Message::Ping(Default::default()))).await {
                    Ok(Ok(())) => Vec::new(),
                    Ok(Err(_)) => return Ok(()),
                    Err(_) => return Err(Dropped::NotReading(patience)),
                }
            }
            incoming = socket.recv() => { heard = Instant::now(); match incoming {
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
                _ => return Ok(()),
            }},
        };
        log_outcome(shared, id, recording, session, &replies);
        for reply in &replies {
            match tokio::time::timeout(patience, send(socket, reply)).await {
                Ok(true) => {}
                Ok(false) => return Ok(()),
                Err(_) => return Err(Dropped::NotReading(patience)),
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
