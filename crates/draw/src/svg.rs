//! SVG output: the map as an embedded PNG, shapes as vector elements, a legend.

use crate::{Colour, Picture, Shape, encode_png};
use std::fmt::Write;

pub(crate) fn render(p: &Picture) -> String {
    element(p, None).0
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

/// The picture as an `<svg>` element: a whole document, or (`at` given) one nested at that
/// offset; with its width and height.
fn element(p: &Picture, at: Option<[f64; 2]>) -> (String, f64, f64) {
    let (w, h, grey) = p.map_image();
    let png = encode_png(w, h, png::ColorType::Grayscale, &grey);
    let res = p.map.meta.resolution;
    // The title and legend sit in a band above the map, so they hide nothing.
    // Sans-serif glyphs average about 0.55 em; legend lines also carry a swatch (2.5 em).
    let longest = p
        .legend
        .iter()
        .map(|(_, t)| t.chars().count() as f64 * 0.55 + 2.5)
        .chain(std::iter::once(p.title.chars().count() as f64 * 0.6 + 1.0))
        .fold(0.0, f64::max);
    let font = (h as f64 / 45.0)
        .clamp(10.0, 28.0)
        .min((w as f64 - 8.0) / longest);
    let lines = p.legend.len() + usize::from(!p.title.is_empty());
    let band = if lines == 0 {
        0.0
    } else {
        font * (1.3 * lines as f64 + 0.8)
    };
    let total = h as f64 + band;
    let mut s = String::new();
    let place = match at {
        None => r#"xmlns="http://www.w3.org/2000/svg""#.to_string(),
        Some([x, y]) => format!(r#"x="{x:.0}" y="{y:.0}""#),
    };
    let _ = writeln!(
        s,
        r#"<svg {place} viewBox="0 0 {w} {total:.0}" width="{w}" height="{total:.0}">"#
    );
    if !p.title.is_empty() {
        let _ = writeln!(s, "<title>{}</title>", escape(&p.title));
    }
    let _ = writeln!(s, r#"<rect width="{w}" height="{band:.0}" fill="white"/>"#);
    let _ = writeln!(s, r#"<g transform="translate(0 {band:.0})">"#);
    let _ = writeln!(
        s,
        r#"<image width="{w}" height="{h}" style="image-rendering:pixelated" href="data:image/png;base64,{}"/>"#,
        base64(&png)
    );
    for shape in &p.shapes {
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
    s.push_str("</g>\n");
    let mut y = 4.0 + font * 1.2;
    if !p.title.is_empty() {
        let _ = writeln!(
            s,
            r#"<text x="{:.0}" y="{y:.1}" font-family="sans-serif" font-size="{font:.1}" font-weight="bold">{}</text>"#,
            font * 0.5,
            escape(&p.title)
        );
        y += font * 1.3;
    }
    for (colour, text) in &p.legend {
        let _ = writeln!(
            s,
            r#"<rect x="{:.0}" y="{:.1}" width="{font:.1}" height="{:.1}" fill="{}"/><text x="{:.0}" y="{y:.1}" font-family="sans-serif" font-size="{font:.1}">{}</text>"#,
            font * 0.5,
            y - font * 0.8,
            font * 0.8,
            hex(*colour),
            font * 2.0,
            escape(text)
        );
        y += font * 1.3;
    }
    s.push_str("</svg>\n");
    (s, w as f64, total)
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

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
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
