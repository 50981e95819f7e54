//! SVG output: the map as an embedded PNG, shapes as vector elements, a legend.

use crate::{Colour, Picture, Shape, encode_png, text};
use std::fmt::Write;

pub(crate) fn render(p: &Picture) -> String {
    element(p, None).0
}

impl Picture<'_> {
    /// The map alone as a grey PNG, one pixel per cell, top row (north) first: no title,
    /// legend, ticks, scale bar or shapes. A page that draws over it places it with the
    /// map's own origin and resolution.
    pub fn map_png(&self) -> Vec<u8> {
        let (w, h, grey) = self.map_image();
        encode_png(w, h, png::ColorType::Grayscale, &grey)
    }
}

/// Pictures side by side, `columns` to a row, as nested `<svg>` elements of one document.
pub(crate) fn render_panels(pictures: &[Picture], columns: usize) -> String {
    const GAP: f64 = 8.0;
    let sizes: Vec<(f64, f64)> = pictures
        .iter()
        .map(|p| {
            let (_, w, h) = element(p, Some([0.0, 0.0]));
            (w, h)
        })
        .collect();
    let cell_w = sizes.iter().map(|s| s.0).fold(0.0, f64::max);
    let cell_h = sizes.iter().map(|s| s.1).fold(0.0, f64::max);
    let rows = pictures.len().div_ceil(columns);
    let width = columns as f64 * (cell_w + GAP) - GAP;
    let height = (rows as f64 * (cell_h + GAP) - GAP).max(0.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width:.0} {height:.0}" width="{width:.0}" height="{height:.0}">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (i, p) in pictures.iter().enumerate() {
        let at = [
            (i % columns) as f64 * (cell_w + GAP),
            (i / columns) as f64 * (cell_h + GAP),
        ];
        s.push_str(&element(p, Some(at)).0);
    }
    s.push_str("</svg>\n");
    s
}

/// Tick spacing for a span: 1, 2 or 5 times a power of ten, about `count` ticks over it.
pub(crate) fn nice_step(span: f64, count: f64) -> f64 {
    let raw = (span / count).max(1e-9);
    let power = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * power)
}

/// A tick label: as few decimals as the step needs.
pub(crate) fn tick_label(value: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    let text = format!("{value:.decimals$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".to_string()
    } else {
        text.replace('-', "−")
    }
}

