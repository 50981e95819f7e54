//! Pictures of worlds and runs, and the charts of the report.
//!
//! A [`Picture`] is a map plus a list of [`Shape`]s in world coordinates (metres), with a
//! title and a legend. It is written as SVG — the map embedded as a PNG image, shapes as
//! vector elements, the title and legend wrapped to the width above it, ticks in metres
//! around it and a scale bar below — and its PNG is that SVG rendered (resvg, with an
//! embedded font), so both formats show the same shapes and the same text.
//! [`Picture::annotate`] adds a world's junctions, starts and tours; [`Picture::robot`] the
//! footprint and heading of a pose. [`chart`] draws bar and line charts in the same style.

pub mod chart;
mod raster;
mod svg;
mod text;

use robot::{Body, Pose};
use world::OccupancyMap;
use world::annotations::{Annotations, JunctionKind};

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Colour(pub u8, pub u8, pub u8);

impl Colour {
    /// The trajectory red of the paper's figures.
    pub const RED: Colour = Colour(214, 39, 40);
    /// Laser rays.
    pub const LASER: Colour = Colour(31, 119, 180);
    /// The robot body.
    pub const ROBOT: Colour = Colour(44, 160, 44);
    /// Tours and circuits.
    pub const TOUR: Colour = Colour(148, 103, 189);
    /// Start regions.
    pub const START: Colour = Colour(255, 127, 14);
}

/// A drawable element in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// An open (or, when `closed`, closed) line.
    Line {
        /// Vertices, metres.
        points: Vec<[f64; 2]>,
        /// Stroke colour.
        colour: Colour,
        /// Stroke width, metres.
        width: f64,
        /// Whether the last point joins the first.
        closed: bool,
    },
    /// A circle outline, or a disc when `filled`.
    Circle {
        /// Centre, metres.
        centre: [f64; 2],
        /// Radius, metres.
        radius: f64,
        /// Colour.
        colour: Colour,
        /// Whether to fill it.
        filled: bool,
    },
    /// A filled polygon.
    Polygon {
        /// Vertices, metres.
        points: Vec<[f64; 2]>,
        /// Fill colour.
        colour: Colour,
    },
}

/// Several pictures as one SVG figure, `columns` to a row (at least 1), each with its
/// title and legend.
pub fn panels_svg(pictures: &[Picture], columns: usize) -> String {
    svg::render_panels(pictures, columns.max(1))
}

/// Several pictures as one PNG figure, `columns` to a row (at least 1), `pixels_per_cell`
/// pixels per map cell: [`panels_svg`] rendered.
pub fn panels_png(pictures: &[Picture], columns: usize, pixels_per_cell: usize) -> Vec<u8> {
    raster::svg_to_png(
        &panels_svg(pictures, columns),
        pixels_per_cell.max(1) as f32,
    )
}

/// A map with shapes on it and a legend.
#[derive(Debug, Clone)]
pub struct Picture<'m> {
    map: &'m OccupancyMap,
    shapes: Vec<Shape>,
    legend: Vec<(Colour, String)>,
    /// Title, above the map (wrapped to its width).
    pub title: String,
}

impl<'m> Picture<'m> {
    /// A picture of `map` alone.
    pub fn new(map: &'m OccupancyMap) -> Self {
        Picture {
            map,
            shapes: Vec::new(),
            legend: Vec::new(),
            title: String::new(),
        }
    }

    /// The map's longer side, metres.
    fn span(&self) -> f64 {
        self.map.width.max(self.map.height) as f64 * self.map.meta.resolution
    }

    /// A route's line width, metres: 10 cm, wider on a large map (a 600th of its span) so
    /// that it stays visible when shown scaled to a screen.
    fn route_width(&self) -> f64 {
        (self.span() / 600.0).max(0.1)
    }

    /// The map's cell size, metres.
    pub fn resolution(&self) -> f64 {
        self.map.meta.resolution
    }

    /// Adds a shape.
    pub fn push(&mut self, shape: Shape) -> &mut Self {
        self.shapes.push(shape);
        self
    }

    /// Adds a legend entry (wrapped to the picture's width).
    pub fn legend(&mut self, colour: Colour, text: impl Into<String>) -> &mut Self {
        self.legend.push((colour, text.into()));
        self
    }

