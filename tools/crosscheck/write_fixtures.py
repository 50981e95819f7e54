#!/usr/bin/env python3
"""Writes real-robot-like ROS 2 bags with tools independent of bfuse (rosbags, mcap-ros2).

A robot drives 6 s along a straight corridor (walls at y = -1.5 m and y = +2.5 m in the
odom frame, starting at the origin heading +x) at 0.3 m/s with a slow left turn of
0.05 rad/s. A 270 degree scanner (541 beams, 0.5 degree apart, 10 Hz, range 0.05-10 m)
sits 0.2 m ahead of the centre; commands come at 20 Hz. Ranges are exact ray-wall
intersections, so a reader can check its mounting transform to the centimetre.

    corridor.db3        ROS 2 Humble sqlite3 bag (rosbags), /base_scan + /teleop/cmd_vel
                        (TwistStamped) + /tf_static
    corridor-zstd.mcap  MCAP with zstd chunks (mcap-ros2-support), /scan + /cmd_vel (Twist)
                        + /tf_static
    upside-down-lz4.mcap
                        the same with the scanner mounted upside down (rolled by pi), lz4
    rosbags.mcap        MCAP written by rosbags (uncompressed), as corridor-zstd.mcap

Usage: write_fixtures.py OUT_DIR
"""

import math
import sys
from pathlib import Path

from mcap.writer import CompressionType
from mcap_ros2.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin, Writer as BagWriter
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_HUMBLE)
T = TS.types
LASER_X = 0.2
WALL_LEFT, WALL_RIGHT = 2.5, -1.5
V, W = 0.3, 0.05
N_BEAMS, FOV, RANGE_MAX = 541, math.radians(270.0), 10.0
SECONDS = 6.0


def pose_at(t):
    """Exact unicycle pose after t seconds of (V, W) from the origin."""
    th = W * t
    return V / W * math.sin(th), V / W * (1.0 - math.cos(th)), th


def wall_range(ox, oy, angle):
    """Distance from (ox, oy) along angle to the nearer corridor wall, or inf."""
    dy = math.sin(angle)
    best = math.inf
    for wall in (WALL_LEFT, WALL_RIGHT):
        if abs(dy) > 1e-12:
            t = (wall - oy) / dy
            if t > 0:
                best = min(best, t)
    return best if best <= RANGE_MAX else math.inf


def scan_ranges(t, upside_down):
    x, y, th = pose_at(t)
    ox, oy = x + LASER_X * math.cos(th), y + LASER_X * math.sin(th)
    out = []
    for i in range(N_BEAMS):
        a = -FOV / 2 + i * FOV / (N_BEAMS - 1)
        robot_angle = -a if upside_down else a
        out.append(wall_range(ox, oy, th + robot_angle))
    return out


def stamp(t):
    ns = int(round(t * 1e9)) + 1_700_000_000 * 1_000_000_000
    return T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), ns


def header(t, frame):
    s, _ = stamp(t)
    return T["std_msgs/msg/Header"](stamp=s, frame_id=frame)


def laser_scan(t, upside_down):
    import numpy as np

    return T["sensor_msgs/msg/LaserScan"](
        header=header(t, "laser"),
        angle_min=-FOV / 2,
        angle_max=FOV / 2,
        angle_increment=FOV / (N_BEAMS - 1),
        time_increment=0.0,
        scan_time=0.1,
        range_min=0.05,
        range_max=RANGE_MAX,
        ranges=np.array(scan_ranges(t, upside_down), dtype=np.float32),
        intensities=np.array([], dtype=np.float32),
    )


def twist():
    v3 = T["geometry_msgs/msg/Vector3"]
    return T["geometry_msgs/msg/Twist"](linear=v3(x=V, y=0.0, z=0.0), angular=v3(x=0.0, y=0.0, z=W))