/// Text lines at `x` from baseline `y`, `font` high, one every 1.3 em.
fn lines(s: &mut String, x: f64, y: f64, font: f64, bold: bool, lines: &[String]) {
    for (i, line) in lines.iter().enumerate() {
        let _ = writeln!(
            s,
            r#"<text x="{x:.1}" y="{:.1}" font-family="{}" font-size="{font:.1}"{}>{}</text>"#,
            y + i as f64 * font * 1.3,
            text::FAMILY,
            if bold { r#" font-weight="bold""# } else { "" },
            text::escape(line)
        );
    }
}

/// The picture as an `<svg>` element: a whole document, or (`at` given) one nested at that
/// offset; with its width and height. Above the map: the title and the legend, wrapped to
/// the width; around it: ticks in metres (maps not rotated); below: a scale bar.
fn element(p: &Picture, at: Option<[f64; 2]>) -> (String, f64, f64) {
    let (w, h) = (p.map.width, p.map.height);
    let png = p.map_png();
    let font = (h.max(w) as f64 / 45.0).clamp(10.0, 28.0);
    let small = font * 0.8;
    let ticks = Ticks::of(p, w, h);
    let widest_y = ticks
        .ys
        .iter()
        .map(|&y| text::width(&tick_label(y, ticks.step), small, false))
        .fold(0.0, f64::max);
    let left = if ticks.ys.is_empty() {
        font * 0.5
    } else {
        widest_y + small * 1.2
    };
    let right = font * 1.5;
    let width = left + w as f64 + right;
    let text_width = width - font;
    let title = if p.title.is_empty() {
        Vec::new()
    } else {
        text::wrap(&p.title, font, true, text_width)
    };
    let legend: Vec<(Colour, Vec<String>)> = p
        .legend
        .iter()
        .map(|(c, t)| (*c, text::wrap(t, font, false, text_width - font * 1.5)))
        .collect();
    let count = title.len() + legend.iter().map(|(_, l)| l.len()).sum::<usize>();
    let band = if count == 0 {
        font * 0.5
    } else {
        font * (1.3 * count as f64 + 0.8)
    };
    let below = if ticks.xs.is_empty() {
        0.0
    } else {
        small * 1.6
    } + font * 2.2;
    let total = band + h as f64 + below;
    let mut s = String::new();
    let place = match at {
        None => r#"xmlns="http://www.w3.org/2000/svg""#.to_string(),
        Some([x, y]) => format!(r#"x="{x:.0}" y="{y:.0}""#),
    };
    let _ = writeln!(
        s,
        r#"<svg {place} viewBox="0 0 {width:.0} {total:.0}" width="{width:.0}" height="{total:.0}">"#
    );
    if !p.title.is_empty() {
        let _ = writeln!(s, "<title>{}</title>", text::escape(&p.title));
    }
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(s, r#"<g transform="translate({left:.1} {band:.1})">"#);
    let _ = writeln!(
        s,
        r#"<image width="{w}" height="{h}" style="image-rendering:pixelated" href="data:image/png;base64,{}"/>"#,
        base64(&png)
    );
    for shape in &p.shapes {
        shape_element(&mut s, p, shape);
    }
    ticks.draw(&mut s, p, (w, h), font);
    scale_bar(&mut s, p, (w, h), font, !ticks.xs.is_empty());
    s.push_str("</g>\n");
    title_and_legend(&mut s, font, &title, &legend);
    s.push_str("</svg>\n");
    (s, width, total)
}

/// One shape, in the map's pixels.
fn shape_element(s: &mut String, p: &Picture, shape: &Shape) {
    let res = p.map.meta.resolution;
    match shape {
        Shape::Line {
            points,
            colour,
            width,
            closed,
        } => {
            let tag = if *closed { "polygon" } else { "polyline" };
            let _ = writeln!(
                s,
                r#"<{tag} points="{}" fill="none" stroke="{}" stroke-width="{:.3}" stroke-linejoin="round" stroke-linecap="round"/>"#,
                points_attr(p, points),
                hex(*colour),
                width / res
            );
        }
        Shape::Circle {
            centre,
            radius,
            colour,
            filled,
        } => {
            let c = p.to_pixel(*centre);
            let paint = if *filled {
                format!(r#"fill="{}""#, hex(*colour))
            } else {
                format!(
                    r#"fill="none" stroke="{}" stroke-width="{:.3}""#,
                    hex(*colour),
                    0.06 / res
                )
            };
            let _ = writeln!(
                s,
                r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" {paint}/>"#,
                c[0],
                c[1],
                radius / res
            );
        }
        Shape::Polygon { points, colour } => {
            let _ = writeln!(
                s,
                r#"<polygon points="{}" fill="{}"/>"#,
                points_attr(p, points),
                hex(*colour)
            );
        }
    }
}

/// Ticks in metres along the map's left and bottom edges (none on a rotated map).
struct Ticks {
    step: f64,
    xs: Vec<f64>,
    ys: Vec<f64>,
}

impl Ticks {
    /// The ticks of `p`'s map, `w` × `h` pixels.
    fn of(p: &Picture, w: usize, h: usize) -> Ticks {
        let meta = &p.map.meta;
        let res = meta.resolution;
        let (x0, y0) = (meta.origin[0], meta.origin[1]);
        let (x1, y1) = (x0 + w as f64 * res, y0 + h as f64 * res);
        let step = nice_step((x1 - x0).max(y1 - y0), 6.0);
        let ticks = |lo: f64, hi: f64| -> Vec<f64> {
            let first = (lo / step).ceil() as i64;
            let last = (hi / step).floor() as i64;
            (first..=last).map(|i| i as f64 * step).collect()
        };
        let (xs, ys) = if meta.origin[2] == 0.0 {
            (ticks(x0, x1), ticks(y0, y1))
        } else {
            (Vec::new(), Vec::new())
        };
        Ticks { step, xs, ys }
    }

    /// The ticks and their labels, and the map's frame if there are any.
    fn draw(&self, s: &mut String, p: &Picture, (w, h): (usize, usize), font: f64) {
        let small = font * 0.8;
        let (x0, y0) = (p.map.meta.origin[0], p.map.meta.origin[1]);
        let tick = small * 0.5;
        let mut axes = String::new();
        for &x in &self.xs {
            let px = p.to_pixel([x, y0])[0];
            let _ = write!(axes, "M{px:.1},{h} v{tick:.1} ");
            let _ = writeln!(
                s,
                r#"<text x="{px:.1}" y="{:.1}" text-anchor="middle" font-family="{}" font-size="{small:.1}">{}</text>"#,
                h as f64 + tick + small,
                text::FAMILY,
                tick_label(x, self.step)
            );
        }
        for &y in &self.ys {
            let py = p.to_pixel([x0, y])[1];
            let _ = write!(axes, "M0,{py:.1} h{:.1} ", -tick);
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="end" font-family="{}" font-size="{small:.1}">{}</text>"#,
                -tick * 1.5,
                py + small * 0.35,
                text::FAMILY,
                tick_label(y, self.step)
            );
        }
        if !axes.is_empty() {
            let _ = writeln!(
                s,
                r#"<path d="{axes}" stroke="black" stroke-width="{:.2}" fill="none"/><rect width="{w}" height="{h}" fill="none" stroke="black" stroke-width="{:.2}"/>"#,
                font * 0.08,
                font * 0.06
            );
        }
    }
}

/// A scale bar under the map, about a fifth of its width (below the x ticks, if any).
fn scale_bar(s: &mut String, p: &Picture, (w, h): (usize, usize), font: f64, ticked: bool) {
    let small = font * 0.8;
    let res = p.map.meta.resolution;
    let bar_m = nice_step(w as f64 * res, 5.0);
    let bar = bar_m / res;
    let bar_y = h as f64 + if ticked { small * 1.6 } else { 0.0 } + font * 1.1;
    let _ = writeln!(
        s,
        r#"<path d="M0,{bar_y:.1} h{bar:.1} M0,{:.1} v{:.1} M{bar:.1},{:.1} v{:.1}" stroke="black" stroke-width="{:.2}" fill="none"/>"#,
        bar_y - font * 0.3,
        font * 0.6,
        bar_y - font * 0.3,
        font * 0.6,
        font * 0.15
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" font-family="{}" font-size="{small:.1}">{} m{}</text>"#,
        bar + font * 0.5,
        bar_y + small * 0.35,
        text::FAMILY,
        tick_label(bar_m, bar_m),
        if ticked { " (axes in metres)" } else { "" }
    );
}

/// The title's lines, then each legend entry's swatch and lines.
fn title_and_legend(s: &mut String, font: f64, title: &[String], legend: &[(Colour, Vec<String>)]) {
    let mut y = font * 1.3;
    lines(s, font * 0.5, y, font, true, title);
    y += title.len() as f64 * font * 1.3;
    for (colour, text_lines) in legend {
        let _ = writeln!(
            s,
            r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}"/>"#,
            font * 0.5,
            y - font * 0.8,
            font * 0.9,
            font * 0.8,
            hex(*colour)
        );
        lines(s, font * 2.0, y, font, false, text_lines);
        y += text_lines.len() as f64 * font * 1.3;
    }
}

fn points_attr(p: &Picture, points: &[[f64; 2]]) -> String {
    let mut out = String::new();
    for q in points {
        let px = p.to_pixel(*q);
        let _ = write!(out, "{:.2},{:.2} ", px[0], px[1]);
    }
    out.pop();
    out
}

fn hex(c: Colour) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(TABLE[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::base64;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), coded);
        }
    }
}
