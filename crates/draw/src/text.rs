//! Text: the embedded font, measuring a label as the PNG renderer will draw it, and
//! wrapping it to a width.
//!
//! Figures are written as SVG and rendered to PNG by resvg with the font embedded here
//! (DejaVu Sans, `fonts/NOTICE.md`), so a PNG has the same text on every machine. Widths are
//! measured by shaping the label with that font, the way the PNG will show it; a browser
//! showing the SVG falls back to its own sans-serif, which is no wider.

use resvg::usvg;
use std::sync::OnceLock;

/// The font family every figure names.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";

const REGULAR: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
const BOLD: &[u8] = include_bytes!("../fonts/DejaVuSans-Bold.ttf");

/// How SVG is read: the embedded fonts only, and no file is ever opened (an `href` that is
/// not a `data:` URL is ignored).
pub(crate) fn options() -> &'static usvg::Options<'static> {
    static OPTIONS: OnceLock<usvg::Options<'static>> = OnceLock::new();
    OPTIONS.get_or_init(|| {
        let mut options = usvg::Options {
            font_family: "DejaVu Sans".to_string(),
            ..usvg::Options::default()
        };
        options.image_href_resolver.resolve_string = Box::new(|_, _| None);
        let fonts = options.fontdb_mut();
        fonts.load_font_data(REGULAR.to_vec());
        fonts.load_font_data(BOLD.to_vec());
        fonts.set_sans_serif_family("DejaVu Sans");
        options
    })
}

/// The width of `text` at `size` (user units), as drawn.
pub(crate) fn width(text: &str, size: f64, bold: bool) -> f64 {
    if text.trim().is_empty() {
        return 0.0;
    }
    let svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="100000" height="1000"><text x="0" y="500" font-family="{FAMILY}" font-size="{size}"{}>{}</text></svg>"#,
        if bold { r#" font-weight="bold""# } else { "" },
        escape(text)
    );
    usvg::Tree::from_str(&svg, options())
        .ok()
        .and_then(|tree| tree.root().abs_bounding_box().map(|r| f64::from(r.width())))
        .unwrap_or(0.0)
}

/// `text` broken into lines no wider than `max_width`: at spaces, and after `+` and `,`
/// (a BAC's primitive list breaks between primitives). A word wider than the line stays
/// whole on its own line.
pub(crate) fn wrap(text: &str, size: f64, bold: bool, max_width: f64) -> Vec<String> {
    let mut pieces: Vec<String> = Vec::new();
    let mut piece = String::new();
    for c in text.chars() {
        piece.push(c);
        if matches!(c, ' ' | '+' | ',') {
            pieces.push(std::mem::take(&mut piece));
        }
    }
    if !piece.is_empty() {
        pieces.push(piece);
    }
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for piece in pieces {
        let candidate = format!("{line}{piece}");
        if !line.is_empty() && width(candidate.trim_end(), size, bold) > max_width {
            lines.push(line.trim_end().to_string());
            line = piece.trim_start().to_string();
        } else {
            line = candidate;
        }
    }
    if !line.trim().is_empty() || lines.is_empty() {
        lines.push(line.trim_end().to_string());
    }
    lines
}

/// Text for an SVG element's content or attribute.
pub(crate) fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_grow_with_the_text_and_the_size() {
        let short = width("ROF", 12.0, false);
        assert!(short > 10.0, "{short}");
        assert!(width("ROF+AOS_L", 12.0, false) > short);
        assert!((width("ROF", 24.0, false) / short - 2.0).abs() < 0.05);
        assert!(width("ROF", 12.0, true) > short);
    }

    #[test]
    fn wrapped_lines_fit_and_keep_every_character() {
        let bac =
            "ROF+ROR+AOS_L+AOS_R+AO_L+AO_R+ROT_L+ROT_R+RONT_L+RONT_R+RON_L+RON_R+AON_L+AON_R (12%)";
        let lines = wrap(bac, 12.0, false, 200.0);
        assert!(lines.len() > 2, "{lines:?}");
        for l in &lines {
            assert!(width(l, 12.0, false) <= 200.0, "{l}");
        }
        assert_eq!(lines.concat().replace(' ', ""), bac.replace(' ', ""));
        assert_eq!(wrap("short", 12.0, false, 200.0), vec!["short".to_string()]);
    }
}
