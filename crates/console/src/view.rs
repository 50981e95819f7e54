//! The terminal's view of a teleop session (ratatui): the walls round the robot, the robot,
//! its laser hits and each active primitive's heading as a 1 m arrow; beside it the time,
//! pose, command, heading and speed factor, the BAC and the 14 primitives. Or, with
//! `--no-view`, one status line a second on stderr.

use behaviors::{Outputs, Primitive, PrimitiveSet, PrimitiveType};
use live::teleop::TURN_LIMIT;
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Line as Segment, Points};
use ratatui::widgets::{Block, Paragraph, Wrap};
use robot::{Body, Pose};
use sim::{Simulator, StepView};
use std::f64::consts::PI;
use std::io::{self, Stdout, Write};
use std::path::Path;

/// Side of the square round the robot that the map pane shows at least, metres.
const VIEW_SPAN: f64 = 16.0;
/// Length of a primitive's arrow, metres.
const ARROW_LENGTH: f64 = 1.0;
/// Length of an arrow's head strokes, metres.
const ARROW_HEAD: f64 = 0.25;
/// Width of the information pane, columns.
const INFO_WIDTH: u16 = 46;
/// The key help, in two lines that fit the information pane.
const KEY_HELP: [&str; 2] = ["←/→ or A/D turn, ↑/W go,", "↓/S stop, q save and quit"];

const WALL_COLOUR: Color = Color::Gray;
const WALL_INSIDE_COLOUR: Color = Color::DarkGray;
const LASER_COLOUR: Color = Color::LightRed;
const ROBOT_COLOUR: Color = Color::White;

/// The colour of a primitive's arrow and list entry (both versions of a type share one).
fn primitive_colour(primitive: Primitive) -> Color {
    match primitive.kind() {
        PrimitiveType::Rof => Color::Yellow,
        PrimitiveType::Ror => Color::LightYellow,
        PrimitiveType::Aos => Color::Green,
        PrimitiveType::Ao => Color::Cyan,
        PrimitiveType::Rot => Color::LightGreen,
        PrimitiveType::Ront => Color::Magenta,
        PrimitiveType::Ron => Color::LightBlue,
        PrimitiveType::Aon => Color::LightMagenta,
    }
}

/// Where the frames go.
pub(super) enum Display {
    /// The live view, redrawn every step.
    Live(Terminal<CrosstermBackend<Stdout>>),
    /// One status line a second on stderr.
    Status,
}

impl Display {
    /// The live view on stdout, or the status line.
    pub(super) fn new(live: bool) -> io::Result<Display> {
        Ok(if live {
            Display::Live(Terminal::new(CrosstermBackend::new(io::stdout()))?)
        } else {
            Display::Status
        })
    }

    pub(super) fn show(&mut self, view: &View, now: &Snapshot) -> io::Result<()> {
        match self {
            Display::Live(terminal) => terminal.draw(|frame| view.draw(frame, now)).map(drop),
            Display::Status => {
                if now.step.after.steps.is_multiple_of(view.steps_per_second) {
                    let mut err = io::stderr();
                    // Raw mode: a line feed does not return the carriage.
                    write!(err, "{}\r\n", view.status_line(now))?;
                    err.flush()?;
                }
                Ok(())
            }
        }
    }
}

/// What the view shows that stays the same all session.
pub(super) struct View<'a> {
    geometry: &'a world::Geometry,
    world: &'a str,
    output: &'a Path,
    body: Body,
    laser_offset: [f64; 2],
    laser_angles: Vec<f64>,
    laser_max_range: f64,
    steps_per_second: u64,
}

/// One step as the view shows it: where the readings were taken, what they made the
/// primitives say and what the person commanded there.
pub(super) struct Snapshot<'s> {
    pub(super) step: &'s StepView<'s>,
    pub(super) outputs: Outputs,
    pub(super) heading: f64,
    pub(super) speed: f64,
    /// While correcting a controller: whether the person drives (`None`: no controller).
    pub(super) person_drives: Option<bool>,
}

impl Snapshot<'_> {
    /// Who drives, in words, while correcting a controller.
    fn driver(&self) -> Option<&'static str> {
        self.person_drives.map(|person| {
            if person {
                "you (let go to hand back)"
            } else {
                "learned controller (steer to take over)"
            }
        })
    }

    fn pose(&self) -> Pose {
        self.step.before.pose
    }

    fn bac(&self) -> String {
        self.outputs.bac(PrimitiveSet::ALL).to_string()
    }
}

