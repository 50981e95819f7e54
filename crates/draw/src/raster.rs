//! PNG output: the map scaled up, shapes rasterised with round brushes.

use crate::{Colour, Picture, Shape, encode_png};

struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: isize, y: isize, c: Colour) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = 3 * (y as usize * self.width + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&[c.0, c.1, c.2]);
        }
    }

    fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Colour) {
        let r = r.max(0.5);
        let (x0, x1) = ((cx - r).floor() as isize, (cx + r).ceil() as isize);
        let (y0, y1) = ((cy - r).floor() as isize, (cy + r).ceil() as isize);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.put(x, y, c);
                }
            }
        }
    }

    fn segment(&mut self, a: [f64; 2], b: [f64; 2], width: f64, c: Colour) {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let r = 0.5 * width;
        let steps = (len / r.clamp(0.5, 2.0)).ceil().max(1.0) as usize;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            self.disc(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), r, c);
        }
    }

    fn polygon(&mut self, pts: &[[f64; 2]], c: Colour) {
        let (ymin, ymax) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p[1]), hi.max(p[1]))
        });
        for y in ymin.floor() as isize..=ymax.ceil() as isize {
            let yc = y as f64 + 0.5;
            let mut xs: Vec<f64> = Vec::new();
            for i in 0..pts.len() {
                let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
                if (p[1] <= yc) != (q[1] <= yc) {
                    xs.push(p[0] + (yc - p[1]) / (q[1] - p[1]) * (q[0] - p[0]));
                }
            }
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks(2) {
                if let [x0, x1] = pair {
                    for x in x0.round() as isize..x1.round() as isize {
                        self.put(x, y, c);
                    }
                }
            }
        }
    }
}

pub(crate) fn render(p: &Picture, k: usize) -> Vec<u8> {
    let canvas = paint(p, k);
    encode_png(
        canvas.width,
        canvas.height,
        png::ColorType::Rgb,
        &canvas.rgb,
    )
}

/// Pictures side by side, `columns` to a row, on a white ground with a gap between them.
pub(crate) fn render_panels(pictures: &[Picture], columns: usize, k: usize) -> Vec<u8> {
    const GAP: usize = 8;
    let canvases: Vec<Canvas> = pictures.iter().map(|p| paint(p, k)).collect();
    let cell_w = canvases.iter().map(|c| c.width).max().unwrap_or(0);
    let cell_h = canvases.iter().map(|c| c.height).max().unwrap_or(0);
    let rows = canvases.len().div_ceil(columns);
    let width = columns * cell_w + (columns - 1) * GAP;
    let height = (rows * cell_h + rows.saturating_sub(1) * GAP).max(1);
    let mut rgb = vec![255u8; width * height * 3];
    for (i, c) in canvases.iter().enumerate() {
        let (x0, y0) = (
            (i % columns) * (cell_w + GAP),
            (i / columns) * (cell_h + GAP),
        );
        for y in 0..c.height {
            let from = &c.rgb[y * c.width * 3..(y + 1) * c.width * 3];
            let at = ((y0 + y) * width + x0) * 3;
            rgb[at..at + from.len()].copy_from_slice(from);
        }
    }
    encode_png(width.max(1), height, png::ColorType::Rgb, &rgb)
}

/// The picture rasterised, `k` pixels per map cell.
fn paint(p: &Picture, k: usize) -> Canvas {
    let (w, h, grey) = p.map_image();
    let mut canvas = Canvas {
        width: w * k,
        height: h * k,
        rgb: vec![0; w * h * k * k * 3],
    };
    for y in 0..h * k {
        for x in 0..w * k {
            let g = grey[(y / k) * w + x / k];
            let i = 3 * (y * w * k + x);
            canvas.rgb[i..i + 3].copy_from_slice(&[g, g, g]);
        }
    }
    let scale = k as f64;
    let px = |q: [f64; 2]| {
        let c = p.to_pixel(q);
        [c[0] * scale, c[1] * scale]
    };
    let cells = |m: f64| m / p.map.meta.resolution * scale;
    for shape in &p.shapes {
        match shape {
            Shape::Line {
                points,
                colour,
                width,
                closed,
            } => {
                let n = points.len();
                let segments = if *closed { n } else { n.saturating_sub(1) };
                for i in 0..segments {
                    canvas.segment(
                        px(points[i]),
                        px(points[(i + 1) % n]),
                        cells(*width).max(1.0),
                        *colour,
                    );
                }
            }
            Shape::Circle {
                centre,
                radius,
                colour,
                filled,
            } => {
                let c = px(*centre);
                let r = cells(*radius);
                if *filled {
                    canvas.disc(c[0], c[1], r, *colour);
                } else {
                    let steps = (r * 6.3).ceil().max(12.0) as usize;
                    for i in 0..steps {
                        let a0 = i as f64 / steps as f64 * std::f64::consts::TAU;
                        let a1 = (i + 1) as f64 / steps as f64 * std::f64::consts::TAU;
                        let p0 = [c[0] + r * a0.cos(), c[1] + r * a0.sin()];
                        let p1 = [c[0] + r * a1.cos(), c[1] + r * a1.sin()];
                        canvas.segment(p0, p1, cells(0.06).max(1.0), *colour);
                    }
                }
            }
            Shape::Polygon { points, colour } => {
                let pts: Vec<[f64; 2]> = points.iter().map(|q| px(*q)).collect();
                canvas.polygon(&pts, *colour);
            }
        }
    }
    canvas
}
