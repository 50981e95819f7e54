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
    corridor.bag        ROS 1 bag v2.0 (rosbags, Noetic types), uncompressed, /scan +
                        /cmd_vel (Twist) + /tf_static
    corridor-bz2.bag    the same with bz2 chunks, /base_scan + /teleop/cmd_vel (TwistStamped)
    corridor-lz4.bag    the same as corridor.bag with lz4 chunks of 16 kB

Usage: write_fixtures.py OUT_DIR
"""

import math
import sys
from pathlib import Path

from mcap.writer import CompressionType
from mcap_ros2.writer import Writer as McapWriter
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin, Writer as BagWriter
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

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


def write_rosbag1(path, compression, scan_topic, cmd_topic, stamped, chunk_bytes=None):
    """A ROS 1 bag (v2.0) written by rosbags with Noetic types: the same events as the ROS 2
    bags, each message built anew from its ROS 2 fields (ROS 1 headers carry a seq)."""
    ts1 = get_typestore(Stores.ROS1_NOETIC)
    # Noetic's store lacks tf2_msgs: its one message, as ROS 1 defines it.
    ts1.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    t1 = ts1.types
    if path.exists():
        path.unlink()
    def hdr(t, frame, seq):
        _, ns = stamp(t)
        time = t1["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        return t1["std_msgs/msg/Header"](seq=seq, stamp=time, frame_id=frame)
    def convert(t, kind, msg, seq):
        if kind == "scan":
            return t1["sensor_msgs/msg/LaserScan"](header=hdr(t, msg.header.frame_id, seq), angle_min=msg.angle_min, angle_max=msg.angle_max, angle_increment=msg.angle_increment, time_increment=msg.time_increment, scan_time=msg.scan_time, range_min=msg.range_min, range_max=msg.range_max, ranges=msg.ranges, intensities=msg.intensities)
        if kind == "cmd":
            tw = t1["geometry_msgs/msg/Twist"](linear=t1["geometry_msgs/msg/Vector3"](x=msg.linear.x, y=0.0, z=0.0), angular=t1["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=msg.angular.z))
            return t1["geometry_msgs/msg/TwistStamped"](header=hdr(t, "base_link", seq), twist=tw) if stamped else tw
        trs = [t1["geometry_msgs/msg/TransformStamped"](header=hdr(0.0, tr.header.frame_id, seq), child_frame_id=tr.child_frame_id, transform=t1["geometry_msgs/msg/Transform"](translation=t1["geometry_msgs/msg/Vector3"](x=tr.transform.translation.x, y=tr.transform.translation.y, z=tr.transform.translation.z), rotation=t1["geometry_msgs/msg/Quaternion"](x=tr.transform.rotation.x, y=tr.transform.rotation.y, z=tr.transform.rotation.z, w=tr.transform.rotation.w))) for tr in msg.transforms]
        return t1["tf2_msgs/msg/TFMessage"](transforms=trs)
    cmd_type = "geometry_msgs/msg/TwistStamped" if stamped else "geometry_msgs/msg/Twist"
    w = Bag1Writer(path)
    if compression is not None:
        w.set_compression(compression)
    if chunk_bytes is not None:
        w.chunk_threshold = chunk_bytes
    with w:
        conns = {
            "tf": w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=ts1),
            "cmd": w.add_connection(cmd_topic, cmd_type, typestore=ts1),
            "scan": w.add_connection(scan_topic, "sensor_msgs/msg/LaserScan", typestore=ts1),
        }
        for seq, (t, kind, msg) in enumerate(events(False)):
            m = convert(t, kind, msg, seq)
            _, ns = stamp(t)
            w.write(conns[kind], ns, ts1.serialize_ros1(m, m.__msgtype__))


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
    write_rosbag1(out / "corridor.bag", None, "/scan", "/cmd_vel", False)
    write_rosbag1(out / "corridor-bz2.bag", Bag1Writer.CompressionFormat.BZ2, "/base_scan", "/teleop/cmd_vel", True)
    # Small chunks, as a long recording has many: a bag cut short keeps its whole ones.
    write_rosbag1(out / "corridor-lz4.bag", Bag1Writer.CompressionFormat.LZ4, "/scan", "/cmd_vel", False, 16 * 1024)
    for d in ("corridor-bag", "rosbags-bag"):
        for f in (out / d).iterdir():
            f.unlink()
        (out / d).rmdir()
    for f in sorted(out.iterdir()):
        print(f"{f} {f.stat().st_size} bytes")


if __name__ == "__main__":
    main()
