//! The web app over a real socket: the page and the map are served and nothing else; a tab
//! drives, records, learns and watches its controller; the person takes over from it and
//! hands back, the correction is recorded and learned from again; bad messages are refused;
//! tabs keep their recordings apart; a tab closed mid-recording leaves a readable file; a
//! tab over the session limit is refused with the limit and the flag; a tab that stops
//! reading is dropped while the others drive on.

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::Message;

type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// Every wait is bounded: a broken server fails the test instead of hanging it.
const PATIENCE: Duration = Duration::from_secs(60);

fn worlds() -> &'static [serve::World] {
    static WORLDS: std::sync::OnceLock<Vec<serve::World>> = std::sync::OnceLock::new();
    WORLDS.get_or_init(|| {
        // The office twice, under two names: enough to switch worlds.
        ["office", "office-2"]
            .into_iter()
            .map(|name| {
                let mut world = world::World::builtin("office").unwrap();
                world.name = name.to_string();
                let geometry = world::Geometry::new(&world.map, true);
                serve::World::new(world, geometry).unwrap()
            })
            .collect()
    })
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bfuse-serve-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Starts a server (stepping every 2 ms) and returns its address.
async fn start(dir: &Path) -> std::net::SocketAddr {
    start_with(dir, 8, Duration::from_secs(30)).await
}

/// Starts a server (stepping every 2 ms) holding at most `max_sessions`, dropping a tab silent
/// for `patience`, and returns its address.
async fn start_with(dir: &Path, max_sessions: usize, patience: Duration) -> std::net::SocketAddr {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let options = serve::Options {
        dir: dir.to_path_buf(),
        tick: Duration::from_millis(2),
        log: false,
        max_sessions,
        patience,
    };
    tokio::spawn(serve::serve(listener, worlds(), options));
    address
}

async fn connect(address: std::net::SocketAddr) -> Socket {
    let (socket, _) = tokio_tungstenite::connect_async(format!("ws://{address}/ws"))
        .await
        .unwrap();
    socket
}

async fn send(socket: &mut Socket, message: Value) {
    socket
        .send(Message::text(message.to_string()))
        .await
        .unwrap();
}

/// The next message of `kind`, skipping others.
async fn next_of(socket: &mut Socket, kind: &str) -> Value {
    tokio::time::timeout(PATIENCE, async {
        loop {
            let frame = socket.next().await.expect("connection open").unwrap();
            if let Message::Text(text) = frame {
                let value: Value = serde_json::from_str(text.as_str()).unwrap();
                if value["type"] == kind {
                    return value;
                }
            }
        }
    })
    .await
    .unwrap_or_else(|_| panic!("no {kind} message"))
}

/// Drives with the axes for `states` steps once the server has taken them (states still
/// queued from before are skipped), and returns the state after them.
async fn drive(socket: &mut Socket, forward: f64, turn: f64, states: usize) -> Value {
    send(
        socket,
        json!({"type": "drive", "forward": forward, "turn": turn}),
    )
    .await;
    let mut first = next_of(socket, "state").await;
    while first["axes"] != json!([forward, turn]) {
        first = next_of(socket, "state").await;
    }
    let mut last = first;
    for _ in 1..states {
        last = next_of(socket, "state").await;
    }
    last
}