    /// Adds a polyline path, e.g. a trajectory.
    pub fn path(&mut self, points: Vec<[f64; 2]>, colour: Colour, width: f64) -> &mut Self {
        self.push(Shape::Line {
            points,
            colour,
            width,
            closed: false,
        })
    }

    /// Adds the robot's footprint and a heading tick at `pose`.
    pub fn robot(&mut self, pose: &Pose, body: &Body) -> &mut Self {
        let (hl, hw) = (0.5 * body.length, 0.5 * body.width);
        let corners = [[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]];
        let points = corners.iter().map(|&c| pose.transform(c)).collect();
        self.push(Shape::Polygon {
            points,
            colour: Colour::ROBOT,
        });
        let tip = pose.transform([hl + 0.25, 0.0]);
        self.push(Shape::Line {
            points: vec![[pose.x, pose.y], tip],
            colour: Colour(0, 0, 0),
            width: 0.06,
            closed: false,
        })
    }

    /// Adds laser rays from `origin` at world angles with their ranges.
    pub fn rays(&mut self, origin: [f64; 2], angles: &[f64], ranges: &[f64]) -> &mut Self {
        for (a, r) in angles.iter().zip(ranges) {
            let end = [origin[0] + r * a.cos(), origin[1] + r * a.sin()];
            self.push(Shape::Line {
                points: vec![origin, end],
                colour: Colour::LASER,
                width: 0.015,
                closed: false,
            });
        }
        self
    }

    /// Adds a world's annotations: tours, junction regions coloured by kind, starts.
    pub fn annotate(&mut self, a: &Annotations) -> &mut Self {
        for c in a.circuits.iter().filter(|c| c.tour) {
            self.push(Shape::Line {
                points: c.waypoints.clone(),
                colour: Colour::TOUR,
                width: 0.8 * self.route_width(),
                closed: true,
            });
        }
        let kind_colour = |k| match k {
            JunctionKind::T => Colour(23, 190, 207),
            JunctionKind::Y => Colour(227, 119, 194),
            JunctionKind::X => Colour(127, 127, 127),
        };
        for j in &a.junctions {
            let colour = kind_colour(j.kind);
            self.push(Shape::Circle {
                centre: j.centre,
                radius: j.radius,
                colour,
                filled: false,
            });
            for b in &j.branches_deg {
                let (s, c) = b.to_radians().sin_cos();
                let end = [
                    j.centre[0] + 0.8 * j.radius * c,
                    j.centre[1] + 0.8 * j.radius * s,
                ];
                self.push(Shape::Line {
                    points: vec![j.centre, end],
                    colour,
                    width: 0.1,
                    closed: false,
                });
            }
        }
        let open = Colour(188, 189, 34);
        for o in &a.open_areas {
            self.push(Shape::Circle {
                centre: o.centre,
                radius: o.radius,
                colour: open,
                filled: false,
            });
        }
        if !a.open_areas.is_empty() {
            self.legend(open, "open area (wider than a corridor)");
        }
        // A start is a dot with a pointer: a line along a tour would hide in it. Both grow
        // with a large map, so that they stay visible when it is shown scaled to a screen.
        let size = (self.span() / 200.0).max(0.3);
        for s in &a.starts {
            let (sn, cs) = s.heading_deg.to_radians().sin_cos();
            let at = |ahead: f64, left: f64| {
                [
                    s.centre[0] + ahead * cs - left * sn,
                    s.centre[1] + ahead * sn + left * cs,
                ]
            };
            self.push(Shape::Circle {
                centre: s.centre,
                radius: size,
                colour: Colour::START,
                filled: true,
            });
            self.push(Shape::Polygon {
                points: vec![at(0.0, size), at(3.0 * size, 0.0), at(0.0, -size)],
                colour: Colour::START,
            });
        }
        // The legend names what the picture shows, and nothing it does not.
        if a.circuits.iter().any(|c| c.tour) {
            self.legend(Colour::TOUR, "tour (clockwise and counter-clockwise)");
        }
        for (kind, text) in [
            (JunctionKind::T, "T junction, branch directions"),
            (JunctionKind::Y, "Y junction (45° branch)"),
            (JunctionKind::X, "crossing"),
        ] {
            if a.junctions.iter().any(|j| j.kind == kind) {
                self.legend(kind_colour(kind), text);
            }
        }
        if !a.starts.is_empty() {
            self.legend(Colour::START, "named start, pointing its heading");
        }
        self
    }