impl<'a> View<'a> {
    /// The view of `sim`'s robot in the world named `world`, recording into `output`.
    pub(super) fn new(
        geometry: &'a world::Geometry,
        world: &'a str,
        sim: &Simulator,
        output: &'a Path,
    ) -> View<'a> {
        let params = sim.params();
        View {
            geometry,
            world,
            output,
            body: params.body,
            laser_offset: params.laser.offset,
            laser_angles: sim.laser_angles().to_vec(),
            laser_max_range: params.laser.max_range,
            steps_per_second: (1.0 / params.dt).round().max(1.0) as u64,
        }
    }

    fn draw(&self, frame: &mut ratatui::Frame, now: &Snapshot) {
        let [map, info] = Layout::horizontal([Constraint::Min(10), Constraint::Length(INFO_WIDTH)])
            .areas(frame.area());
        self.draw_map(frame, map, now);
        frame.render_widget(self.info(now, info.width), info);
    }

    /// The map pane: walls, laser hits, primitive arrows and the robot, north up, with
    /// square braille dots centred on the robot.
    fn draw_map(&self, frame: &mut ratatui::Frame, area: Rect, now: &Snapshot) {
        let block = Block::bordered().title(format!(" {} ", self.world));
        let inner = block.inner(area);
        // Braille: 2 × 4 dots a cell; a cell is about twice as tall as wide, so dots are square.
        let (cols, rows) = (usize::from(inner.width) * 2, usize::from(inner.height) * 4);
        if cols < 2 || rows < 2 {
            frame.render_widget(block, area);
            return;
        }
        let pose = now.pose();
        let grid = DotGrid::around(pose, VIEW_SPAN, cols, rows);
        let walls = grid.walls(self.geometry);
        let laser = self.laser_hits(now);
        let arrows = primitive_arrows(pose, &now.outputs);
        let robot = robot_outline(pose, self.body);
        let canvas = Canvas::default()
            .block(block)
            .marker(Marker::Braille)
            .x_bounds(grid.x_bounds())
            .y_bounds(grid.y_bounds())
            .paint(|ctx| {
                ctx.draw(&Points::new(&walls.inside, WALL_INSIDE_COLOUR));
                ctx.draw(&Points::new(&walls.faces, WALL_COLOUR));
                ctx.draw(&Points::new(&laser, LASER_COLOUR));
                // A layer of its own, so the robot and arrows stay readable over walls.
                ctx.layer();
                for segment in arrows.iter().chain(&robot) {
                    ctx.draw(segment);
                }
            });
        frame.render_widget(canvas, area);
    }

    /// World points where laser beams hit something (beams at maximum range hit nothing).
    fn laser_hits(&self, now: &Snapshot) -> Vec<(f64, f64)> {
        let pose = now.pose();
        let [ox, oy] = pose.transform(self.laser_offset);
        self.laser_angles
            .iter()
            .zip(&now.step.readings.laser)
            .filter(|&(_, &range)| range < self.laser_max_range)
            .map(|(angle, range)| {
                let (s, c) = (pose.theta + angle).sin_cos();
                (ox + range * c, oy + range * s)
            })
            .collect()
    }

    /// The information pane.
    fn info(&self, now: &Snapshot, width: u16) -> Paragraph<'static> {
        let step = now.step;
        let pose = now.pose();
        let command = step.decision.command;
        let mut lines = vec![
            field("time", format!("{:.1} s", step.before.time)),
            field("driving", now.driver().unwrap_or("you").to_string()),
            field(
                "pose",
                format!(
                    "{:.2}, {:.2} m  {:.1}°",
                    pose.x,
                    pose.y,
                    pose.theta.to_degrees()
                ),
            ),
            field(
                "command",
                format!(
                    "v {:.2} m/s  ω {:+.1}°/s",
                    command.v,
                    command.omega.to_degrees() + 0.0
                ),
            ),
            field(
                "heading φ",
                format!(
                    "{:+.1}°  {}",
                    now.heading.to_degrees() + 0.0,
                    heading_bar(now.heading)
                ),
            ),
            field(
                "speed",
                format!("×{:.2}  {}", now.speed, speed_bar(now.speed)),
            ),
        ];
        if step.after.stalled {
            lines.push(Line::styled(
                "  bumped: the move was refused",
                Style::new().fg(Color::LightRed),
            ));
        }
        lines.push(Line::default());
        lines.push(heading_line("BAC (active primitives)"));
        let key_width = usize::from(width.saturating_sub(6)).max(10);
        for part in wrap_key(&now.bac(), key_width) {
            lines.push(Line::raw(format!("  {part}")));
        }
        lines.push(Line::default());
        lines.push(heading_line("primitives  ● active ○ inactive · no data"));
        lines.extend(Primitive::ALL.chunks(2).map(|pair| {
            let mut spans = vec![Span::raw("  ")];
            spans.extend(pair.iter().map(|&p| primitive_entry(p, &now.outputs)));
            Line::from(spans)
        }));
        lines.push(Line::default());
        lines.push(field("recorded", format!("{} steps", step.after.steps)));
        lines.push(field("output", self.output.display().to_string()));
        lines.push(Line::default());
        lines.push(heading_line("keys"));
        lines.extend(KEY_HELP.iter().map(|help| Line::raw(format!("  {help}"))));
        Paragraph::new(lines)
            .block(Block::bordered().title(" bfuse teleop "))
            .wrap(Wrap { trim: false })
    }

    /// The `--no-view` line.
    fn status_line(&self, now: &Snapshot) -> String {
        let pose = now.pose();
        let command = now.step.decision.command;
        let driver = now
            .driver()
            .map_or(String::new(), |d| format!("  driving: {d}"));
        format!(
            "{:7.1} s  ({:.2}, {:.2}, {:.0}°)  v {:.2} m/s  ω {:+.0}°/s  φ {:+.0}°  speed {:.2}  BAC {}  {} steps → {}{driver}",
            now.step.before.time,
            pose.x,
            pose.y,
            pose.theta.to_degrees(),
            command.v,
            command.omega.to_degrees() + 0.0,
            now.heading.to_degrees() + 0.0,
            now.speed,
            now.bac(),
            now.step.after.steps,
            self.output.display()
        )
    }
}

