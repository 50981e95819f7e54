//! The quantities every estimator and the report share: the fused heading of a weight
//! vector, the paper's likelihood α = (2 − D)/2 with D the distance between the demonstrated
//! and the fused unit vectors, and the heading error in degrees.

use crate::data::Sample;

/// Σ wᵢ·vᵢ normalised, or `None` when it is zero (the primitives cancel).
pub fn fused(weights: &[f64], vectors: &[[f64; 2]]) -> Option<[f64; 2]> {
    let (mut x, mut y) = (0.0, 0.0);
    for (w, v) in weights.iter().zip(vectors) {
        x += w * v[0];
        y += w * v[1];
    }
    // Not hypot: these sums are small, and this runs for every particle at every update.
    let n = (x * x + y * y).sqrt();
    (n > 1e-12).then(|| [x / n, y / n])
}

/// D: distance between the demonstrated heading and the fused one; a zero fused vector
/// scores D = 1 (SPEC §4), so cancelling primitives cannot win.
pub fn distance(weights: &[f64], sample: &Sample) -> f64 {
    match fused(weights, &sample.vectors) {
        Some(f) => {
            let (dx, dy) = (f[0] - sample.target[0], f[1] - sample.target[1]);
            (dx * dx + dy * dy).sqrt()
        }
        None => 1.0,
    }
}

/// The paper's likelihood α = (2 − D)/2, in [0, 1].
pub fn alpha(weights: &[f64], sample: &Sample) -> f64 {
    (2.0 - distance(weights, sample)) / 2.0
}

/// Angle between the demonstrated heading and the heading the weights drive, degrees; a zero
/// fused vector drives straight on, as at run time.
pub fn heading_error_deg(weights: &[f64], sample: &Sample) -> f64 {
    let f = fused(weights, &sample.vectors).unwrap_or([1.0, 0.0]);
    let t = sample.target;
    let cross = f[0] * t[1] - f[1] * t[0];
    let dot = f[0] * t[0] + f[1] * t[1];
    cross.atan2(dot).abs().to_degrees()
}

/// The q-quantile (0…1) of `values`, by nearest rank; NaN for none.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// Scales weights so the largest is 1 (weights are known only up to a positive scale);
/// all-zero weights become all ones.
pub fn normalised(weights: &[f64]) -> Vec<f64> {
    let max = weights.iter().cloned().fold(0.0, f64::max);
    if max > 0.0 {
        weights.iter().map(|w| w / max).collect()
    } else {
        vec![1.0; weights.len()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(target_deg: f64, vectors: Vec<[f64; 2]>) -> Sample {
        let t = target_deg.to_radians();
        Sample {
            time: 0.0,
            vectors,
            target: [t.cos(), t.sin()],
        }
    }

    #[test]
    fn alpha_is_one_on_target_and_half_when_primitives_cancel() {
        let s = sample(0.0, vec![[1.0, 0.0], [-1.0, 0.0]]);
        assert_eq!(alpha(&[1.0, 0.0], &s), 1.0);
        assert_eq!(alpha(&[1.0, 1.0], &s), 0.5);
        assert_eq!(alpha(&[0.0, 1.0], &s), 0.0);
    }

    #[test]
    fn heading_error_is_the_angle_between_the_headings() {
        let s = sample(30.0, vec![[1.0, 0.0], [0.0, 1.0]]);
        assert!((heading_error_deg(&[1.0, 0.0], &s) - 30.0).abs() < 1e-9);
        let w = [30f64.to_radians().cos(), 30f64.to_radians().sin()];
        assert!(heading_error_deg(&w, &s) < 1e-9);
    }

    #[test]
    fn quantiles_by_nearest_rank() {
        let v = [5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.9), 5.0);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
