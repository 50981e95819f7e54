//! Small 2-D vector helpers shared by the primitives and the fusion.
//!
//! Every helper treats `v` and its mirror `(v.x, −v.y)` with the same operations in the same
//! order, so mirroring commutes with them bit for bit.

/// `v` scaled to unit length; zero (and anything non-finite) stays zero.
pub(crate) fn normalize(v: [f64; 2]) -> [f64; 2] {
    let [x, y] = v;
    let squared = x * x + y * y;
    if squared.is_normal() {
        let inverse = 1.0 / squared.sqrt();
        return [x * inverse, y * inverse];
    }
    // Too small or too large to square safely (or zero, or NaN): rescale first.
    let scale = x.abs().max(y.abs());
    if !(scale > 0.0 && x.is_finite() && y.is_finite()) {
        return [0.0, 0.0];
    }
    let (x, y) = (x / scale, y / scale);
    let length = (x * x + y * y).sqrt();
    [x / length, y / length]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn zero_and_non_finite_stay_zero() {
        assert_eq!(normalize([0.0, 0.0]), [0.0, 0.0]);
        assert_eq!(normalize([f64::NAN, 1.0]), [0.0, 0.0]);
        assert_eq!(normalize([f64::INFINITY, 1.0]), [0.0, 0.0]);
    }

    proptest! {
        #[test]
        fn unit_length_at_any_scale(x in -1e300..1e300f64, y in -1e300..1e300f64, e in -300i32..300) {
            let v = normalize([x * 10f64.powi(e), y * 10f64.powi(e)]);
            let length = (v[0] * v[0] + v[1] * v[1]).sqrt();
            prop_assert!(length == 0.0 || (length - 1.0).abs() < 1e-15);
            let m = normalize([x, -y]);
            let w = normalize([x, y]);
            prop_assert_eq!(m[0].to_bits(), w[0].to_bits());
            prop_assert_eq!(m[1].to_bits(), (-w[1]).to_bits());
        }
    }
}
