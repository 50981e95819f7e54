//! Charts in the pictures' style: grouped bars (with optional ± spread) and lines, each with
//! a wrapped title, a legend, ticked axes and axis labels, as SVG and as that SVG rendered
//! to PNG. Nothing is clipped: category labels that do not fit their slot are turned.

use crate::svg::{nice_step, tick_label};
use crate::{Colour, raster, text};
use std::fmt::Write;

/// Colours for series, in order (the tab10 palette).
pub const SERIES: [Colour; 10] = [
    Colour(31, 119, 180),
    Colour(255, 127, 14),
    Colour(44, 160, 44),
    Colour(214, 39, 40),
    Colour(148, 103, 189),
    Colour(140, 86, 75),
    Colour(227, 119, 194),
    Colour(127, 127, 127),
    Colour(188, 189, 34),
    Colour(23, 190, 207),
];

/// One series of bars: a value per category, and optionally its ± spread.
#[derive(Debug, Clone)]
pub struct Bars {
    /// Legend text.
    pub label: String,
    /// Fill colour.
    pub colour: Colour,
    /// One value per category (NaN: no bar).
    pub values: Vec<f64>,
    /// One ± spread per category, drawn as an error bar; empty for none.
    pub spread: Vec<f64>,
}

/// One line through points.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend text.
    pub label: String,
    /// Stroke colour.
    pub colour: Colour,
    /// (x, y) points, in order.
    pub points: Vec<[f64; 2]>,
}

#[derive(Debug, Clone)]
enum Body {
    Bars {
        categories: Vec<String>,
        series: Vec<Bars>,
    },
    Lines {
        lines: Vec<Line>,
        log_x: bool,
    },
}

/// A chart: a title, axis labels and either grouped bars or lines.
#[derive(Debug, Clone)]
pub struct Chart {
    title: String,
    x_label: String,
    y_label: String,
    y_range: Option<[f64; 2]>,
    body: Body,
}

const WIDTH: f64 = 720.0;
const PLOT_HEIGHT: f64 = 260.0;
const FONT: f64 = 13.0;
const SMALL: f64 = 11.0;

