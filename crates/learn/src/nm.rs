//! Nelder–Mead on the particle filter's objective: maximise Σₜ ln α over the weights in
//! [0, 1]^k (the paper's likelihood of all of a BAC's steps at once), from the non-negative
//! least-squares solution, with one restart from the best point. Deterministic.

use crate::data::BacData;
use crate::estimator::{Estimate, Estimator};
use crate::ls::LeastSquares;
use crate::score;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The Nelder–Mead estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NelderMead {
    /// Evaluations allowed per dimension and run.
    pub evaluations_per_dim: usize,
}

impl Default for NelderMead {
    fn default() -> Self {
        NelderMead {
            evaluations_per_dim: 400,
        }
    }
}

/// −Σ ln α over the samples, weights clamped into [0, 1].
fn cost(w: &[f64], data: &BacData) -> f64 {
    let w: Vec<f64> = w.iter().map(|x| x.clamp(0.0, 1.0)).collect();
    -data
        .samples
        .iter()
        .map(|s| score::alpha(&w, s).max(1e-300).ln())
        .sum::<f64>()
}

/// One Nelder–Mead run from `start` with initial steps of 0.25.
fn minimise(start: &[f64], data: &BacData, max_evaluations: usize) -> Vec<f64> {
    let k = start.len();
    let mut simplex: Vec<Vec<f64>> = vec![start.to_vec()];
    for i in 0..k {
        let mut p = start.to_vec();
        p[i] = if p[i] > 0.75 {
            p[i] - 0.25
        } else {
            p[i] + 0.25
        };
        simplex.push(p);
    }
    let mut values: Vec<f64> = simplex.iter().map(|p| cost(p, data)).collect();
    let mut evaluations = values.len();
    while evaluations < max_evaluations {
        let mut order: Vec<usize> = (0..=k).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        simplex = order.iter().map(|&i| simplex[i].clone()).collect();
        values = order.iter().map(|&i| values[i]).collect();
        if (values[k] - values[0]).abs() <= 1e-12 * (1.0 + values[0].abs()) {
            break;
        }
        let centroid: Vec<f64> = (0..k)
            .map(|j| simplex[..k].iter().map(|p| p[j]).sum::<f64>() / k as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> {
            (0..k)
                .map(|j| centroid[j] + t * (simplex[k][j] - centroid[j]))
                .collect()
        };
        let reflected = along(-1.0);
        let fr = cost(&reflected, data);
        evaluations += 1;
        if fr < values[0] {
            let expanded = along(-2.0);
            let fe = cost(&expanded, data);
            evaluations += 1;
            (simplex[k], values[k]) = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
        } else if fr < values[k - 1] {
            (simplex[k], values[k]) = (reflected, fr);
        } else {
            let contracted = if fr < values[k] {
                along(-0.5)
            } else {
                along(0.5)
            };
            let fc = cost(&contracted, data);
            evaluations += 1;
            if fc < values[k].min(fr) {
                (simplex[k], values[k]) = (contracted, fc);
            } else {
                // Shrink toward the best point.
                for i in 1..=k {
                    simplex[i] = (0..k)
                        .map(|j| simplex[0][j] + 0.5 * (simplex[i][j] - simplex[0][j]))
                        .collect();
                    values[i] = cost(&simplex[i], data);
                }
                evaluations += k;
            }
        }
    }
    let best = (0..=k)
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap_or(0);
    simplex[best].iter().map(|x| x.clamp(0.0, 1.0)).collect()
}

impl Estimator for NelderMead {
    fn name(&self) -> String {
        "Nelder–Mead on Σ ln α (from non-negative least squares, one restart)".to_string()
    }

    fn estimate(&self, data: &BacData, rng: &mut Xoshiro256PlusPlus) -> Estimate {
        let k = data.bac.active().len();
        let start = LeastSquares::default().estimate(data, rng).weights;
        let budget = self.evaluations_per_dim * k.max(1);
        let first = minimise(&start, data, budget);
        let second = minimise(&score::normalised(&first), data, budget);
        Estimate {
            weights: score::normalised(&second),
            spread: vec![f64::NAN; k],
            note: None,
        }
    }
}
