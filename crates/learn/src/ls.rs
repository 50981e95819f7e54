//! Linear least squares (the paper's "works well for few primitives"): the weights w that
//! make Σ wᵢ·vᵢ closest to the demonstrated unit heading over all of a BAC's steps,
//! min Σₜ |Σᵢ wᵢ vᵢₜ − V_rₜ|², solved on the k × k normal equations. Non-negative by default
//! (Lawson–Hanson active set); the unconstrained solution clips negative weights to 0 and
//! says so (SPEC §10).

use crate::data::BacData;
use crate::estimator::{Estimate, Estimator};
use crate::score;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The least-squares estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LeastSquares {
    /// Constrain the weights to be ≥ 0 (default) instead of clipping afterwards.
    pub non_negative: bool,
}

impl Default for LeastSquares {
    fn default() -> Self {
        LeastSquares { non_negative: true }
    }
}

/// AᵀA and Aᵀb of the stacked x and y equations.
fn normal_equations(data: &BacData) -> (Vec<Vec<f64>>, Vec<f64>) {
    let k = data.bac.active().len();
    let mut ata = vec![vec![0.0; k]; k];
    let mut atb = vec![0.0; k];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    for s in &data.samples {
        for (i, (row, b)) in ata.iter_mut().zip(atb.iter_mut()).enumerate() {
            *b += dot(s.vectors[i], s.target);
            for (cell, vj) in row.iter_mut().zip(&s.vectors) {
                *cell += dot(s.vectors[i], *vj);
            }
        }
    }
    // A whisper of ridge: dependent primitives (SPEC §3) make AᵀA singular.
    let ridge = 1e-9 * (0..k).map(|i| ata[i][i]).sum::<f64>().max(1e-12);
    for (i, row) in ata.iter_mut().enumerate() {
        row[i] += ridge;
    }
    (ata, atb)
}

/// Solves the square system `m x = b` by Gaussian elimination with partial pivoting.
fn solve(mut m: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&a, &c| m[a][col].abs().total_cmp(&m[c][col].abs()))
            .unwrap_or(col);
        m.swap(col, pivot);
        b.swap(col, pivot);
        let d = m[col][col];
        if d.abs() < 1e-300 {
            continue;
        }
        let pivot_row = m[col].clone();
        for row in col + 1..n {
            let f = m[row][col] / d;
            for (cell, p) in m[row].iter_mut().zip(&pivot_row).skip(col) {
                *cell -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|c| m[row][c] * x[c]).sum();
        x[row] = if m[row][row].abs() < 1e-300 {
            0.0
        } else {
            (b[row] - s) / m[row][row]
        };
    }
    x
}

/// The unconstrained solution restricted to the `passive` coordinates (others 0).
fn solve_on(ata: &[Vec<f64>], atb: &[f64], passive: &[usize], k: usize) -> Vec<f64> {
    let m = passive
        .iter()
        .map(|&i| passive.iter().map(|&j| ata[i][j]).collect())
        .collect();
    let b = passive.iter().map(|&i| atb[i]).collect();
    let sub = solve(m, b);
    let mut x = vec![0.0; k];
    for (&i, v) in passive.iter().zip(sub) {
        x[i] = v;
    }
    x
}

/// Lawson–Hanson non-negative least squares on the normal equations.
fn nnls(ata: &[Vec<f64>], atb: &[f64]) -> Vec<f64> {
    const TOL: f64 = 1e-12;
    let k = atb.len();
    let mut x = vec![0.0; k];
    let mut passive: Vec<usize> = Vec::new();
    let gradient = |x: &[f64]| -> Vec<f64> {
        (0..k)
            .map(|i| atb[i] - (0..k).map(|j| ata[i][j] * x[j]).sum::<f64>())
            .collect()
    };
    for _ in 0..3 * k + 3 {
        let g = gradient(&x);
        let Some(j) = (0..k)
            .filter(|i| !passive.contains(i) && g[*i] > TOL)
            .max_by(|&a, &b| g[a].total_cmp(&g[b]))
        else {
            break;
        };
        passive.push(j);
        for _ in 0..3 * k + 3 {
            let s = solve_on(ata, atb, &passive, k);
            if passive.iter().all(|&i| s[i] > TOL) {
                x = s;
                break;
            }
            // Step from x toward s as far as feasibility allows, then drop the zeros.
            let alpha = passive
                .iter()
                .filter(|&&i| s[i] <= TOL)
                .map(|&i| x[i] / (x[i] - s[i]))
                .fold(1.0, f64::min);
            for (xi, si) in x.iter_mut().zip(&s) {
                *xi += alpha * (si - *xi);
            }
            passive.retain(|&i| x[i] > TOL);
            for (i, xi) in x.iter_mut().enumerate() {
                if !passive.contains(&i) {
                    *xi = 0.0;
                }
            }
        }
    }
    x
}

impl Estimator for LeastSquares {
    fn name(&self) -> String {
        if self.non_negative {
            "least squares (non-negative)".to_string()
        } else {
            "least squares (unconstrained, negative weights clipped to 0)".to_string()
        }
    }

    fn estimate(&self, data: &BacData, _rng: &mut Xoshiro256PlusPlus) -> Estimate {
        let (ata, atb) = normal_equations(data);
        let k = atb.len();
        let mut note = None;
        let raw = if self.non_negative {
            nnls(&ata, &atb)
        } else {
            let x = solve(ata, atb);
            let negative = x.iter().filter(|v| **v < 0.0).count();
            if negative > 0 {
                note = Some(format!("{negative} negative weight(s) clipped to 0"));
            }
            x.into_iter().map(|v| v.max(0.0)).collect()
        };
        if raw.iter().all(|v| *v <= 0.0) {
            note = Some("no positive solution: equal weights".to_string());
        }
        Estimate {
            weights: score::normalised(&raw),
            spread: vec![f64::NAN; k],
            note,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nnls_matches_a_known_solution_and_stays_non_negative() {
        // min |A x − b|² with A = I₂ stacked, b = (1, −1): x = (1, 0) under x ≥ 0.
        let ata = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let atb = vec![1.0, -1.0];
        let x = nnls(&ata, &atb);
        assert!((x[0] - 1.0).abs() < 1e-9 && x[1] == 0.0, "{x:?}");
    }

    #[test]
    fn solve_inverts_a_small_system() {
        let x = solve(vec![vec![2.0, 1.0], vec![1.0, 3.0]], vec![3.0, 5.0]);
        assert!((x[0] - 0.8).abs() < 1e-12 && (x[1] - 1.4).abs() < 1e-12);
    }
}