impl Chart {
    /// Grouped bars: for each category, one bar per series.
    pub fn bars(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        categories: Vec<String>,
        series: Vec<Bars>,
    ) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            y_range: None,
            body: Body::Bars { categories, series },
        }
    }

    /// Lines through points, on a linear or (`log_x`) logarithmic x axis.
    pub fn lines(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        lines: Vec<Line>,
        log_x: bool,
    ) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            y_range: None,
            body: Body::Lines { lines, log_x },
        }
    }

    /// Fixes the y axis to `[low, high]` (else it spans the data and 0).
    pub fn y_range(mut self, low: f64, high: f64) -> Chart {
        self.y_range = Some([low, high]);
        self
    }

    /// The chart as PNG: its SVG rendered at twice its size.
    pub fn to_png(&self) -> Vec<u8> {
        raster::svg_to_png(&self.to_svg(), 2.0)
    }

    fn legend(&self) -> Vec<(Colour, &str)> {
        match &self.body {
            Body::Bars { series, .. } => series
                .iter()
                .map(|s| (s.colour, s.label.as_str()))
                .collect(),
            Body::Lines { lines, .. } => {
                lines.iter().map(|l| (l.colour, l.label.as_str())).collect()
            }
        }
    }

    /// The y values drawn, spreads included.
    fn y_extent(&self) -> [f64; 2] {
        let mut lo: f64 = 0.0;
        let mut hi: f64 = f64::NEG_INFINITY;
        let mut see = |v: f64| {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        };
        match &self.body {
            Body::Bars { series, .. } => {
                for s in series {
                    for (i, v) in s.values.iter().enumerate() {
                        let e = s.spread.get(i).copied().unwrap_or(0.0);
                        see(v + e);
                        see(v - e);
                    }
                }
            }
            Body::Lines { lines, .. } => {
                for p in lines.iter().flat_map(|l| &l.points) {
                    see(p[1]);
                }
            }
        }
        if !hi.is_finite() || hi <= lo {
            hi = lo + 1.0;
        }
        [lo, hi]
    }

    /// Legend entries flowing in rows: each entry's colour, label and left edge.
    fn legend_rows(&self) -> Vec<Vec<(Colour, String, f64)>> {
        let mut rows: Vec<Vec<(Colour, String, f64)>> = vec![Vec::new()];
        let mut x = 10.0;
        for (colour, label) in self.legend() {
            let w = text::width(label, SMALL, false) + SMALL * 2.2;
            if x + w > WIDTH - 10.0 && !rows.last().is_some_and(Vec::is_empty) {
                rows.push(Vec::new());
                x = 10.0;
            }
            if let Some(row) = rows.last_mut() {
                row.push((colour, label.to_string(), x));
            }
            x += w;
        }
        rows.retain(|r| !r.is_empty());
        rows
    }

    /// The chart as an SVG document.
    pub fn to_svg(&self) -> String {
        let title = text::wrap(&self.title, FONT, true, WIDTH - 20.0);
        let rows = self.legend_rows();
        let top = 8.0 + FONT * 1.3 * title.len() as f64 + SMALL * 1.5 * rows.len() as f64 + 10.0;
        let [lo, hi] = self.y_range.unwrap_or_else(|| self.y_extent());
        let y_step = nice_step(hi - lo, 5.0);
        let y_ticks: Vec<f64> = ((lo / y_step).ceil() as i64..=(hi / y_step).floor() as i64)
            .map(|i| i as f64 * y_step)
            .collect();
        let widest = y_ticks
            .iter()
            .map(|&v| text::width(&tick_label(v, y_step), SMALL, false))
            .fold(0.0, f64::max);
        let left = 10.0 + FONT * 1.4 + widest + 8.0;
        let right = 16.0;
        let frame = Frame {
            top,
            left,
            plot_w: WIDTH - left - right,
            lo,
            hi,
        };
        let drawn = match &self.body {
            Body::Bars { categories, series } => frame.bars(categories, series),
            Body::Lines { lines, log_x } => frame.lines(lines, *log_x),
        };
        let height = top + PLOT_HEIGHT + drawn.below + FONT * 1.8;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {height:.0}" width="{WIDTH}" height="{height:.0}">"#
        );
        let _ = writeln!(s, "<title>{}</title>", text::escape(&self.title));
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        title_and_legend(&mut s, &title, &rows);
        frame.grid(&mut s, &y_ticks, y_step);
        s.push_str(&drawn.body);
        let _ = writeln!(
            s,
            r#"<path d="M{left:.1},{top:.1} V{:.1} H{:.1}" stroke="black" fill="none"/>"#,
            top + PLOT_HEIGHT,
            left + frame.plot_w
        );
        s.push_str(&drawn.x_axis);
        frame.axis_labels(&mut s, &self.x_label, &self.y_label, drawn.below);
        s.push_str("</svg>\n");
        s
    }
}

/// The title's lines and the legend's rows, at the top.
fn title_and_legend(s: &mut String, title: &[String], rows: &[Vec<(Colour, String, f64)>]) {
    for (i, line) in title.iter().enumerate() {
        let _ = writeln!(
            s,
            r#"<text x="10" y="{:.1}" font-family="{}" font-size="{FONT}" font-weight="bold">{}</text>"#,
            8.0 + FONT * (1.0 + 1.3 * i as f64),
            text::FAMILY,
            text::escape(line)
        );
    }
    for (r, row) in rows.iter().enumerate() {
        let y = 8.0 + FONT * 1.3 * title.len() as f64 + SMALL * (1.2 + 1.5 * r as f64);
        for (colour, label, x) in row {
            let _ = writeln!(
                s,
                r#"<rect x="{x:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}"/><text x="{:.1}" y="{y:.1}" font-family="{}" font-size="{SMALL}">{}</text>"#,
                y - SMALL * 0.8,
                SMALL * 0.9,
                SMALL * 0.8,
                hex(*colour),
                x + SMALL * 1.2,
                text::FAMILY,
                text::escape(label)
            );
        }
    }
}

/// Where the plot sits in the chart, and its y scale.
struct Frame {
    top: f64,
    left: f64,
    plot_w: f64,
    lo: f64,
    hi: f64,
}

/// A plot's x axis marks and its shapes, and the height the x axis takes below the plot.
struct Drawn {
    x_axis: String,
    body: String,
    below: f64,
}

impl Frame {
    fn to_y(&self, v: f64) -> f64 {
        self.top + PLOT_HEIGHT * (1.0 - (v - self.lo) / (self.hi - self.lo))
    }