async fn http_get(address: std::net::SocketAddr, path: &str) -> String {
    let mut stream = tokio::net::TcpStream::connect(address).await.unwrap();
    let request = format!("GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    stream.write_all(request.as_bytes()).await.unwrap();
    let mut response = Vec::new();
    stream.read_to_end(&mut response).await.unwrap();
    String::from_utf8_lossy(&response).into_owned()
}

/// The body of a GET, as bytes.
async fn http_body(address: std::net::SocketAddr, path: &str) -> Vec<u8> {
    let mut stream = tokio::net::TcpStream::connect(address).await.unwrap();
    let request = format!("GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    stream.write_all(request.as_bytes()).await.unwrap();
    let mut response = Vec::new();
    stream.read_to_end(&mut response).await.unwrap();
    let body = response.windows(4).position(|w| w == b"\r\n\r\n").unwrap() + 4;
    response.split_off(body)
}

fn distance(a: &Value, b: &Value) -> f64 {
    let (ax, ay) = (
        a["pose"][0].as_f64().unwrap(),
        a["pose"][1].as_f64().unwrap(),
    );
    let (bx, by) = (
        b["pose"][0].as_f64().unwrap(),
        b["pose"][1].as_f64().unwrap(),
    );
    (ax - bx).hypot(ay - by)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_and_the_map_are_served_and_no_other_path() {
    let address = start(&scratch("static")).await;
    let page = http_get(address, "/").await;
    assert!(
        page.starts_with("HTTP/1.1 200") && page.contains("<canvas"),
        "{page:.200}"
    );
    let map = http_get(address, "/map/0.png").await;
    assert!(map.contains("image/png"), "{map:.200}");
    for path in [
        "/../Cargo.toml",
        "/map/2.png",
        "/map/..%2F..%2FCargo.toml",
        "/assets/index.html",
        "/etc/passwd",
    ] {
        let response = http_get(address, path).await;
        assert!(
            response.starts_with("HTTP/1.1 404"),
            "{path}: {response:.200}"
        );
    }
}

/// Regression: the map picture once held the axes, tick labels and scale bar (733 × 740
/// pixels for 680 × 680 cells), and the page stretched all of it over the world, drawing the
/// robot 2.3 m from where it was. The image is the map alone, a pixel per cell, with the
/// map's own origin and resolution in `hello`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_map_image_is_the_map_alone_a_pixel_per_cell_placed_by_hello() {
    let address = start(&scratch("image")).await;
    let mut tab = connect(address).await;
    let hello = next_of(&mut tab, "hello").await;
    let map = &worlds()[0].map;
    let png = http_body(address, hello["map_url"].as_str().unwrap()).await;
    let side = |at: usize| u32::from_be_bytes(png[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(&png[12..16], b"IHDR");
    assert_eq!((side(16), side(20)), (map.width, map.height));
    let meta = &map.meta;
    assert_eq!(hello["resolution"], json!(meta.resolution));
    assert_eq!(hello["origin"], json!(meta.origin));
    assert_eq!(
        hello["size"],
        json!([
            map.width as f64 * meta.resolution,
            map.height as f64 * meta.resolution
        ])
    );
    let names = hello["primitives"].as_array().unwrap();
    assert_eq!(names.len(), 14);
    assert_eq!(
        names[2],
        json!({"name": "AOS_L", "description": "attract open space, left"})
    );
}

/// The next state that satisfies `wanted`, within `states` states.
async fn state_where(socket: &mut Socket, states: usize, wanted: impl Fn(&Value) -> bool) -> Value {
    for _ in 0..states {
        let state = next_of(socket, "state").await;
        if wanted(&state) {
            return state;
        }
    }
    panic!("no such state within {states} states");
}

/// Records a demonstration along the south corridor (weaving a little so that turns are seen
/// too) and learns from it with least squares; returns the first state, the last recorded
/// one, the recording's name and the `learned` message.
async fn demonstrate_and_learn(tab: &mut Socket, dir: &Path) -> (Value, Value, String, Value) {
    let first = next_of(tab, "state").await;
    send(tab, json!({"type": "record", "on": true})).await;
    let mut last = first.clone();
    for (turn, states) in [(0.0, 40), (0.15, 15), (-0.15, 30), (0.15, 15), (0.0, 40)] {
        last = drive(tab, 1.0, turn, states).await;
    }
    send(tab, json!({"type": "record", "on": false})).await;
    let listed = next_of(tab, "recordings").await;
    let file = listed["files"][0].as_str().unwrap().to_string();
    assert!(dir.join(&file).exists());
    send(
        tab,
        json!({"type": "learn", "file": file, "types": "ROF,AOS,AO", "estimator": "ls"}),
    )
    .await;
    let learned = next_of(tab, "learned").await;
    (first, last, file, learned)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tab_drives_records_learns_and_watches_its_controller() {
    let dir = scratch("flow");
    let address = start(&dir).await;
    let mut tab = connect(address).await;
    let hello = next_of(&mut tab, "hello").await;
    assert_eq!(hello["worlds"], json!(["office", "office-2"]));
    let first = next_of(&mut tab, "state").await;
    assert_eq!(first["primitives"].as_array().unwrap().len(), 14);
    assert_eq!(first["bac"].as_str().unwrap().len(), 14);
    assert_eq!(first["driving"], "person");
    // A person drives alone: no weights, no fusion.
    assert_eq!(first["fusion"], Value::Null, "{first}");
    assert!(
        first["primitives"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p["weight"].is_null()),
        "{first}"
    );

    let (_, last, _, learned) = demonstrate_and_learn(&mut tab, &dir).await;
    assert_eq!(last["stalled"], false, "{last}");
    assert!(last["recording"].as_u64().unwrap() >= 130, "{last}");
    assert!(distance(&first, &last) > 5.0, "the robot moved: {last}");
    assert_eq!(learned["traces"].as_array().unwrap().len(), 1, "{learned}");
    let controller = learned["controller"].as_str().unwrap();
    let bytes = std::fs::read(dir.join(controller)).unwrap();
    behaviors::parse_controller(&bytes).expect("a valid controller file");

    send(&mut tab, json!({"type": "run"})).await;
    // States queued before the run (the person's) are skipped: a loaded machine leaves some.
    let mut start = next_of(&mut tab, "state").await;
    while start["mode"] != "controller" {
        start = next_of(&mut tab, "state").await;
    }
    assert_eq!(start["driving"], "controller", "{start}");
    let end = drive(&mut tab, 0.0, 0.0, 100).await;
    assert_eq!(end["mode"], "controller");
    assert_eq!(end["correction"], Value::Null, "nobody took over: {end}");
    // While the controller drives, the page hears its weights: every active primitive of its
    // types (ROF, AOS, AO) has the weight in force, the others none, and where they came from.
    let in_use = behaviors::PrimitiveSet::parse_types("ROF,AOS,AO").unwrap();
    for p in end["primitives"].as_array().unwrap() {
        let primitive = behaviors::Primitive::ALL
            .into_iter()
            .find(|q| q.name() == p["name"])
            .unwrap();
        let weighed = p["active"] == true && in_use.contains(primitive);
        assert_eq!(p["weight"].is_number(), weighed, "{p}");
    }
    let fusion = &end["fusion"];
    assert!(
        ["own", "fallback", "untrained"].contains(&fusion["weights_from"].as_str().unwrap()),
        "{fusion}"
    );
    assert_eq!(
        fusion["fallback_bac"].is_string(),
        fusion["weights_from"] == "fallback",
        "{fusion}"
    );
    assert!(
        distance(&start, &end) > 2.0,
        "the learned controller drove: {end}"
    );
    // Stopped, the person drives again (states queued before the stop still say controller).
    send(&mut tab, json!({"type": "stop"})).await;
    while next_of(&mut tab, "state").await["mode"] != "teleop" {}
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_person_takes_over_hands_back_and_the_correction_is_learned_again() {
    let dir = scratch("correct");
    let address = start(&dir).await;
    let mut tab = connect(address).await;
    next_of(&mut tab, "hello").await;
    let (_, _, demo, _) = demonstrate_and_learn(&mut tab, &dir).await;
    send(&mut tab, json!({"type": "learn_again"})).await;
    let refused = next_of(&mut tab, "error").await;
    assert!(
        refused["message"]
            .as_str()
            .unwrap()
            .contains("no corrections"),
        "{refused}"
    );

    send(&mut tab, json!({"type": "run"})).await;
    state_where(&mut tab, 1000, |s| s["driving"] == "controller").await;
    // The controller drives a while (the lead-in), then the person steers.
    drive(&mut tab, 0.0, 0.0, 20).await;
    let taken = drive(&mut tab, 1.0, 0.2, 20).await;
    assert_eq!(
        (taken["mode"].as_str(), taken["driving"].as_str()),
        (Some("controller"), Some("person")),
        "{taken}"
    );
    // Lead-in, then the takeover's steps.
    assert!(taken["correction"].as_u64().unwrap() >= 25, "{taken}");
    // Let go: about a second of steps later the controller drives again.
    let released = drive(&mut tab, 0.0, 0.0, 1).await;
    assert_eq!(released["driving"], "person", "not yet: {released}");
    let mut waited = 1;
    let mut state = released;
    while state["driving"] == "person" {
        state = next_of(&mut tab, "state").await;
        waited += 1;
        assert!(waited <= 12, "no hand-back after {waited} steps: {state}");
    }
    assert!(waited >= 10, "handed back after {waited} steps");
    let handed_back = state["correction"].as_u64().unwrap();
    // Not recorded while the controller drives on.
    let later = drive(&mut tab, 0.0, 0.0, 10).await;
    assert_eq!(later["correction"].as_u64(), Some(handed_back), "{later}");

    send(&mut tab, json!({"type": "learn_again"})).await;
    let learned = next_of(&mut tab, "learned").await;
    let traces = learned["traces"].as_array().unwrap();
    assert_eq!(traces.len(), 2, "{learned}");
    let correction = "correction-1-1.mcap";
    assert!(
        traces[1].as_str().unwrap().starts_with(correction),
        "{learned}"
    );
    assert!(dir.join(learned["controller"].as_str().unwrap()).exists());

    // The correction reads back with its takeover events and pools with the demonstration.
    let read = |file: &str| {
        let bytes = std::fs::read(dir.join(file)).unwrap();
        trace::read_trace(&bytes, &trace::ReadOptions::default()).unwrap()
    };
    let fixed = read(correction);
    assert!(!fixed.truncated);
    assert_eq!(fixed.steps.len() as u64, handed_back);
    let switches: Vec<(bool, String)> = fixed
        .events
        .iter()
        .filter_map(|e| Some((trace::takeover::takeover_switch(&e.json)?, e.json.clone())))
        .collect();
    assert_eq!(switches.len(), 2, "{switches:?}");
    assert!(
        switches[0].0 && switches[0].1.contains("\"by\": \"person\""),
        "{switches:?}"
    );
    assert!(!switches[1].0, "{switches:?}");
    let config = learn::DataConfig {
        primitives: behaviors::PrimitiveSet::parse_types("ROF,AOS,AO").unwrap(),
        primitive_config: behaviors::PrimitiveConfig::default(),
        heading_map: robot::HeadingMap::for_limits(&sim::RobotParams::default().limits),
        sensed_goals: false,
    };
    let pooled = learn::pool(
        &[read(&demo).demonstration(), fixed.demonstration()],
        &config,
    )
    .unwrap();
    let share = pooled.traces[1];
    // Ten steps of lead-in and the hand-back step are the controller's.
    assert_eq!(share.lead_in, 11, "{share:?}");
    assert!(
        share.steps + share.idle + share.lead_in == fixed.steps.len(),
        "{share:?}"
    );
    assert!(share.steps >= 20, "{share:?}");

    // The new controller drives on, its correction trace closed.
    let after = drive(&mut tab, 0.0, 0.0, 10).await;
    assert_eq!(
        (after["mode"].as_str(), after["driving"].as_str()),
        (Some("controller"), Some("controller")),
        "{after}"
    );
    assert_eq!(after["correction"], Value::Null, "{after}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_messages_are_answered_with_an_error_and_ignored() {
    let address = start(&scratch("bad")).await;
    let mut tab = connect(address).await;
    next_of(&mut tab, "hello").await;
    for (text, says) in [
        ("{not json".to_string(), "bad message"),
        (json!({"type": "teleport"}).to_string(), "bad message"),
        (
            json!({"type": "drive", "forward": 5, "turn": 0}).to_string(),
            "forward",
        ),
        (
            json!({"type": "world", "name": "nowhere"}).to_string(),
            "no world",
        ),
        (
            json!({"type": "learn", "file": "../../etc/passwd", "types": "", "estimator": "pf"})
                .to_string(),
            "no recording",
        ),
        (json!({"type": "run"}).to_string(), "nothing learned"),
        (
            format!(r#"{{"type":"world","name":"{}"}}"#, "x".repeat(5000)),
            "at most",
        ),
    ] {
        tab.send(Message::text(text.clone())).await.unwrap();
        let error = next_of(&mut tab, "error").await;
        assert!(
            error["message"].as_str().unwrap().contains(says),
            "{text:.60}: {error}"
        );
    }
    // Still alive: it switches worlds and drives.
    send(&mut tab, json!({"type": "world", "name": "office-2"})).await;
    let hello = next_of(&mut tab, "hello").await;
    assert_eq!(
        (hello["world"].as_str(), hello["map_url"].as_str()),
        (Some("office-2"), Some("/map/1.png"))
    );
    let before = next_of(&mut tab, "state").await;
    let after = drive(&mut tab, 1.0, 0.0, 40).await;
    assert!(distance(&before, &after) > 1.0, "{before} {after}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tabs_keep_their_recordings_apart_and_a_closed_tab_leaves_a_readable_file() {
    let dir = scratch("tabs");
    let address = start(&dir).await;
    let (mut a, mut b) = (connect(address).await, connect(address).await);
    for tab in [&mut a, &mut b] {
        next_of(tab, "hello").await;
        send(tab, json!({"type": "record", "on": true})).await;
    }
    drive(&mut a, 1.0, 0.0, 30).await;
    drive(&mut b, 0.5, 0.2, 50).await;
    // Tab a closes mid-recording, without a word.
    drop(a);
    send(&mut b, json!({"type": "record", "on": false})).await;
    let listed = next_of(&mut b, "recordings").await;
    let files: Vec<&str> = listed["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    // Both files exist under different names; a's is closed by the time it is read (poll).
    let read = |name: &str| {
        let bytes = std::fs::read(dir.join(name)).ok()?;
        trace::read_trace(&bytes, &trace::ReadOptions::default()).ok()
    };
    let deadline = std::time::Instant::now() + PATIENCE;
    let names: Vec<String> = loop {
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.ends_with(".mcap"))
            .collect();
        names.sort();
        if names.len() == 2 && names.iter().all(|n| read(n).is_some_and(|t| !t.truncated)) {
            break names;
        }
        assert!(std::time::Instant::now() < deadline, "files: {names:?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert!(
        files.iter().all(|f| names.iter().any(|n| n == f)),
        "{files:?} {names:?}"
    );
    let steps: Vec<usize> = names.iter().map(|n| read(n).unwrap().steps.len()).collect();
    assert!(steps.iter().all(|&s| s >= 25), "{steps:?}");
    assert_ne!(names[0], names[1]);
}

/// The frames a tab over the limit gets: the error's text and the close frame's code and
/// reason; `None` if it got a session (a hello) instead.
async fn refusal(address: std::net::SocketAddr) -> Option<(String, u16, String)> {
    let mut tab = connect(address).await;
    let mut error = None;
    tokio::time::timeout(PATIENCE, async {
        loop {
            match tab.next().await {
                Some(Ok(Message::Text(text))) => {
                    let value: Value = serde_json::from_str(text.as_str()).unwrap();
                    match value["type"].as_str() {
                        Some("hello") => return None,
                        Some("error") => error = value["message"].as_str().map(str::to_string),
                        _ => {}
                    }
                }
                Some(Ok(Message::Close(Some(frame)))) => {
                    let error = error.clone().expect("an error message before the close");
                    return Some((error, u16::from(frame.code), frame.reason.to_string()));
                }
                other => panic!("neither a hello nor a refusal: {other:?}"),
            }
        }
    })
    .await
    .expect("a hello or a refusal")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tab_over_the_session_limit_is_refused_with_the_limit_and_the_flag() {
    let address = start_with(&scratch("limit"), 2, Duration::from_secs(30)).await;
    let mut first = connect(address).await;
    next_of(&mut first, "hello").await;
    let mut second = connect(address).await;
    next_of(&mut second, "hello").await;
    let (error, code, reason) = refusal(address).await.expect("the third tab refused");
    assert!(
        error.contains("2 sessions open") && error.contains("--max-sessions"),
        "{error}"
    );
    // 1013: try again later.
    assert_eq!(code, 1013);
    assert!(
        reason.contains("2 sessions") && reason.contains("--max-sessions"),
        "{reason}"
    );
    let page = http_get(address, "/").await;
    assert!(page.starts_with("HTTP/1.1 503"), "{page}");
    assert!(page.contains("2 sessions open") && page.contains("--max-sessions"));
    // A tab closed gives its place back.
    first.close(None).await.unwrap();
    let admitted = tokio::time::timeout(PATIENCE, async {
        while refusal(address).await.is_some() {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await;
    assert!(
        admitted.is_ok(),
        "the closed tab's place was not given back"
    );
    // The probe that was admitted is a session too until the server sees it close: the page
    // is served again once its place is back as well.
    let served = tokio::time::timeout(PATIENCE, async {
        while !http_get(address, "/").await.starts_with("HTTP/1.1 200") {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await;
    assert!(
        served.is_ok(),
        "the page was not served again under the limit"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tab_that_stops_reading_is_dropped_and_the_others_drive_on() {
    let address = start_with(&scratch("stalled"), 2, Duration::from_millis(500)).await;
    let mut driving = connect(address).await;
    next_of(&mut driving, "hello").await;
    // The stalled tab reads its hello, then nothing more: no state, no ping answered.
    let mut stalled = connect(address).await;
    next_of(&mut stalled, "hello").await;
    let before = drive(&mut driving, 1.0, 0.0, 1).await;
    // While it stalls the other tab keeps driving, and once it is dropped its place is free.
    let mut states = 0;
    let admitted = tokio::time::timeout(PATIENCE, async {
        loop {
            for _ in 0..50 {
                next_of(&mut driving, "state").await;
                states += 1;
            }
            if refusal(address).await.is_none() {
                return;
            }
        }
    })
    .await;
    assert!(admitted.is_ok(), "the stalled tab kept its session");
    let after = next_of(&mut driving, "state").await;
    assert!(states >= 50 && after["time"].as_f64() > before["time"].as_f64());
    assert!(
        distance(&before, &after) > 0.0,
        "the driving tab did not move"
    );
    // The stalled tab's connection is closed: what was queued, then its end.
    let ended = tokio::time::timeout(PATIENCE, async {
        while let Some(Ok(frame)) = stalled.next().await {
            if frame.is_close() {
                break;
            }
        }
    })
    .await;
    assert!(ended.is_ok(), "the stalled tab's connection stayed open");
}