    /// Adds a route: its polyline (closed for a circuit) and a legend line.
    pub fn route(&mut self, c: &world::Circuit, colour: Colour, label: String) -> &mut Self {
        self.push(Shape::Line {
            points: c.waypoints.clone(),
            colour,
            width: self.route_width(),
            closed: !c.open,
        });
        self.legend(colour, label)
    }

    /// The picture as an SVG document.
    pub fn to_svg(&self) -> String {
        svg::render(self)
    }

    /// The picture as PNG bytes, `pixels_per_cell` pixels per map cell (at least 1): the
    /// SVG rendered.
    pub fn to_png(&self, pixels_per_cell: usize) -> Vec<u8> {
        raster::svg_to_png(&self.to_svg(), pixels_per_cell.max(1) as f32)
    }

    /// Map cell → grey level: free white, obstacle dark, unknown light grey.
    fn cell_grey(value: i8) -> u8 {
        match value {
            0 => 255,
            100 => 40,
            v if v > 0 => 255 - (v as u16 * 215 / 100) as u8,
            _ => 205,
        }
    }

    /// The map as an 8-bit grey image, top row first (north up), its thin walls inked
    /// ([`ink_thin_walls`]).
    fn map_image(&self) -> (usize, usize, Vec<u8>) {
        let (w, h) = (self.map.width, self.map.height);
        let mut img = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                img[(h - 1 - y) * w + x] = Self::cell_grey(self.map.data[y * w + x]);
            }
        }
        ink_thin_walls(&mut img, w, h);
        (w, h, img)
    }

    /// World metres → map pixel coordinates (x right, y down), fractional.
    fn to_pixel(&self, p: [f64; 2]) -> [f64; 2] {
        let m = &self.map.meta;
        let (s, c) = m.origin[2].sin_cos();
        let (dx, dy) = (p[0] - m.origin[0], p[1] - m.origin[1]);
        let gx = (c * dx + s * dy) / m.resolution;
        let gy = (-s * dx + c * dy) / m.resolution;
        [gx, self.map.height as f64 - gy]
    }
}

/// Grey levels at or below this are a wall's: an occupied cell, or one likelier occupied
/// than free.
const WALL_GREY: u8 = 147;

/// Thickens walls drawn one or a few cells thin (a floor plan's lines) in a grey image of
/// `w` × `h`, so that they stay visible when a picture wider than a screen is shown scaled
/// to it: a wall pixel whose horizontal or vertical run of wall pixels is under `2r + 1`
/// paints its `(2r + 1)²` square, with `r` one pixel per 1,000 of the longer side. Thicker
/// walls and blocks are left as they are; a wall's centre line stays where it is, so a
/// page that places the image by the map's origin still finds walls where they are.
fn ink_thin_walls(img: &mut [u8], w: usize, h: usize) {
    let r = w.max(h) / 1000;
    if r == 0 {
        return;
    }
    let thick = 2 * r + 1;
    let wall = |i: usize| img[i] <= WALL_GREY;
    // The run through pixel `i` (at `at` of `len` along `step`), counted up to `thick`.
    let run = |i: usize, step: usize, len: usize, at: usize| {
        let before = (1..=at.min(thick))
            .take_while(|k| wall(i - k * step))
            .count();
        let after = (1..(len - at).min(thick))
            .take_while(|k| wall(i + k * step))
            .count();
        before + 1 + after
    };
    let thin: Vec<(usize, usize, u8)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let i = y * w + x;
            wall(i) && (run(i, 1, w, x) < thick || run(i, w, h, y) < thick)
        })
        .map(|(x, y)| (x, y, img[y * w + x]))
        .collect();
    for (x, y, grey) in thin {
        for yy in y.saturating_sub(r)..(y + r + 1).min(h) {
            for xx in x.saturating_sub(r)..(x + r + 1).min(w) {
                let cell = &mut img[yy * w + xx];
                *cell = (*cell).min(grey);
            }
        }
    }
}