    /// The grid lines and the y ticks.
    fn grid(&self, s: &mut String, y_ticks: &[f64], y_step: f64) {
        let (left, plot_w) = (self.left, self.plot_w);
        for &v in y_ticks {
            let y = self.to_y(v);
            let _ = writeln!(
                s,
                r##"<path d="M{left:.1},{y:.1} h{plot_w:.1}" stroke="#dddddd"/><text x="{:.1}" y="{:.1}" text-anchor="end" font-family="{}" font-size="{SMALL}">{}</text>"##,
                left - 6.0,
                y + SMALL * 0.35,
                text::FAMILY,
                tick_label(v, y_step)
            );
        }
    }

    /// The x label under the axis, and the y label along the plot's height, in smaller type
    /// if it is longer.
    fn axis_labels(&self, s: &mut String, x_label: &str, y_label: &str, below: f64) {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-family="{}" font-size="{FONT}">{}</text>"#,
            self.left + self.plot_w / 2.0,
            self.top + PLOT_HEIGHT + below + FONT * 1.2,
            text::FAMILY,
            text::escape(x_label)
        );
        let (yx, yy) = (10.0 + FONT, self.top + PLOT_HEIGHT / 2.0);
        let long = text::width(y_label, FONT, false);
        let size = if long > PLOT_HEIGHT {
            FONT * PLOT_HEIGHT / long
        } else {
            FONT
        };
        let _ = writeln!(
            s,
            r#"<text x="{yx:.1}" y="{yy:.1}" text-anchor="middle" transform="rotate(-90 {yx:.1} {yy:.1})" font-family="{}" font-size="{size:.1}">{}</text>"#,
            text::FAMILY,
            text::escape(y_label)
        );
    }

    /// Grouped bars in category slots, labels turned where they do not fit.
    fn bars(&self, categories: &[String], series: &[Bars]) -> Drawn {
        let (top, left, lo) = (self.top, self.left, self.lo);
        let mut x_axis = String::new();
        let mut below = SMALL * 1.8;
        let n = categories.len().max(1) as f64;
        let slot = self.plot_w / n;
        let widest = categories
            .iter()
            .map(|c| text::width(c, SMALL, false))
            .fold(0.0, f64::max);
        let turned = widest > slot - 4.0;
        if turned {
            below = widest * 0.64 + SMALL * 1.8;
        }
        for (i, c) in categories.iter().enumerate() {
            let cx = left + slot * (i as f64 + 0.5);
            let y = top + PLOT_HEIGHT + SMALL * 1.3;
            let _ = if turned {
                writeln!(
                    x_axis,
                    r#"<text x="{cx:.1}" y="{y:.1}" text-anchor="end" transform="rotate(-40 {cx:.1} {y:.1})" font-family="{}" font-size="{SMALL}">{}</text>"#,
                    text::FAMILY,
                    text::escape(c)
                )
            } else {
                writeln!(
                    x_axis,
                    r#"<text x="{cx:.1}" y="{y:.1}" text-anchor="middle" font-family="{}" font-size="{SMALL}">{}</text>"#,
                    text::FAMILY,
                    text::escape(c)
                )
            };
        }
        let mut body = String::new();
        let group = slot * 0.8;
        let bar = group / series.len().max(1) as f64;
        for (j, s) in series.iter().enumerate() {
            for (i, &v) in s.values.iter().enumerate() {
                if !v.is_finite() {
                    continue;
                }
                let x = left + slot * i as f64 + slot * 0.1 + bar * j as f64;
                let (y0, y1) = (self.to_y(v.max(lo)), self.to_y(0f64.max(lo)));
                let _ = writeln!(
                    body,
                    r#"<rect x="{x:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}"><title>{}: {v:.3}</title></rect>"#,
                    y0.min(y1),
                    (bar - 1.0).max(1.0),
                    (y1 - y0).abs(),
                    hex(s.colour),
                    text::escape(&format!(
                        "{} {}",
                        s.label,
                        categories.get(i).map_or("", |c| c.as_str())
                    ))
                );
                if let Some(&e) = s.spread.get(i).filter(|e| **e > 0.0) {
                    let cx = x + bar * 0.5;
                    let (a, b) = (self.to_y(v + e), self.to_y((v - e).max(lo)));
                    let _ = writeln!(
                        body,
                        r#"<path d="M{cx:.1},{a:.1} V{b:.1} M{:.1},{a:.1} h{:.1} M{:.1},{b:.1} h{:.1}" stroke="black" stroke-width="1" fill="none"/>"#,
                        cx - bar * 0.25,
                        bar * 0.5,
                        cx - bar * 0.25,
                        bar * 0.5
                    );
                }
            }
        }
        Drawn {
            x_axis,
            body,
            below,
        }
    }

    /// Lines through their points on a numeric x axis (decades when `log_x`).
    fn lines(&self, lines: &[Line], log_x: bool) -> Drawn {
        let (top, left, plot_w) = (self.top, self.left, self.plot_w);
        let f = |x: f64| if log_x { x.max(1e-12).log10() } else { x };
        let xs: Vec<f64> = lines
            .iter()
            .flat_map(|l| &l.points)
            .map(|p| f(p[0]))
            .collect();
        let (mut x_lo, mut x_hi) = xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if !(x_lo.is_finite() && x_hi > x_lo) {
            (x_lo, x_hi) = (x_lo.min(0.0), x_lo.max(0.0) + 1.0);
        }
        let to_x = |x: f64| left + plot_w * (f(x) - x_lo) / (x_hi - x_lo);
        let ticks: Vec<f64> = if log_x {
            (x_lo.floor() as i32..=x_hi.ceil() as i32)
                .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
                .filter(|&x| (x_lo - 1e-9..=x_hi + 1e-9).contains(&x.log10()))
                .collect()
        } else {
            let step = nice_step(x_hi - x_lo, 6.0);
            ((x_lo / step).ceil() as i64..=(x_hi / step).floor() as i64)
                .map(|i| i as f64 * step)
                .collect()
        };
        let step = if log_x {
            1.0
        } else {
            nice_step(x_hi - x_lo, 6.0)
        };
        let mut x_axis = String::new();
        for x in ticks {
            let px = to_x(x);
            let _ = writeln!(
                x_axis,
                r#"<path d="M{px:.1},{:.1} v4" stroke="black"/><text x="{px:.1}" y="{:.1}" text-anchor="middle" font-family="{}" font-size="{SMALL}">{}</text>"#,
                top + PLOT_HEIGHT,
                top + PLOT_HEIGHT + SMALL * 1.4,
                text::FAMILY,
                tick_label(x, step.min(x.abs().max(1e-12)))
            );
        }
        let mut body = String::new();
        for l in lines {
            let points: Vec<String> = l
                .points
                .iter()
                .filter(|p| p[1].is_finite())
                .map(|p| {
                    let y = self.to_y(p[1].clamp(self.lo, self.hi));
                    format!("{:.1},{:.1}", to_x(p[0]), y)
                })
                .collect();
            let _ = writeln!(
                body,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2" stroke-linejoin="round"/>"#,
                points.join(" "),
                hex(l.colour)
            );
            for p in &points {
                let (x, y) = p.split_once(',').unwrap_or(("0", "0"));
                let _ = writeln!(
                    body,
                    r#"<circle cx="{x}" cy="{y}" r="2.5" fill="{}"/>"#,
                    hex(l.colour)
                );
            }
        }
        Drawn {
            x_axis,
            body,
            below: SMALL * 1.8,
        }
    }
}