/// The map pane's dots in world metres: dot (i, j) sits at (left + i·dot, bottom + j·dot),
/// exactly where the canvas puts it. The dots lie on a world grid of pitch `dot`, so walls
/// move in whole dots while the robot drives, rather than shimmer.
struct DotGrid {
    /// World index of the first column and row (position / dot).
    first: (i64, i64),
    dot: f64,
    cols: usize,
    rows: usize,
}

impl DotGrid {
    /// `cols` × `rows` square dots covering at least `span` metres each way round `centre`.
    fn around(centre: Pose, span: f64, cols: usize, rows: usize) -> DotGrid {
        let dot = span / cols.min(rows) as f64;
        let first = |c: f64, n: usize| ((c - dot * (n - 1) as f64 / 2.0) / dot).round() as i64;
        DotGrid {
            first: (first(centre.x, cols), first(centre.y, rows)),
            dot,
            cols,
            rows,
        }
    }

    fn left(&self) -> f64 {
        self.first.0 as f64 * self.dot
    }

    fn bottom(&self) -> f64 {
        self.first.1 as f64 * self.dot
    }

    fn x_bounds(&self) -> [f64; 2] {
        [self.left(), self.left() + (self.cols - 1) as f64 * self.dot]
    }

    fn y_bounds(&self) -> [f64; 2] {
        [
            self.bottom(),
            self.bottom() + (self.rows - 1) as f64 * self.dot,
        ]
    }

    fn point(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.left() + i as f64 * self.dot,
            self.bottom() + j as f64 * self.dot,
        )
    }

    /// The obstacle dots: those next to free space (the walls' faces, drawn solid) and
    /// every other one of the rest (the walls' insides, hatched, so they read as solid
    /// without hiding laser hits and arrows). The map is sampled once per dot, not once
    /// per cell, to stay fast.
    fn walls(&self, geometry: &world::Geometry) -> WallDots {
        let (cols, rows) = (self.cols, self.rows);
        let mut obstacle = Vec::with_capacity(cols * rows);
        for j in 0..rows {
            for i in 0..cols {
                let (x, y) = self.point(i, j);
                obstacle.push(geometry.is_obstacle([x, y]));
            }
        }
        // Beyond the pane's edge counts as unknown, not free, so the edge is not a face.
        let free = |i: usize, j: usize| i < cols && j < rows && !obstacle[j * cols + i];
        let mut walls = WallDots::default();
        for j in 0..rows {
            for i in 0..cols {
                if !obstacle[j * cols + i] {
                    continue;
                }
                let face = free(i + 1, j)
                    || free(i, j + 1)
                    || (i > 0 && free(i - 1, j))
                    || (j > 0 && free(i, j - 1));
                // The hatch follows the world grid, so it stays put as the view moves.
                let (wi, wj) = (self.first.0 + i as i64, self.first.1 + j as i64);
                if face {
                    walls.faces.push(self.point(i, j));
                } else if (wi + wj).rem_euclid(2) == 0 {
                    walls.inside.push(self.point(i, j));
                }
            }
        }
        walls
    }
}

