"""An independent ROS 2 participant for bfuse's ROS 2 test, on Cyclone DDS (PyPI cyclonedds,
the DDS of rmw_cyclonedds_cpp), with ROS 2's topic names (rt/...), type names
(pkg::msg::dds_::Type_) and QoS. Run it only inside a loopback-only network namespace
(tools/ros2/run.sh sets one up).

    peer.py robot SECONDS     a robot in a ring corridor and the person driving it: publishes
                              /scan (360°; best effort for the first half, reliable after),
                              /odom, /tf, /tf_static (latched, before anyone listens) and
                              /cmd_vel at 10 Hz; prints how many scans it published
    peer.py watch OUT ESTOP_AT ESTOP_FOR
                              watches a robot that bfuse drives: /scan and /odom arrivals, the
                              commands on /cmd_vel; holds /e_stop true from ESTOP_AT for
                              ESTOP_FOR seconds (false otherwise); writes OUT on SIGTERM
    peer.py check-sim         joins a running `bfuse sim --ros2` late and checks its topics:
                              rates by stamps, frames, sizes, QoS, the latched /tf_static, /map
"""
import math
import signal
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int8, int32, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class LaserScan(IdlStruct, typename="sensor_msgs::msg::dds_::LaserScan_"):
    header: Header
    angle_min: float32
    angle_max: float32
    angle_increment: float32
    time_increment: float32
    scan_time: float32
    range_min: float32
    range_max: float32
    ranges: sequence[float32]
    intensities: sequence[float32]


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: array[float64, 36]


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: array[float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped]


@dataclass
class Bool(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool


@dataclass
class MapMetaData(IdlStruct, typename="nav_msgs::msg::dds_::MapMetaData_"):
    map_load_time: Time
    resolution: float32
    width: uint32
    height: uint32
    origin: Pose


@dataclass
class OccupancyGrid(IdlStruct, typename="nav_msgs::msg::dds_::OccupancyGrid_"):
    header: Header
    info: MapMetaData
    data: sequence[int8]


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


# ROS 2's QoS profiles (rmw_qos_profile_*).
RELIABLE = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.Durability.Volatile,
               Policy.History.KeepLast(10))
SENSOR = Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(5))
LATCHED = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.Durability.TransientLocal,
              Policy.History.KeepLast(1))

dp = DomainParticipant(0)
topics = {}


def topic(name, kind):
    if name not in topics:
        topics[name] = Topic(dp, "rt" + name, kind)
    return topics[name]


def stamp(t):
    return Time(sec=int(t), nanosec=int((t - int(t)) * 1e9))


def seconds(s):
    return s.sec + s.nanosec * 1e-9


def yaw_quaternion(yaw):
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def take(reader, n=100):
    """Samples only: a writer that leaves is announced by an invalid sample, skipped here."""
    kind = reader.topic.data_type
    return [x for x in reader.take(N=n) if isinstance(x, kind)]


def await_match(what, writer, timeout=30):
    until = time.time() + timeout
    while not writer.get_matched_subscriptions():
        if time.time() > until:
            sys.exit(f"nobody subscribed to {what} within {timeout} s")
        time.sleep(0.05)