fn hex(c: Colour) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_have_a_bar_per_value_an_error_bar_per_spread_and_every_label() {
        let chart = Chart::bars(
            "Success by subset size",
            "types in the subset",
            "share of subsets",
            vec!["1".into(), "2".into()],
            vec![Bars {
                label: "left-cw".into(),
                colour: SERIES[0],
                values: vec![0.25, 0.5],
                spread: vec![0.1, 0.0],
            }],
        );
        let svg = chart.to_svg();
        assert_eq!(
            svg.matches("<rect x=").count(),
            2 + 1,
            "two bars and a swatch"
        );
        assert_eq!(
            svg.matches("stroke=\"black\" stroke-width=\"1\"").count(),
            1
        );
        for needle in [
            "Success by subset size",
            "types in the subset",
            "share of subsets",
            "left-cw",
        ] {
            assert!(svg.contains(needle), "{needle}");
        }
        assert_eq!(&chart.to_png()[..4], b"\x89PNG");
    }

    #[test]
    fn long_category_labels_are_turned_not_clipped() {
        let categories: Vec<String> = (0..14).map(|i| format!("RONT_R+AON_L {i}")).collect();
        let chart = Chart::bars("t", "x", "y", categories, vec![]);
        assert!(chart.to_svg().contains("rotate(-40"));
    }
}
