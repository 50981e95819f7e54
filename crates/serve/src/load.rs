//! The load on `bfuse serve`, measured from outside (`bfuse bench serve`): a server started
//! as a child process on a loopback port of its own, sessions opened and teleoperated at 10 Hz
//! as a page does, and what that costs:
//!
//! - the step latency: from a `drive` message sent to the first `state` that shows its axes,
//!   as a person sees it: each message goes at a seeded random moment of its 100 ms, so the
//!   wait for the server's next tick spreads evenly over 0 to 100 ms, and what the server adds
//!   shows above that;
//! - the interval between a session's states (100 ms at real time);
//! - the frames dropped: the states 10 Hz would have given between a session's first
//!   measured state and its last, less those received;
//! - the server's CPU (utime + stime, `/proc/PID/stat`, in % of one core) and memory (VmRSS,
//!   VmHWM), and the clients' own CPU beside it (they share the machine).
//!
//! With [`LoadConfig::churn`] the sessions come and go instead (each held a seeded 1 to 10 s,
//! then closed and opened again): a soak, the server's memory sampled every
//! [`LoadConfig::sample`]. A session refused or dropped by the server under its limit is an
//! error; with churn a session opened again at once may find its last one's place not yet
//! given back: that refusal is counted ([`Level::refused`]) and the session tried again
//! 100 ms later.

use futures_util::{SinkExt, StreamExt};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::collections::VecDeque;
use std::io::BufRead;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

/// The wait for every session of a level to be greeted.
const RAMP: Duration = Duration::from_secs(60);
/// Linux reports CPU time in clock ticks of 1/100 s (USER_HZ, fixed by the kernel's ABI).
const USER_HZ: f64 = 100.0;
/// A page's teleoperation: a drive message every 100 ms.
const DRIVE_EVERY: Duration = Duration::from_millis(100);

/// Why a load measurement stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// Starting, reading or asking the operating system about a process failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The error.
        source: std::io::Error,
    },
    /// The server's first line did not name its address.
    #[error("bfuse serve did not say where it listens (it printed {0:?})")]
    NoAddress(String),
    /// `/proc` did not hold the figures asked for.
    #[error("{0}")]
    Proc(String),
    /// Not every session was greeted in time.
    #[error("only {greeted} of {sessions} sessions were greeted within {seconds} s")]
    NotGreeted {
        /// Sessions greeted.
        greeted: usize,
        /// Sessions opened.
        sessions: usize,
        /// The wait, seconds.
        seconds: u64,
    },
    /// The server refused or dropped a session, or its connection failed.
    #[error("{0}")]
    Session(String),
}

fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> LoadError {
    let what = what.into();
    move |source| LoadError::Io { what, source }
}

/// One level of load: how many sessions, how long, how often the server's memory is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadConfig {
    /// Sessions open at once.
    pub sessions: usize,
    /// Seconds measured once every session is greeted.
    pub seconds: u64,
    /// Seconds between samples of the server's memory.
    pub sample: u64,
    /// Sessions come and go (each held a seeded 1 to 10 s, then opened again).
    pub churn: bool,
    /// Seed of when each drive message goes within its 100 ms (and, with churn, how long each
    /// session is held); client `i` draws from `seed + i`.
    pub seed: u64,
}

/// `bfuse serve` as a child process, killed (and its folder removed) when dropped.
pub struct Server {
    child: Child,
    address: SocketAddr,
    dir: PathBuf,
}

impl Server {
    /// Starts `bfuse serve` as `exe` with `--bind 127.0.0.1:0 --world WORLD --max-sessions N
    /// --dir DIR` (a folder of its own), and reads the address its first line names.
    pub fn start(
        exe: &std::path::Path,
        world: &str,
        max_sessions: usize,
    ) -> Result<Server, LoadError> {
        let dir = std::env::temp_dir().join(format!("bfuse-bench-serve-{}", std::process::id()));
        let mut child = Command::new(exe)
            .args(["serve", "--bind", "127.0.0.1:0", "--world", world])
            .arg("--max-sessions")
            .arg(max_sessions.to_string())
            .arg("--dir")
            .arg(&dir)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(io("starting bfuse serve"))?;
        // Its first line names the address: "bfuse serve: open http://127.0.0.1:PORT/ — …".
        let mut line = String::new();
        if let Some(stdout) = child.stdout.take() {
            std::io::BufReader::new(stdout)
                .read_line(&mut line)
                .map_err(io("reading bfuse serve's first line"))?;
        }
        let address = line
            .split("http://")
            .nth(1)
            .and_then(|rest| rest.split('/').next())
            .and_then(|a| a.parse().ok());
        let Some(address) = address else {
            let _ = child.kill();
            let _ = child.wait();
            return Err(LoadError::NoAddress(line));
        };
        Ok(Server {
            child,
            address,
            dir,
        })
    }