/// Encodes an 8-bit grey or RGB image as PNG.
fn encode_png(width: usize, height: usize, colour: png::ColorType, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(colour);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().expect("in-memory PNG header");
        writer.write_image_data(data).expect("in-memory PNG data");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PNG's height (RGB, as this crate writes) and its rows that hold a dark pixel.
    fn dark_rows(png_bytes: &[u8]) -> (usize, Vec<usize>) {
        let mut reader = png::Decoder::new(std::io::Cursor::new(png_bytes))
            .read_info()
            .unwrap();
        let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buffer).unwrap();
        let row = info.width as usize * 3;
        let dark = (0..info.height as usize)
            .filter(|y| buffer[y * row..(y + 1) * row].iter().any(|&v| v < 100))
            .collect();
        (info.height as usize, dark)
    }

    /// An image of `w` × `h` white pixels with a one-pixel wall on row 10 and a 40-pixel
    /// block in the corner, inked.
    fn inked(w: usize, h: usize) -> Vec<u8> {
        let mut img = vec![255u8; w * h];
        img[10 * w..11 * w].fill(40);
        for y in h - 40..h {
            img[y * w + w - 40..(y + 1) * w].fill(40);
        }
        ink_thin_walls(&mut img, w, h);
        img
    }

    #[test]
    fn a_line_drawn_wall_is_inked_to_a_thousandth_of_a_large_picture_each_side() {
        let (w, h) = (3200, 200);
        let img = inked(w, h);
        let dark_rows: Vec<usize> = (0..h).filter(|y| img[y * w + 100] < 128).collect();
        // r = 3200 / 1000 = 3: the wall on row 10 is 7 rows thick, centred where it was.
        assert_eq!(dark_rows, (7..=13).collect::<Vec<_>>());
        // The block's edge, thicker than 7 pixels, stays where it is.
        assert!(img[(h - 41) * w + w - 20] > 200 && img[(h - 40) * w + w - 41] > 200);
    }

    #[test]
    fn a_picture_under_a_thousand_pixels_keeps_its_walls_as_they_are() {
        let (w, h) = (900, 100);
        let img = inked(w, h);
        let dark_rows = (0..h).filter(|y| img[y * w + 100] < 128).count();
        assert_eq!(dark_rows, 1);
    }

    /// Regression: a start's heading was a line along the tour it sits on, hidden in it.
    #[test]
    fn every_start_points_its_heading_with_a_pointer_wider_than_a_tour_line() {
        let world = world::World::builtin("office").unwrap();
        let annotations = world.annotations.as_ref().unwrap();
        let mut picture = Picture::new(&world.map);
        picture.annotate(annotations);
        let pointers: Vec<&Vec<[f64; 2]>> = picture
            .shapes
            .iter()
            .filter_map(|shape| match shape {
                Shape::Polygon { points, colour } if *colour == Colour::START => Some(points),
                _ => None,
            })
            .collect();
        assert_eq!(pointers.len(), annotations.starts.len());
        for (start, points) in annotations.starts.iter().zip(pointers) {
            let (sin, cos) = start.heading_deg.to_radians().sin_cos();
            let ahead =
                |p: [f64; 2]| (p[0] - start.centre[0]) * cos + (p[1] - start.centre[1]) * sin;
            assert!((ahead(points[1]) - 0.9).abs() < 1e-9, "the tip 0.9 m ahead");
            let base = (points[0][0] - points[2][0]).hypot(points[0][1] - points[2][1]);
            assert!(base > 5.0 * picture.route_width(), "{base} m wide");
        }
    }

    #[test]
    fn the_png_shows_the_title_and_legend_above_the_map() {
        let map = world::World::builtin("office").unwrap().map;
        let mut picture = Picture::new(&map);
        let (bare_height, bare) = dark_rows(&picture.to_png(1));
        picture.title = "A title".into();
        picture.legend(Colour::RED, "a legend entry");
        let (height, titled) = dark_rows(&picture.to_png(1));
        let band = height - bare_height;
        assert!(band > 20, "two lines of text above the map: {band} px");
        assert!(bare[0] > 2, "nothing dark above the bare map");
        let text_rows = titled.iter().filter(|&&y| y < band).count();
        assert!(
            text_rows > 10,
            "the title and legend are drawn: {text_rows} rows"
        );
    }
}