/// Obstacle dots of the map pane.
#[derive(Default)]
struct WallDots {
    faces: Vec<(f64, f64)>,
    inside: Vec<(f64, f64)>,
}

/// Each active primitive's heading as an arrow from the robot, in the primitive's colour.
fn primitive_arrows(pose: Pose, outputs: &Outputs) -> Vec<Segment> {
    let mut segments = Vec::new();
    for output in outputs.iter().filter(|o| o.active) {
        let [vx, vy] = output.vector;
        let direction = pose.theta + vy.atan2(vx);
        let colour = primitive_colour(output.primitive);
        let tip = (
            pose.x + ARROW_LENGTH * direction.cos(),
            pose.y + ARROW_LENGTH * direction.sin(),
        );
        segments.push(Segment::new(pose.x, pose.y, tip.0, tip.1, colour));
        for side in [-1.0, 1.0] {
            let back = direction + PI + side * PI / 6.0;
            segments.push(Segment::new(
                tip.0,
                tip.1,
                tip.0 + ARROW_HEAD * back.cos(),
                tip.1 + ARROW_HEAD * back.sin(),
                colour,
            ));
        }
    }
    segments
}

/// The robot as a triangle in its footprint, pointing where it heads.
fn robot_outline(pose: Pose, body: Body) -> Vec<Segment> {
    let (half_length, half_width) = (body.length / 2.0, body.width / 2.0);
    let corners = [
        pose.transform([half_length, 0.0]),
        pose.transform([-half_length, half_width]),
        pose.transform([-half_length, -half_width]),
    ];
    (0..3)
        .map(|k| {
            let (a, b) = (corners[k], corners[(k + 1) % 3]);
            Segment::new(a[0], a[1], b[0], b[1], ROBOT_COLOUR)
        })
        .collect()
}

/// "name   value", the name dimmed.
fn field(name: &str, value: String) -> Line<'static> {
    Line::from(vec![
        Span::styled(format!("{name:<10} "), Style::new().fg(Color::DarkGray)),
        Span::raw(value),
    ])
}

fn heading_line(text: &str) -> Line<'static> {
    Line::styled(text.to_string(), Style::new().add_modifier(Modifier::BOLD))
}

/// One primitive in the list: its colour and ● when active.
fn primitive_entry(primitive: Primitive, outputs: &Outputs) -> Span<'static> {
    let (mark, style) = if !outputs.is_available(primitive) {
        ("·", Style::new().fg(Color::DarkGray))
    } else if outputs.is_active(primitive) {
        ("●", Style::new().fg(primitive_colour(primitive)))
    } else {
        ("○", Style::new().fg(Color::DarkGray))
    };
    Span::styled(format!("{mark} {:<8}  ", primitive.name()), style)
}

/// Where φ lies between full left (L) and full right (R).
fn heading_bar(heading: f64) -> String {
    const WIDTH: usize = 15;
    let at = ((TURN_LIMIT - heading.clamp(-TURN_LIMIT, TURN_LIMIT)) / (2.0 * TURN_LIMIT)
        * (WIDTH - 1) as f64)
        .round() as usize;
    let bar: String = (0..WIDTH)
        .map(|k| match k {
            _ if k == at => '●',
            _ if k == WIDTH / 2 => '┼',
            _ => '─',
        })
        .collect();
    format!("L{bar}R")
}

/// The speed factor as a filled bar.
fn speed_bar(speed: f64) -> String {
    const WIDTH: usize = 10;
    let filled = (speed.clamp(0.0, 1.0) * WIDTH as f64).round() as usize;
    format!("{}{}", "█".repeat(filled), "░".repeat(WIDTH - filled))
}

/// A BAC key broken into lines of at most `width` characters, at its `+` joins.
fn wrap_key(key: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for (k, name) in key.split('+').enumerate() {
        let piece = if k == 0 {
            name.to_string()
        } else {
            format!("+{name}")
        };
        let line = lines.last_mut().expect("never empty");
        if !line.is_empty() && line.chars().count() + piece.chars().count() > width {
            lines.push(piece);
        } else {
            line.push_str(&piece);
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bac_keys_wrap_at_their_joins() {
        let key = "ROF+AOS_L+AOS_R+AO_L+ROT_L+RONT_L+RON_L+AON_L";
        let lines = wrap_key(key, 20);
        assert!(lines.iter().all(|l| l.chars().count() <= 20), "{lines:?}");
        assert_eq!(lines.concat(), key);
        assert_eq!(wrap_key("none", 20), ["none"]);
    }
}