    /// Its CPU time so far, seconds, and its memory now and at most, kB.
    fn usage(&self) -> Result<(f64, u64, u64), LoadError> {
        usage_of(&self.child.id().to_string())
    }
}

/// A process's CPU time so far (every thread), seconds, and its memory now and at most, kB;
/// `pid` is a number or `self`.
fn usage_of(pid: &str) -> Result<(f64, u64, u64), LoadError> {
    {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .map_err(io(format!("/proc/{pid}/stat")))?;
        // The fields after the command's name (in parentheses, which may hold spaces).
        let fields: Vec<&str> = stat
            .rsplit_once(')')
            .map(|(_, rest)| rest.split_whitespace().collect())
            .unwrap_or_default();
        let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
        // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
        let (Some(user), Some(system)) = (ticks(11), ticks(12)) else {
            return Err(LoadError::Proc(format!(
                "/proc/{pid}/stat: no utime and stime in {stat:?}"
            )));
        };
        let status = std::fs::read_to_string(format!("/proc/{pid}/status"))
            .map_err(io(format!("/proc/{pid}/status")))?;
        let kb = |key: &str| {
            status
                .lines()
                .find_map(|l| l.strip_prefix(key))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        };
        let (Some(rss), Some(hwm)) = (kb("VmRSS:"), kb("VmHWM:")) else {
            return Err(LoadError::Proc(format!(
                "/proc/{pid}/status: no VmRSS and VmHWM"
            )));
        };
        Ok(((user + system) / USER_HZ, rss, hwm))
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Milliseconds measured, for quantiles.
#[derive(Debug, Default)]
pub struct Samples(Vec<f64>);

impl Samples {
    /// The `q` quantile (nearest rank), 0 if nothing was measured.
    pub fn quantile(&self, q: f64) -> f64 {
        let mut sorted = self.0.clone();
        sorted.sort_by(f64::total_cmp);
        match sorted.len() {
            0 => 0.0,
            n => sorted[((q * n as f64).ceil() as usize).clamp(1, n) - 1],
        }
    }
}

/// What one level measured.
#[derive(Debug, Default)]
pub struct Level {
    /// States received while measuring.
    pub states: u64,
    /// States 10 Hz would have given that did not come.
    pub dropped: u64,
    /// Sessions opened (with churn, one after another).
    pub opened: u64,
    /// Sessions refused at once after one closed (churn only), and tried again.
    pub refused: u64,
    /// From a drive message to the first state that shows it, ms.
    pub latency: Samples,
    /// Between a session's states, ms.
    pub interval: Samples,
    /// The server's CPU, % of one core.
    pub cpu_percent: f64,
    /// The clients' CPU, % of one core.
    pub clients_cpu_percent: f64,
    /// The server's memory (VmRSS) at each sample, kB.
    pub rss_samples_kb: Vec<u64>,
    /// The server's most memory (VmHWM), kB.
    pub hwm_kb: u64,
}

impl Level {
    /// The table's header: a row a level, the churn's columns or the steady load's.
    pub fn header(churn: bool) -> &'static str {
        if churn {
            "sessions  opened  refused  latency p50 ms  p99 ms  server CPU %  RSS MB: first sample, last, most (VmHWM)"
        } else {
            "sessions  states  dropped  latency p50 ms  p99 ms  interval p99 ms  server CPU %  RSS MB  VmHWM MB  clients CPU %"
        }
    }

    /// This level's row of the table under [`Level::header`] (with churn, and the memory
    /// samples on a line of their own), each line ending in a newline.
    pub fn rows(&self, config: &LoadConfig) -> String {
        let mb = |kb: u64| kb as f64 / 1024.0;
        let rss = &self.rss_samples_kb;
        let (p50, p99) = (self.latency.quantile(0.5), self.latency.quantile(0.99));
        let sessions = config.sessions;
        if config.churn {
            let series: Vec<String> = rss.iter().map(|&kb| format!("{:.1}", mb(kb))).collect();
            format!(
                "{sessions:>8}  {:>6}  {:>7}  {p50:>14.1}  {p99:>6.1}  {:>12.1}  {:.1}, {:.1}, {:.1}\n          RSS MB every {} s: {}\n",
                self.opened,
                self.refused,
                self.cpu_percent,
                mb(rss.first().copied().unwrap_or(0)),
                mb(rss.last().copied().unwrap_or(0)),
                mb(self.hwm_kb),
                config.sample,
                series.join(" ")
            )
        } else {
            format!(
                "{sessions:>8}  {:>6}  {:>7}  {p50:>14.1}  {p99:>6.1}  {:>15.1}  {:>12.1}  {:>6.1}  {:>8.1}  {:>13.1}\n",
                self.states,
                self.dropped,
                self.interval.quantile(0.99),
                self.cpu_percent,
                mb(rss.last().copied().unwrap_or(0)),
                mb(self.hwm_kb),
                self.clients_cpu_percent,
            )
        }
    }
}

/// What the clients share with the measurement: how many are greeted, whether to measure,
/// whether to stop.
#[derive(Debug, Default)]
struct Phase {
    greeted: AtomicUsize,
    measuring: AtomicBool,
    stop: AtomicBool,
}

/// What one client measured.
#[derive(Debug, Default)]
struct ClientFigures {
    states: u64,
    expected: f64,
    opened: u64,
    refused: u64,
    latency: Vec<f64>,
    interval: Vec<f64>,
}

/// Opens `config.sessions` sessions on `server`, waits until each is greeted, and measures
/// them for `config.seconds`.
pub async fn measure(server: &Server, config: &LoadConfig) -> Result<Level, LoadError> {
    let sessions = config.sessions;
    let phase = Arc::new(Phase::default());
    let clients: Vec<_> = (0..sessions)
        .map(|i| {
            let phase = phase.clone();
            let (address, churn) = (server.address, config.churn);
            let seed = config.seed.wrapping_add(i as u64);
            tokio::spawn(async move { client(address, phase, churn, seed).await })
        })
        .collect();
    let ramp = Instant::now();
    while phase.greeted.load(Ordering::Relaxed) < sessions {
        if ramp.elapsed() > RAMP {
            phase.stop.store(true, Ordering::Relaxed);
            return Err(LoadError::NotGreeted {
                greeted: phase.greeted.load(Ordering::Relaxed),
                sessions,
                seconds: RAMP.as_secs(),
            });
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let (cpu_before, _, _) = server.usage()?;
    let (clients_before, _, _) = usage_of("self")?;
    let started = Instant::now();
    phase.measuring.store(true, Ordering::Relaxed);
    let mut level = Level::default();
    let sample = Duration::from_secs(config.sample);
    let end = started + Duration::from_secs(config.seconds);
    let mut next_sample = started + sample.min(Duration::from_secs(config.seconds));
    loop {
        tokio::time::sleep_until(next_sample.min(end).into()).await;
        let (_, rss, _) = server.usage()?;
        level.rss_samples_kb.push(rss);
        if Instant::now() >= end {
            break;
        }
        next_sample += sample;
    }
    let (cpu_after, _, hwm) = server.usage()?;
    let (clients_after, _, _) = usage_of("self")?;
    let wall = started.elapsed().as_secs_f64();
    phase.stop.store(true, Ordering::Relaxed);
    let mut expected = 0.0;
    for client in clients {
        let figures = client
            .await
            .map_err(|e| LoadError::Session(format!("a client: {e}")))??;
        level.states += figures.states;
        level.opened += figures.opened;
        level.refused += figures.refused;
        expected += figures.expected;
        level.latency.0.extend(figures.latency);
        level.interval.0.extend(figures.interval);
    }
    level.dropped = (expected as u64).saturating_sub(level.states);
    level.cpu_percent = 100.0 * (cpu_after - cpu_before) / wall;
    level.clients_cpu_percent = 100.0 * (clients_after - clients_before) / wall;
    level.hwm_kb = hwm;
    Ok(level)
}

/// One page: its sessions (one, or with churn one after another), each teleoperated at 10 Hz.
async fn client(
    address: SocketAddr,
    phase: Arc<Phase>,
    churn: bool,
    seed: u64,
) -> Result<ClientFigures, LoadError> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut figures = ClientFigures::default();
    let mut first = true;
    while !phase.stop.load(Ordering::Relaxed) {
        let hold = churn.then(|| Duration::from_secs_f64(rng.random_range(1.0..10.0)));
        match session(address, &phase, hold, first, &mut rng, &mut figures).await? {
            Greeted::Yes => first = false,
            // A session closed a moment ago may still hold its place: opened again at once,
            // at the limit, it can be refused. Counted, and tried again.
            Greeted::Refused(_) if !first => {
                figures.refused += 1;
                tokio::time::sleep(DRIVE_EVERY).await;
            }
            Greeted::Refused(text) => {
                return Err(LoadError::Session(format!("a session was refused: {text}")));
            }
        }
    }
    Ok(figures)
}

/// Whether a session was opened.
enum Greeted {
    Yes,
    /// Refused, with the server's words.
    Refused(String),
}

/// One session: greeted, then a drive message every 100 ms until the level stops (or `hold`
/// has passed); each state timed against the drive message it shows.
async fn session(
    address: SocketAddr,
    phase: &Phase,
    hold: Option<Duration>,
    first: bool,
    rng: &mut Xoshiro256PlusPlus,
    figures: &mut ClientFigures,
) -> Result<Greeted, LoadError> {
    let broke = |what: &str| LoadError::Session(what.to_string());
    let (socket, _) = tokio_tungstenite::connect_async(format!("ws://{address}/ws"))
        .await
        .map_err(|e| LoadError::Session(format!("connecting to ws://{address}/ws: {e}")))?;
    let (mut sink, mut stream) = socket.split();
    loop {
        match stream.next().await {
            Some(Ok(Message::Text(text))) if text.contains("\"hello\"") => break,
            Some(Ok(Message::Text(text))) if text.contains("\"error\"") => {
                return Ok(Greeted::Refused(text.to_string()));
            }
            Some(Ok(_)) => {}
            _ => return Err(broke("a session closed before its hello")),
        }
    }
    if first {
        phase.greeted.fetch_add(1, Ordering::Relaxed);
    }
    let opened = Instant::now();
    // Each drive message at a random moment of its 100 ms, as a person's keys fall: the wait
    // for the next tick is then spread evenly over 0 to 100 ms.
    let mut slot = opened;
    let mut next_drive = slot + DRIVE_EVERY.mul_f64(rng.random_range(0.0..1.0));
    let mut sent: VecDeque<(f64, Instant)> = VecDeque::new();
    let mut drives = 0u64;
    let mut last_state: Option<Instant> = None;
    let mut measured_from: Option<Instant> = None;
    loop {
        tokio::select! {
            _ = tokio::time::sleep_until(next_drive.into()) => {
                slot += DRIVE_EVERY;
                next_drive = slot + DRIVE_EVERY.mul_f64(rng.random_range(0.0..1.0));
                let done = phase.stop.load(Ordering::Relaxed) || hold.is_some_and(|h| opened.elapsed() >= h);
                if done {
                    break;
                }
                // A turn axis of its own for each message (exact in JSON), so its state is known.
                let turn = (drives % 1000) as f64 / 1000.0 - 0.5;
                drives += 1;
                let text = format!(r#"{{"type":"drive","forward":0.3,"turn":{turn}}}"#);
                sink.send(Message::text(text))
                    .await
                    .map_err(|e| LoadError::Session(format!("sending a drive message: {e}")))?;
                sent.push_back((turn, Instant::now()));
            }
            frame = stream.next() => {
                let now = Instant::now();
                let text = match frame {
                    Some(Ok(Message::Text(text))) => text,
                    Some(Ok(Message::Close(frame))) => {
                        return Err(LoadError::Session(format!("the server closed a session: {frame:?}")));
                    }
                    Some(Ok(_)) => continue,
                    _ => return Err(broke("a session's connection broke")),
                };
                // Only the kind and the axes are read (the server writes `type` first), so
                // that the clients cost little beside the server they measure.
                if !text.starts_with(r#"{"type":"state""#) {
                    continue;
                }
                let turn = axes_turn(text.as_str());
                let measuring = phase.measuring.load(Ordering::Relaxed);
                if measuring && measured_from.is_none() {
                    measured_from = Some(now);
                } else if measuring {
                    figures.states += 1;
                    if let Some(last) = last_state {
                        figures.interval.push(ms(now - last));
                    }
                }
                last_state = Some(now);
                if let Some(at) = sent.iter().position(|&(t, _)| Some(t) == turn) {
                    let (_, when) = sent[at];
                    if measuring {
                        figures.latency.push(ms(now - when));
                    }
                    sent.drain(..=at);
                }
            }
        }
    }
    // The states 10 Hz gives between the first measured and the last received.
    if let (Some(from), Some(last)) = (measured_from, last_state) {
        figures.expected += ((last - from).as_secs_f64() * 10.0).round();
    }
    figures.opened += 1;
    let _ = sink.send(Message::Close(None)).await;
    Ok(Greeted::Yes)
}

/// The turn axis a state shows: `"axes":[forward,turn]`.
fn axes_turn(state: &str) -> Option<f64> {
    let (_, rest) = state.split_once(r#""axes":["#)?;
    let (axes, _) = rest.split_once(']')?;
    axes.split(',').nth(1)?.trim().parse().ok()
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}
