"""Peer of `bfuse bench step`: IR-SIM (pure Python) or irsim-x (its C++-accelerated
variant; both install the module `irsim`) in the office world, one differential-drive
robot (0.5 × 0.4 m) with a 180-beam, 8 m, 180° lidar, driving along the bottom corridor,
headless. Times `env.step()` in process CPU seconds (all its threads).

Usage: python step.py OFFICE.pgm LABEL [--steps 400] [--repeat 5]
"""

import argparse
import os
import tempfile
import time

import irsim

from figure import figure

parser = argparse.ArgumentParser()
parser.add_argument("pgm")
parser.add_argument("label")
parser.add_argument("--steps", type=int, default=400)
parser.add_argument("--repeat", type=int, default=5)
args = parser.parse_args()

# The office export: 680 × 680 cells of 5 cm, origin (−3, −3).
WORLD = f"""
world:
  height: 34
  width: 34
  step_time: 0.1
  sample_time: 0.1
  offset: [-3, -3]
  collision_mode: 'stop'
  obstacle_map: '{os.path.abspath(args.pgm)}'
robot:
  - kinematics: {{name: 'diff'}}
    shape: {{name: 'rectangle', length: 0.5, width: 0.4}}
    state: [3, 0, 0]
    goal: [27, 0, 0]
    behavior: {{name: 'dash'}}
    vel_min: [-0.5, -1.57]
    vel_max: [0.5, 1.57]
    sensors:
      - type: 'lidar2d'
        range_min: 0
        range_max: 8
        angle_range: 3.14159
        number: 180
        noise: False
"""

with tempfile.TemporaryDirectory() as folder:
    path = os.path.join(folder, "office.yaml")
    with open(path, "w") as f:
        f.write(WORLD)
    env = irsim.make(path, display=False, disable_all_plot=True, log_level="ERROR")
    beams = len(env.get_lidar_scan()["ranges"])
    rates = []
    for _ in range(args.repeat):
        env.reset()
        start = time.process_time()
        for _ in range(args.steps):
            env.step()
        rates.append(args.steps / (time.process_time() - start))
    print(f"world: office, {beams} lidar beams, {args.steps} steps per pass")
    print(figure(args.label, "steps/s", rates, 0))