def tf_static(upside_down):
    q = (1.0, 0.0, 0.0, 0.0) if upside_down else (0.0, 0.0, 0.0, 1.0)
    tr = T["geometry_msgs/msg/TransformStamped"](
        header=header(0.0, "base_link"),
        child_frame_id="laser",
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=LASER_X, y=0.0, z=0.3),
            rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        ),
    )
    return T["tf2_msgs/msg/TFMessage"](transforms=[tr])


def events(upside_down):
    """(time, topic kind, message) in time order."""
    out = [(0.0, "tf", tf_static(upside_down))]
    for i in range(int(SECONDS * 20)):
        out.append((i * 0.05, "cmd", twist()))
    for i in range(int(SECONDS * 10)):
        # Scans 20 ms after a command, so "the command in force" is never ambiguous.
        out.append((i * 0.1 + 0.02, "scan", laser_scan(i * 0.1 + 0.02, upside_down)))
    out.sort(key=lambda e: e[0])
    return out


def write_rosbags(path, storage, scan_topic, cmd_topic, stamped):
    """A rosbag2 bag written by rosbags into folder `path`; returns its one storage file."""
    if path.exists():
        for f in path.iterdir():
            f.unlink()
        path.rmdir()
    cmd_type = "geometry_msgs/msg/TwistStamped" if stamped else "geometry_msgs/msg/Twist"
    with BagWriter(path, version=8, storage_plugin=storage) as w:
        conns = {
            "tf": w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=TS),
            "cmd": w.add_connection(cmd_topic, cmd_type, typestore=TS),
            "scan": w.add_connection(scan_topic, "sensor_msgs/msg/LaserScan", typestore=TS),
        }
        for t, kind, msg in events(False):
            if kind == "cmd" and stamped:
                msg = T["geometry_msgs/msg/TwistStamped"](header=header(t, "base_link"), twist=msg)
            _, ns = stamp(t)
            w.write(conns[kind], ns, TS.serialize_cdr(msg, msg.__msgtype__))
    return next(f for f in path.iterdir() if f.suffix in (".db3", ".mcap"))


def to_dict(msg):
    """A rosbags message as the plain dicts mcap-ros2-support serialises."""
    import numpy as np

    if isinstance(msg, np.ndarray):
        return msg.tolist()
    if isinstance(msg, list):
        return [to_dict(m) for m in msg]
    if hasattr(msg, "__dataclass_fields__"):
        return {k: to_dict(getattr(msg, k)) for k in msg.__dataclass_fields__ if k != "__msgtype__"}
    return msg


def write_mcap(path, compression, upside_down, cmd_topic="/cmd_vel"):
    with open(path, "wb") as f:
        w = McapWriter(f, compression=compression)
        schemas = {}
        types = {"tf": "tf2_msgs/msg/TFMessage", "cmd": "geometry_msgs/msg/Twist", "scan": "sensor_msgs/msg/LaserScan"}
        topics = {"tf": "/tf_static", "cmd": cmd_topic, "scan": "/scan"}
        for kind, name in types.items():
            text, _ = TS.generate_msgdef(name, ros_version=2)
            schemas[kind] = w.register_msgdef(name, text)
        for t, kind, msg in events(upside_down):
            _, ns = stamp(t)
            w.write_message(topics[kind], schemas[kind], to_dict(msg), log_time=ns, publish_time=ns)
        w.finish()


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    db3 = write_rosbags(out / "corridor-bag", StoragePlugin.SQLITE3, "/base_scan", "/teleop/cmd_vel", True)
    db3.replace(out / "corridor.db3")
    write_mcap(out / "corridor-zstd.mcap", CompressionType.ZSTD, False)
    write_mcap(out / "upside-down-lz4.mcap", CompressionType.LZ4, True)
    m = write_rosbags(out / "rosbags-bag", StoragePlugin.MCAP, "/scan", "/cmd_vel", False)
    m.replace(out / "rosbags.mcap")
    for d in ("corridor-bag", "rosbags-bag"):
        for f in (out / d).iterdir():
            f.unlink()
        (out / d).rmdir()
    for f in sorted(out.iterdir()):
        print(f"{f} {f.stat().st_size} bytes")


if __name__ == "__main__":
    main()
