"""Times bfuse and its peers in the same run, in alternation, one fresh process each per
round (placement and the neighbours' load are decided per process), all pinned to the CPU
this script is pinned to, and prints each figure's spread and the ratios.

Usage: python compare.py BFUSE OFFICE.pgm [--rounds 5] [--only raycast,step,filter]
(run.sh sets up the virtual environments and calls it).
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
from datetime import datetime, timezone

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
FIGURE = re.compile(r"^(.+): min (\S+), median (\S+), max (\S+) (.+) over (\d+) pass(es)?$")

parser = argparse.ArgumentParser()
parser.add_argument("bfuse")
parser.add_argument("office_pgm")
parser.add_argument("--rounds", type=int, default=10)
parser.add_argument("--only", default="raycast,step,filter")
parser.add_argument("--python", default=sys.executable, help="Python with numpy and range_libc")
parser.add_argument("--irsim", help="Python with ir-sim")
parser.add_argument("--irsim-x", help="Python with irsim-x")
args = parser.parse_args()

basement = os.path.join(ROOT, "crates/world/tests/data/basement_hallways_5cm")
benchmarks = {
    "raycast": (
        "ray casting, 400,000 rays, 8 m, basement at 5 cm",
        [args.bfuse, "bench", "raycast", "--map", basement + ".yaml", "--max-range", "8"],
        [[args.python, os.path.join(HERE, "raycast.py"), basement + ".png"]],
    ),
    "step": (
        "simulator step, office (bfuse: 181 beams + 16 sonars; peers: 180 beams)",
        [args.bfuse, "bench", "step", "--world", "office"],
        [
            [py, os.path.join(HERE, "step.py"), args.office_pgm, label, *extra]
            for py, label, extra in [
                (args.irsim_x, "irsim-x", []),
                # Pure Python is ~200 times slower: fewer steps, so a round stays short.
                (args.irsim, "ir-sim", ["--steps", "50", "--repeat", "3"]),
            ]
            if py
        ],
    ),
    "filter": (
        "particle filter, 500 particles, 3000-step BAC, 14 primitives",
        [args.bfuse, "bench", "learn", "--filter-only"],
        [[args.python, os.path.join(HERE, "filter.py")]],
    ),
}


def medians(command):
    """The median of every figure line a process printed, by label, with its unit."""
    out = subprocess.run(command, capture_output=True, text=True, cwd=ROOT)
    if out.returncode != 0:
        sys.exit(f"{' '.join(command)} failed:\n{out.stderr}")
    found = {}
    for line in out.stdout.splitlines():
        m = FIGURE.match(line)
        if m and m.group(1) != "on-CPU share":
            found[m.group(1)] = (float(m.group(3)), m.group(5))
    return found


def spread(values, d):
    return (
        f"median {statistics.median(values):.{d}f} "
        f"({min(values):.{d}f}–{max(values):.{d}f})"
    )


print(f"date: {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC; CPUs: {sorted(os.sched_getaffinity(0))}; "
      f"{args.rounds} rounds of fresh processes, process CPU time (all threads), "
      f"bfuse first in odd rounds and last in even ones")
for key in args.only.split(","):
    title, ours, theirs = benchmarks[key]
    print(f"\n== {title}")
    rows = {}  # label -> (unit, [median per round])
    ratios = {}  # peer label -> [bfuse speed / peer speed per round]
    for r in range(args.rounds):
        # Alternate the order, so that neither side always runs on a warmer (or busier) core.
        peers_first = r % 2 == 1
        found = [medians(command) for command in theirs] if peers_first else []
        mine = medians(ours)
        if not peers_first:
            found = [medians(command) for command in theirs]
        (our_label, (our_value, our_unit)), = [
            (label, fig) for label, fig in mine.items() if not label.startswith("255")
        ]
        rows.setdefault(f"bfuse {our_label}", (our_unit, []))[1].append(our_value)
        for figures in found:
            for label, (value, unit) in figures.items():
                rows.setdefault(label, (unit, []))[1].append(value)
                # Rates: ours over theirs; times per item: theirs over ours.
                ratio = our_value / value if unit.endswith("/s") else value / our_value
                ratios.setdefault(label, []).append(ratio)
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    for label, (unit, values) in rows.items():
        print(f"{label}: {spread(values, 2 if values[0] < 100 else 0)} {unit}")
    for label, values in ratios.items():
        print(f"ratio bfuse / {label}: {spread(values, 1)}×")
