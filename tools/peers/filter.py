"""Peer of `bfuse bench learn --filter-only`: the paper's particle filter written the way a
Python user would, vectorised over particles with numpy, with the settings bfuse's bench
uses: 500 particles, a 3000-step BAC with all 14 primitives active (random directions, the
demonstrated heading the fusion of known weights), σ 0.1 → 0.002 annealed, α = (2 − D)/2,
systematic resampling at every step, the posterior mean of the scale-free weights averaged
every 8 updates after a 50 % burn-in. Times one filter in process CPU seconds (all its threads).

Usage: python filter.py [--repeat 5]
"""

import argparse
import time

import numpy as np

from figure import figure

parser = argparse.ArgumentParser()
parser.add_argument("--repeat", type=int, default=5)
args = parser.parse_args()

STEPS, PRIMITIVES, PARTICLES = 3000, 14, 500
SIGMA, SIGMA_MIN, BURN_IN, POSTERIOR_EVERY = 0.1, 0.002, 0.5, 8

rng = np.random.default_rng(42)
truth = rng.uniform(0.1, 1.0, PRIMITIVES)
angles = rng.uniform(-np.pi, np.pi, (STEPS, PRIMITIVES))
vectors = np.stack([np.cos(angles), np.sin(angles)], axis=2)  # (steps, k, 2)
fused = np.einsum("k,tkc->tc", truth, vectors)
targets = fused / np.linalg.norm(fused, axis=1, keepdims=True)


def particle_filter(rng):
    n, k = PARTICLES, PRIMITIVES
    particles = rng.random((n, k))
    weights = np.full(n, 1.0 / n)
    burn_in = int(STEPS * BURN_IN)
    mean_sum, averaged = np.zeros(k), 0
    pointers = np.arange(n) / n
    for t in range(STEPS):
        sigma = SIGMA * (SIGMA_MIN / SIGMA) ** (t / (STEPS - 1))
        particles = particles + sigma * rng.standard_normal((n, k))
        particles = 1.0 - np.abs(1.0 - np.abs(particles))  # reflected into [0, 1]
        sums = particles @ vectors[t]  # (n, 2)
        norms = np.linalg.norm(sums, axis=1)
        units = sums / np.maximum(norms, 1e-300)[:, None]
        distance = np.where(norms > 1e-12, np.linalg.norm(units - targets[t], axis=1), 1.0)
        weights = weights * (1.0 - 0.5 * distance)
        weights /= weights.sum()
        if t >= burn_in and ((t - burn_in) % POSTERIOR_EVERY == 0 or t == STEPS - 1):
            scaled = particles / particles.max(axis=1, keepdims=True)
            mean_sum += weights @ scaled
            averaged += 1
        drawn = np.searchsorted(np.cumsum(weights), rng.random() / n + pointers)
        particles = particles[np.minimum(drawn, n - 1)]
        weights = np.full(n, 1.0 / n)
    mean = mean_sum / averaged
    return mean / mean.sum()


times = []
for _ in range(args.repeat):
    start = time.process_time()
    estimate = particle_filter(np.random.default_rng(1))
    times.append((time.process_time() - start) * 1e3)
error = np.abs(estimate - truth / truth.sum()).max()
print(f"numpy particle filter: largest weight error {error:.3f} (normalised weights)")
print(figure("numpy particle filter", "ms per filter", times, 1))
