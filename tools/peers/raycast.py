"""Peer of `bfuse bench raycast`: range_libc (its Python binding, built from PyPI) on the
same protocol: rays from random free cells with random headings, max range 8 m, the
basement map at 5 cm, unknown cells as obstacles. Times each of range_libc's CPU methods
in process CPU seconds (all its threads) and prints one figure line per method.

Usage: python raycast.py MAP.png [--rays 400000] [--repeat 5] [--max-range-px 160]
"""

import argparse
import time

import numpy as np
import range_libc
from PIL import Image

from figure import figure

parser = argparse.ArgumentParser()
parser.add_argument("png")
parser.add_argument("--rays", type=int, default=400_000)
parser.add_argument("--repeat", type=int, default=5)
parser.add_argument("--max-range-px", type=int, default=160)
parser.add_argument("--seed", type=int, default=42)
args = parser.parse_args()

image = np.array(Image.open(args.png).convert("L"))
# map_server trinary, as bfuse reads it: free at or above 230, the rest (walls, unknown) blocks.
occupied = image < 230
omap = range_libc.PyOMap(occupied)
rng = np.random.default_rng(args.seed)
free = np.argwhere(~occupied)
picks = free[rng.integers(0, len(free), args.rays)]
queries = np.empty((args.rays, 3), np.float32)
queries[:, 0] = picks[:, 1] + 0.5
queries[:, 1] = picks[:, 0] + 0.5
queries[:, 2] = rng.uniform(0.0, 2.0 * np.pi, args.rays)
ranges = np.empty(args.rays, np.float32)

THETA_BINS = 108  # range_libc's default angular discretisation for CDDT


def pruned_cddt():
    caster = range_libc.PyCDDTCast(omap, args.max_range_px, THETA_BINS)
    caster.prune()
    return caster


methods = [
    ("range_libc ray marching", lambda: range_libc.PyRayMarching(omap, args.max_range_px)),
    ("range_libc CDDT", lambda: range_libc.PyCDDTCast(omap, args.max_range_px, THETA_BINS)),
    ("range_libc pruned CDDT", pruned_cddt),
]
print(f"map: {args.png} ({image.shape[1]} × {image.shape[0]} cells), {len(free)} free cells")
for label, build in methods:
    caster = build()
    rates = []
    for _ in range(args.repeat):
        start = time.process_time()
        caster.calc_range_many(queries, ranges)
        rates.append(args.rays / (time.process_time() - start) / 1e6)
    print(figure(label, "M rays/s", rates, 2))
