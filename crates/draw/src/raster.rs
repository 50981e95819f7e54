//! PNG output: the figure's SVG rendered by resvg with the embedded font, so a PNG shows
//! exactly what its SVG shows — text included.
//!
//! resvg is built without its raster-image decoders (GIF, WebP, JPEG and their
//! dependencies); the only images in bfuse's SVGs are the PNG maps, which are painted here,
//! pixel for pixel, in their place in the drawing order: resvg draws every other node.
//! Groups that hold an image are walked rather than drawn whole, so they must carry no
//! opacity, mask or filter of their own (the draw crate writes none).

use crate::encode_png;
use resvg::tiny_skia::{self, FilterQuality, Pixmap, PixmapPaint, Transform};
use resvg::usvg;

/// The SVG document `svg` (written by this crate) as PNG bytes, `scale` pixels per user unit.
pub(crate) fn svg_to_png(svg: &str, scale: f32) -> Vec<u8> {
    let tree = usvg::Tree::from_str(svg, crate::text::options())
        .unwrap_or_else(|e| panic!("draw wrote an SVG that does not parse: {e}"));
    let size = tree.size();
    let (width, height) = (
        ((size.width() * scale).ceil() as u32).max(1),
        ((size.height() * scale).ceil() as u32).max(1),
    );
    let mut pixmap = Pixmap::new(width, height).expect("a figure has a size");
    pixmap.fill(tiny_skia::Color::WHITE);
    paint(
        tree.root(),
        Transform::from_scale(scale, scale),
        &mut pixmap,
    );
    let rgb: Vec<u8> = pixmap
        .pixels()
        .iter()
        .flat_map(|p| {
            let c = p.demultiply();
            [c.red(), c.green(), c.blue()]
        })
        .collect();
    encode_png(width as usize, height as usize, png::ColorType::Rgb, &rgb)
}

/// Whether `node` is or holds an image.
fn holds_image(node: &usvg::Node) -> bool {
    match node {
        usvg::Node::Image(_) => true,
        usvg::Node::Group(g) => g.children().iter().any(holds_image),
        _ => false,
    }
}

/// Draws `group`'s nodes in order: images painted from their PNG, cells kept sharp; the
/// rest by resvg.
fn paint(group: &usvg::Group, transform: Transform, pixmap: &mut Pixmap) {
    for node in group.children() {
        match node {
            usvg::Node::Group(g) if holds_image(node) => paint(g, transform, pixmap),
            usvg::Node::Image(image) => {
                if let usvg::ImageKind::PNG(data) = image.kind()
                    && let Some(picture) = decode(data)
                {
                    pixmap.draw_pixmap(
                        0,
                        0,
                        picture.as_ref(),
                        &PixmapPaint {
                            quality: FilterQuality::Nearest,
                            ..PixmapPaint::default()
                        },
                        transform.pre_concat(image.abs_transform()),
                        None,
                    );
                }
            }
            _ => {
                // render_node draws a node in its parent's frame, shifted to its bounding
                // box's corner (for a pixmap of its own): give it the frame, undo the shift.
                if let Some(bbox) = node.abs_layer_bounding_box() {
                    resvg::render_node(
                        node,
                        transform
                            .pre_concat(group.abs_transform())
                            .pre_translate(bbox.x(), bbox.y()),
                        &mut pixmap.as_mut(),
                    );
                }
            }
        }
    }
}

/// An 8-bit grey or RGB PNG (what this crate writes) as a pixmap.
fn decode(data: &[u8]) -> Option<Pixmap> {
    let mut reader = png::Decoder::new(std::io::Cursor::new(data))
        .read_info()
        .ok()?;
    let mut buffer = vec![0; reader.output_buffer_size()?];
    let info = reader.next_frame(&mut buffer).ok()?;
    let pixels = &buffer[..info.buffer_size()];
    let rgba: Vec<u8> = match (info.color_type, info.bit_depth) {
        (png::ColorType::Grayscale, png::BitDepth::Eight) => {
            pixels.iter().flat_map(|&g| [g, g, g, 255]).collect()
        }
        (png::ColorType::Rgb, png::BitDepth::Eight) => pixels
            .chunks_exact(3)
            .flat_map(|c| [c[0], c[1], c[2], 255])
            .collect(),
        _ => return None,
    };
    Pixmap::from_vec(rgba, tiny_skia::IntSize::from_wh(info.width, info.height)?)
}
