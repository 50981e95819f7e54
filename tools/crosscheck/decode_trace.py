#!/usr/bin/env python3
"""Decodes a bfuse trace channel by channel with two implementations independent of bfuse:
mcap + mcap-ros2-support (using the schemas embedded in the file) and rosbags (using its own
ROS 2 Humble type store), and checks that every message is well formed and agrees.

Usage: decode_trace.py TRACE.mcap EXPECTED_STEPS [EXPECTED_GOAL_EVENTS]
Exits non-zero with a message on the first problem; prints a per-topic summary otherwise.
"""

import json
import math
import sys
from collections import Counter

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from pathlib import Path

EXPECTED_TYPES = {
    "/scan": "sensor_msgs/msg/LaserScan",
    "/sonar": "sensor_msgs/msg/Range",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/odom": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/ground_truth": "nav_msgs/msg/Odometry",
    "/bfuse/behaviors": "std_msgs/msg/String",
    "/bfuse/markers": "visualization_msgs/msg/MarkerArray",
    "/bfuse/events": "std_msgs/msg/String",
}


def fail(msg):
    print(f"decode_trace: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def check_message(topic, m, counts):
    if topic == "/scan":
        if len(m.ranges) != 181 or abs(m.angle_min + math.pi / 2) > 1e-6 or m.range_max != 8.0:
            fail(f"/scan: {len(m.ranges)} beams, angle_min {m.angle_min}")
        if not all(0.0 <= r <= 8.0 for r in m.ranges):
            fail("/scan: a range outside [0, 8] m")
    elif topic == "/sonar":
        if not m.header.frame_id.startswith("sonar_") or not 0 <= m.range <= m.max_range:
            fail(f"/sonar: frame {m.header.frame_id} range {m.range}")
    elif topic == "/cmd_vel":
        if abs(m.linear.x) > 0.5 + 1e-9 or abs(m.angular.z) > math.pi / 2 + 1e-9:
            fail(f"/cmd_vel: out of the Pioneer's limits: {m.linear.x}, {m.angular.z}")
    elif topic in ("/odom", "/ground_truth"):
        q = m.pose.pose.orientation
        if abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0) > 1e-9:
            fail(f"{topic}: quaternion not unit")
        if len(m.pose.covariance) != 36:
            fail(f"{topic}: covariance has {len(m.pose.covariance)} entries")
    elif topic == "/map":
        if m.info.width * m.info.height != len(m.data) or m.info.resolution <= 0:
            fail("/map: data does not hold width x height cells")
    elif topic == "/tf_static":
        children = {t.child_frame_id for t in m.transforms}
        if "laser" not in children or "sonar_15" not in children:
            fail(f"/tf_static: frames {sorted(children)}")
    elif topic == "/bfuse/behaviors":
        j = json.loads(m.data)
        names = [p["name"] for p in j["primitives"]]
        if len(names) != 14 or names[0] != "ROF":
            fail(f"/bfuse/behaviors: primitives {names}")
        active = "+".join(p["name"] for p in j["primitives"] if p["active"]) or "none"
        if active != j["bac"]:
            fail(f"/bfuse/behaviors: bac {j['bac']} but active {active}")
        for p in j["primitives"]:
            n = math.hypot(*p["vector"])
            if not (abs(n - 1.0) < 1e-9 or n == 0.0):
                fail(f"/bfuse/behaviors: {p['name']} vector length {n}")
    elif topic == "/bfuse/events":
        j = json.loads(m.data)
        if j.get("goal_met") is not True or not isinstance(j.get("node"), int):
            fail(f"/bfuse/events: {m.data}")
    elif topic == "/bfuse/markers":
        if len(m.markers) != 14:
            fail(f"/bfuse/markers: {len(m.markers)} markers")
    counts[topic] += 1


def main():
    path, steps = sys.argv[1], int(sys.argv[2])
    goal_events = int(sys.argv[3]) if len(sys.argv) > 3 else 0
    counts = Counter()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None or not summary.chunk_indexes:
            fail("no summary / chunk index")
        if reader.get_header().profile != "ros2":
            fail("profile is not ros2")
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            if channel.message_encoding != "cdr" or schema.encoding != "ros2msg":
                fail(f"{channel.topic}: encodings {channel.message_encoding} / {schema.encoding}")
            if EXPECTED_TYPES.get(channel.topic) != schema.name:
                fail(f"{channel.topic}: type {schema.name}")
        indexed = sum(len(i.message_index_offsets) for i in summary.chunk_indexes)
        if indexed == 0:
            fail("no message indexes")
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            check_message(channel.topic, decoded, counts)
    per_step = ["/scan", "/cmd_vel", "/odom", "/tf", "/clock", "/ground_truth", "/bfuse/behaviors", "/bfuse/markers"]
    for topic in per_step:
        if counts[topic] != steps:
            fail(f"{topic}: {counts[topic]} messages, expected {steps}")
    if counts["/bfuse/events"] != goal_events:
        fail(f"/bfuse/events: {counts['/bfuse/events']} messages, expected {goal_events}")
    if counts["/sonar"] != 16 * steps or counts["/map"] != 1 or counts["/tf_static"] != 1:
        fail(f"counts {dict(counts)}")

    # Second implementation: rosbags, with its own Humble definitions (not the file's).
    store = get_typestore(Stores.ROS2_HUMBLE)
    second = Counter()
    with AnyReader([Path(path)], default_typestore=store) as r:
        for conn, _, raw in r.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == "/cmd_vel" and abs(msg.linear.x) > 0.5 + 1e-9:
                fail("rosbags: /cmd_vel out of limits")
            second[conn.topic] += 1
    if second != counts:
        fail(f"rosbags counts {dict(second)} differ from mcap-ros2 counts {dict(counts)}")
    for topic in sorted(counts):
        print(f"{topic:20} {EXPECTED_TYPES[topic]:38} {counts[topic]:7} ok")


if __name__ == "__main__":
    main()
