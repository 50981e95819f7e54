#!/usr/bin/python3
"""A person at the joystick, played by a script: follows the left wall with the laser.

Publishes geometry_msgs/Twist on /cmd_vel at every scan (as a joystick teleop node would,
at the scan rate), for DURATION seconds of ROS time (simulated time under use_sim_time).
Keeps 0.8 m from the left wall, slows and turns right before a wall ahead, and bends left
into openings: a left-wall follower, the paper's left style.

Usage: teleop.py DURATION
"""
import math
import sys

import rospy
from geometry_msgs.msg import Twist
from sensor_msgs.msg import LaserScan

WALL = 0.8


def sector(scan, lo_deg, hi_deg):
    """The nearest reading between two bearings (degrees, counter-clockwise, 0 ahead)."""
    lo, hi = math.radians(lo_deg), math.radians(hi_deg)
    best = scan.range_max
    for i, r in enumerate(scan.ranges):
        a = scan.angle_min + i * scan.angle_increment
        if lo <= a <= hi and scan.range_min <= r and not math.isnan(r):
            best = min(best, r)
    return best


def main():
    duration = float(sys.argv[1])
    rospy.init_node("teleop_stand_in")
    pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)

    def on_scan(scan):
        front = sector(scan, -25, 25)
        left = sector(scan, 60, 110)
        cmd = Twist()
        if front < 0.9:
            cmd.linear.x = 0.1
            cmd.angular.z = -0.9
        else:
            cmd.linear.x = 0.4 if front > 1.5 else 0.25
            cmd.angular.z = max(-0.7, min(0.7, 1.5 * (left - WALL)))
        pub.publish(cmd)

    rospy.Subscriber("/scan", LaserScan, on_scan, queue_size=1)
    while rospy.get_time() == 0 and not rospy.is_shutdown():
        rospy.sleep(0.01)
    start = rospy.get_time()
    while not rospy.is_shutdown() and rospy.get_time() - start < duration:
        rospy.sleep(0.1)
    pub.publish(Twist())
    print("teleop stand-in: drove %.0f s of ROS time" % (rospy.get_time() - start))


if __name__ == "__main__":
    main()
