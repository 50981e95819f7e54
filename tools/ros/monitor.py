#!/usr/bin/python3
"""Watches what bfuse publishes, as any ROS node would see it.

  monitor.py topics SECONDS       rates (in ROS time) and well-formedness of the simulator's
                                  topics; prints one line per topic, exits 1 on a problem
  monitor.py commands FILE [ESTOP_AT ESTOP_FOR]
                                  logs every /cmd_vel (wall time, v, omega) and every /scan
                                  arrival (wall time) to FILE until killed; with ESTOP_AT,
                                  holds /e_stop true for ESTOP_FOR seconds from ESTOP_AT
                                  seconds after the first moving command it hears (false
                                  otherwise, repeated at 5 Hz) and logs each switch ("estop
                                  TIME 1|0")
"""
import sys
import time

import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan, Range
from tf2_msgs.msg import TFMessage


def topics(seconds):
    expected = {
        "/scan": (LaserScan, 10.0),
        "/odom": (Odometry, 10.0),
        "/tf": (TFMessage, 10.0),
        "/clock": (Clock, 10.0),
        "/sonar": (Range, 160.0),  # 16 transducers per step
    }
    stamps = {t: [] for t in expected}
    problems = []

    def stamp(topic, msg):
        if topic == "/clock":
            return msg.clock.to_sec()
        if topic == "/tf":
            return msg.transforms[0].header.stamp.to_sec()
        return msg.header.stamp.to_sec()

    def check(topic, msg):
        stamps[topic].append(stamp(topic, msg))
        if topic == "/scan" and (len(msg.ranges) != 181 or msg.header.frame_id != "laser"):
            problems.append("/scan: %d ranges in frame %r" % (len(msg.ranges), msg.header.frame_id))
        if topic == "/odom" and (msg.header.frame_id, msg.child_frame_id) != ("odom", "base_link"):
            problems.append("/odom: frames %r → %r" % (msg.header.frame_id, msg.child_frame_id))
        if topic == "/sonar" and not (0 <= msg.range <= msg.max_range):
            problems.append("/sonar: range %f" % msg.range)

    rospy.init_node("bfuse_topic_monitor")
    for topic, (kind, _) in expected.items():
        rospy.Subscriber(topic, kind, lambda m, t=topic: check(t, m), queue_size=100)
    static = rospy.wait_for_message("/tf_static", TFMessage, timeout=10)
    children = sorted(t.child_frame_id for t in static.transforms)
    if "laser" not in children:
        problems.append("/tf_static: no laser frame in %s" % children)
    end = time.time() + seconds
    while time.time() < end:
        time.sleep(0.1)
    for topic, (_, rate) in expected.items():
        s = sorted(stamps[topic])
        span = s[-1] - s[0] if len(s) > 1 else 0
        measured = (len(s) - 1) / span if span > 0 else 0
        print("%-7s %5d messages, %6.1f Hz by their stamps (expected %.0f)" % (topic, len(s), measured, rate))
        if abs(measured - rate) > 0.1 * rate:
            problems.append("%s at %.1f Hz, expected %.0f" % (topic, measured, rate))
    for p in problems[:10]:
        print("problem:", p)
    sys.exit(1 if problems else 0)


def commands(path, estop_at=None, estop_for=0.0):
    out = open(path, "w", buffering=1)
    moving = []

    def command(m):
        now = time.time()
        out.write("cmd %.4f %.4f %.4f\n" % (now, m.linear.x, m.angular.z))
        if m.linear.x > 0.05 and not moving:
            moving.append(now)

    rospy.init_node("bfuse_command_monitor")
    rospy.Subscriber("/cmd_vel", Twist, command)
    rospy.Subscriber("/scan", LaserScan, lambda m: out.write("scan %.4f\n" % time.time()), queue_size=1)
    if estop_at is None:
        rospy.spin()
        return
    from std_msgs.msg import Bool
    estop = rospy.Publisher("/e_stop", Bool, queue_size=10)
    state, sent = None, 0.0
    while not rospy.is_shutdown():
        now = time.time()
        on = bool(moving) and estop_at <= now - moving[0] < estop_at + estop_for
        # As an e-stop node does: its state at 5 Hz, and at once on a change.
        if on != state or now - sent >= 0.2:
            estop.publish(Bool(data=on))
            sent = now
            if on != state:
                out.write("estop %.4f %d\n" % (now, int(on)))
            state = on
        time.sleep(0.005)


if __name__ == "__main__":
    if sys.argv[1] == "topics":
        topics(float(sys.argv[2]))
    elif len(sys.argv) > 3:
        commands(sys.argv[2], float(sys.argv[3]), float(sys.argv[4]))
    else:
        commands(sys.argv[2])