# The ring corridor: outside a 12 x 8 m room, inside a 8 x 4 m block, corridors 2 m wide.
WALLS = []
for (x0, y0, x1, y1) in [(0, 0, 12, 8), (2, 2, 10, 6)]:
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    WALLS += [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
MAX_RANGE = 8.0


def cast(x, y, a):
    """The distance from (x, y) along angle a to the nearest wall (MAX_RANGE if none)."""
    dx, dy = math.cos(a), math.sin(a)
    best = MAX_RANGE
    for (ax, ay), (bx, by) in WALLS:
        ex, ey = bx - ax, by - ay
        den = dx * ey - dy * ex
        if abs(den) < 1e-12:
            continue
        t = ((ax - x) * ey - (ay - y) * ex) / den
        u = ((ax - x) * dy - (ay - y) * dx) / den
        if 0 < t < best and 0 <= u <= 1:
            best = t
    return best


def person(x, y, th):
    """A person driving counter-clockwise round the block, along the corridor's middle."""
    # The middle line is the rectangle (1,1)-(11,7); aim 1.2 m ahead along it.
    cx, cy = min(max(x, 1), 11), min(max(y, 1), 7)
    # Snap to the nearest side of the middle rectangle, then move along it.
    sides = [abs(cy - 1), abs(cx - 11), abs(cy - 7), abs(cx - 1)]
    side = sides.index(min(sides))
    ahead = 1.2
    if side == 0:
        gx, gy = cx + ahead, 1.0
        if gx > 11:
            gx, gy = 11.0, 1 + (gx - 11)
    elif side == 1:
        gx, gy = 11.0, cy + ahead
        if gy > 7:
            gx, gy = 11 - (gy - 7), 7.0
    elif side == 2:
        gx, gy = cx - ahead, 7.0
        if gx < 1:
            gx, gy = 1.0, 7 - (1 - gx)
    else:
        gx, gy = 1.0, cy - ahead
        if gy < 1:
            gx, gy = 1 + (1 - gy), 1.0
    err = math.atan2(gy - y, gx - x) - th
    err = math.atan2(math.sin(err), math.cos(err))
    v = max(0.0, 0.4 * math.cos(err))
    w = max(-1.5, min(1.5, 1.8 * err))
    return v, w


def robot(total):
    # A 360° scanner (as a TurtleBot 4's): the beams behind cover the rear.
    angles = [math.radians(d) for d in range(-180, 180)]
    scan_best_effort = DataWriter(dp, topic("/scan", LaserScan), qos=SENSOR)
    scan_reliable = DataWriter(dp, topic("/scan", LaserScan), qos=RELIABLE)
    odom = DataWriter(dp, topic("/odom", Odometry), qos=RELIABLE)
    tf = DataWriter(dp, topic("/tf", TFMessage), qos=RELIABLE)
    tf_static = DataWriter(dp, topic("/tf_static", TFMessage), qos=LATCHED)
    cmd = DataWriter(dp, topic("/cmd_vel", Twist), qos=RELIABLE)
    # Latched before anyone listens, as a robot's state publisher does at boot.
    tf_static.write(TFMessage(transforms=[TransformStamped(
        header=Header(stamp=stamp(time.time()), frame_id="base_link"), child_frame_id="laser",
        transform=Transform(translation=Vector3(x=0.0, y=0.0, z=0.3), rotation=yaw_quaternion(0.0)))]))
    await_match("/scan", scan_best_effort)
    await_match("/cmd_vel", cmd)
    time.sleep(0.5)
    x, y, th = 1.0, 4.0, math.pi / 2 * 3  # the west corridor, heading south (counter-clockwise)
    published = 0
    start = time.time()
    steps = int(total * 10)
    for k in range(steps):
        t = start + k * 0.1
        time.sleep(max(0.0, t - time.time()))
        header = Header(stamp=stamp(t), frame_id="laser")
        ranges = [cast(x, y, th + a) for a in angles]
        writer = scan_best_effort if k < steps // 2 else scan_reliable
        writer.write(LaserScan(header=header, angle_min=-math.pi, angle_max=math.radians(179),
                               angle_increment=math.radians(1), time_increment=0.0, scan_time=0.1,
                               range_min=0.02, range_max=MAX_RANGE, ranges=ranges, intensities=[]))
        published += 1
        v, w = person(x, y, th)
        cmd.write(Twist(linear=Vector3(x=v, y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=w)))
        odom.write(Odometry(header=Header(stamp=stamp(t), frame_id="odom"), child_frame_id="base_link",
                            pose=PoseWithCovariance(pose=Pose(position=Point(x=x, y=y, z=0.0),
                                                              orientation=yaw_quaternion(th)),
                                                    covariance=[0.0] * 36),
                            twist=TwistWithCovariance(twist=Twist(linear=Vector3(x=v, y=0.0, z=0.0),
                                                                  angular=Vector3(x=0.0, y=0.0, z=w)),
                                                      covariance=[0.0] * 36)))
        tf.write(TFMessage(transforms=[TransformStamped(
            header=Header(stamp=stamp(t), frame_id="odom"), child_frame_id="base_link",
            transform=Transform(translation=Vector3(x=x, y=y, z=0.0), rotation=yaw_quaternion(th)))]))
        # The robot moves as commanded for 0.1 s.
        if abs(w) > 1e-9:
            x += v / w * (math.sin(th + w * 0.1) - math.sin(th))
            y -= v / w * (math.cos(th + w * 0.1) - math.cos(th))
        else:
            x += v * math.cos(th) * 0.1
            y += v * math.sin(th) * 0.1
        th += w * 0.1
        clearance = min(ranges)
        assert clearance > 0.3, f"the person drove into a wall at ({x:.2f}, {y:.2f})"
    print(f"robot: published {published} scans; ended at ({x:.2f}, {y:.2f})")


def watch(out, estop_at, estop_for):
    scans = DataReader(dp, topic("/scan", LaserScan), qos=SENSOR)
    odom = DataReader(dp, topic("/odom", Odometry), qos=SENSOR)
    cmds = DataReader(dp, topic("/cmd_vel", Twist), qos=RELIABLE)
    estop = DataWriter(dp, topic("/e_stop", Bool), qos=RELIABLE)
    lines = []
    done = []
    signal.signal(signal.SIGTERM, lambda *_: done.append(1))
    signal.signal(signal.SIGINT, lambda *_: done.append(1))
    start = time.time()
    state, sent = None, 0.0
    while not done:
        now = time.time()
        on = estop_at <= now - start < estop_at + estop_for
        # The e-stop's state at 5 Hz, as an e-stop node repeats it, and at once on a change.
        if on != state or now - sent >= 0.2:
            estop.write(Bool(data=on))
            sent = now
            if on != state:
                lines.append(f"estop {now:.4f} {int(on)}")
            state = on
        for s in take(scans, 100):
            lines.append(f"scan {now:.4f} {seconds(s.header.stamp):.4f}")
        for o in take(odom, 100):
            p = o.pose.pose.position
            lines.append(f"odom {now:.4f} {p.x:.4f} {p.y:.4f}")
        for c in take(cmds, 100):
            lines.append(f"cmd {now:.4f} {c.linear.x:.4f} {c.angular.z:.4f}")
        time.sleep(0.005)
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")


def check_sim():
    scans = DataReader(dp, topic("/scan", LaserScan), qos=RELIABLE)
    odom = DataReader(dp, topic("/odom", Odometry), qos=SENSOR)
    clock = DataReader(dp, topic("/clock", Clock), qos=SENSOR)
    tf_static = DataReader(dp, topic("/tf_static", TFMessage), qos=Qos(
        Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.Durability.TransientLocal,
        Policy.History.KeepLast(10)))
    grid = DataReader(dp, topic("/map", OccupancyGrid), qos=Qos(
        Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.Durability.TransientLocal,
        Policy.History.KeepLast(1)))
    got = {"scan": [], "odom": [], "clock": [], "tf_static": [], "map": []}
    start = time.time()
    while time.time() - start < 6:
        got["scan"] += take(scans, 100)
        got["odom"] += take(odom, 100)
        got["clock"] += take(clock, 100)
        got["tf_static"] += take(tf_static, 10)
        got["map"] += take(grid, 10)
        time.sleep(0.01)
    problems = []

    def check(ok, what):
        print(("ok: " if ok else "FAILED: ") + what)
        if not ok:
            problems.append(what)

    s = got["scan"]
    check(len(s) >= 40, f"/scan: {len(s)} scans in 6 s (10 Hz expected)")
    if len(s) > 2:
        steps = sorted(round(seconds(b.header.stamp) - seconds(a.header.stamp), 6) for a, b in zip(s, s[1:]))
        check(steps[len(steps) // 2] == 0.1, f"/scan: median stamp step {steps[len(steps) // 2]} s")
        check(all(x.header.frame_id == "laser" for x in s), "/scan: frame laser")
        check(all(len(x.ranges) == 181 for x in s), f"/scan: {len(s[0].ranges)} beams")
        check(abs(s[0].angle_min + math.pi / 2) < 1e-6 and abs(s[0].angle_max - math.pi / 2) < 1e-6,
              "/scan: ±90°")
    o = got["odom"]
    check(len(o) >= 30 and all(x.header.frame_id == "odom" and x.child_frame_id == "base_link" for x in o),
          f"/odom: {len(o)} messages, odom → base_link")
    c = got["clock"]
    check(len(c) >= 30 and all(seconds(b.clock) > seconds(a.clock) for a, b in zip(c, c[1:])),
          f"/clock: {len(c)} messages, advancing")
    t = got["tf_static"]
    children = {(x.header.frame_id, x.child_frame_id) for m in t for x in m.transforms}
    check(("base_link", "laser") in children and ("map", "odom") in children,
          f"/tf_static reaches a late joiner: {sorted(children)}")
    m = got["map"]
    check(len(m) == 1 and m[0].info.width * m[0].info.height == len(m[0].data) > 0
          and m[0].header.frame_id == "map" and m[0].info.resolution > 0,
          f"/map reaches a late joiner: {len(m)} message(s)"
          + (f", {m[0].info.width} x {m[0].info.height} cells of {m[0].info.resolution:.3f} m" if m else ""))
    for name, reader, durability in [("/scan", scans, Policy.Durability.Volatile),
                                     ("/tf_static", tf_static, Policy.Durability.TransientLocal),
                                     ("/map", grid, Policy.Durability.TransientLocal)]:
        pubs = [reader.get_matched_publication_data(h) for h in reader.get_matched_publications()]
        qos = [p.qos for p in pubs if p is not None]
        check(len(qos) == 1 and isinstance(qos[0][Policy.Reliability], Policy.Reliability.Reliable)
              and qos[0][Policy.Durability] == durability,
              f"{name}: one publisher, reliable, {durability}: "
              + str([(str(q[Policy.Reliability]), str(q[Policy.Durability])) for q in qos]))
    if problems:
        sys.exit(f"{len(problems)} problem(s) with bfuse sim --ros2's topics")


if __name__ == "__main__":
    if sys.argv[1] == "robot":
        robot(float(sys.argv[2]))
    elif sys.argv[1] == "watch":
        watch(sys.argv[2], float(sys.argv[3]), float(sys.argv[4]))
    elif sys.argv[1] == "check-sim":
        check_sim()
    else:
        sys.exit(__doc__)
