//! Points and segments in the plane, metres: the few formulas the annotator, the routes, the
//! teacher and the judge share.

/// The point of the segment `a`–`b` nearest to `p` (`a` for a segment of no length).
pub fn closest_on_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let t = along(p, a, b);
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Distance from `p` to the segment `a`–`b`.
pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let t = along(p, a, b);
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// Where `p` projects on `a`–`b`, as a share of it held to [0, 1].
fn along(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length2 = dx * dx + dy * dy;
    if length2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_point_lies_on_the_segment_or_its_ends() {
        let (a, b) = ([0.0, 0.0], [4.0, 0.0]);
        assert_eq!(closest_on_segment([1.0, 2.0], a, b), [1.0, 0.0]);
        assert_eq!(closest_on_segment([-3.0, 1.0], a, b), a);
        assert_eq!(segment_distance([7.0, 4.0], a, b), 5.0);
        assert_eq!(segment_distance([2.0, -1.5], a, b), 1.5);
        assert_eq!(segment_distance([3.0, 4.0], a, a), 5.0);
    }
}
