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
                width: 0.08,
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
        for s in &a.starts {
            let (sn, cs) = s.heading_deg.to_radians().sin_cos();
            let tip = [s.centre[0] + 1.2 * cs, s.centre[1] + 1.2 * sn];
            self.push(Shape::Circle {
                centre: s.centre,
                radius: 0.3,
                colour: Colour::START,
                filled: true,
            });
            self.push(Shape::Line {
                points: vec![s.centre, tip],
                colour: Colour::START,
                width: 0.12,
                closed: false,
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
            self.legend(Colour::START, "named start, heading");
        }
        self
    }

    /// Adds a route: its polyline (closed for a circuit) and a legend line.
    pub fn route(&mut self, c: &world::Circuit, colour: Colour, label: String) -> &mut Self {
        self.push(Shape::Line {
            points: c.waypoints.clone(),
            colour,
            width: 0.1,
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

    /// The map as an 8-bit grey image, top row first (north up).
    fn map_image(&self) -> (usize, usize, Vec<u8>) {
        let (w, h) = (self.map.width, self.map.height);
        let mut img = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                img[(h - 1 - y) * w + x] = Self::cell_grey(self.map.data[y * w + x]);
            }
        }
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
