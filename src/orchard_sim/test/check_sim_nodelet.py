#!/usr/bin/python3
"""rostest: the simulator nodelet on /clock, its topics and tf, and the closed loop.

The tractor obeys /drive/command; without a fresh command for 0.5 s it stops by itself
(the drive control's fail-safe), within the deceleration limit.
"""
import math
import sys
import time
import unittest

import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from orchard_msgs.msg import DriveCommand
from sensor_msgs.msg import LaserScan

MAX_ACCEL = 0.8  # m/s^2, TractorParams default
TIMEOUT = 0.5    # s, SimulationParams::command_timeout


class SimNodelet(unittest.TestCase):
    def setUp(self):
        self.truth = None
        self.scans = []
        rospy.Subscriber('/sim/ground_truth', Odometry, self.on_truth)
        rospy.Subscriber('/scan', LaserScan, lambda m: self.scans.append(m.header.stamp.to_sec()))
        self.cmd = rospy.Publisher('/drive/command', DriveCommand, queue_size=10)
        deadline = time.time() + 30.0  # wall clock: sim time starts at 0 before /clock
        while self.truth is None and not rospy.is_shutdown():
            time.sleep(0.1)
            if time.time() > deadline:
                self.fail('no ground truth')

    def on_truth(self, m):
        self.truth = m

    def drive(self, speed, duration):
        end = rospy.get_time() + duration
        while rospy.get_time() < end and not rospy.is_shutdown():
            c = DriveCommand()
            c.header.stamp = rospy.Time.now()
            c.speed = speed
            self.cmd.publish(c)
            rospy.sleep(0.05)

    def test_closed_loop_and_failsafe(self):
        # Sim time runs (use_sim_time) and the laser comes at its rate in sim time.
        self.assertGreater(rospy.Time.now().to_sec(), 1e9)
        p0 = self.truth.pose.pose.position
        self.drive(1.0, 5.0)
        v = self.truth.twist.twist.linear.x
        self.assertAlmostEqual(v, 1.0, delta=0.1)  # reached in 1.25 s at 0.8 m/s^2
        p1 = self.truth.pose.pose.position
        moved = math.hypot(p1.x - p0.x, p1.y - p0.y)
        # 5 s at 1 m/s minus the acceleration phase (0.625 m lost), slip of a few percent
        self.assertGreater(moved, 3.8)
        self.assertLess(moved, 5.2)
        n = len(self.scans)
        rate = (n - 1) / (self.scans[-1] - self.scans[0])
        self.assertAlmostEqual(rate, 37.5, delta=1.0)
        # Stop commanding: after the timeout plus the braking time it stands still.
        rospy.sleep(TIMEOUT + 1.0 / MAX_ACCEL + 0.5)
        self.assertLess(abs(self.truth.twist.twist.linear.x), 0.05)

    def test_tf_chain_to_the_sensors(self):
        buf = tf2_ros.Buffer()
        tf2_ros.TransformListener(buf)
        for frame in ('laser', 'stereo_link', 'gps_antenna', 'imu_link'):
            t = buf.lookup_transform('map', frame, rospy.Time(0), rospy.Duration(10.0))
            self.assertTrue(math.isfinite(t.transform.translation.x))

    def test_diagnostics(self):
        # One subscriber for the whole wait: the simulator's, the map's and FixToMap's arrays
        # alternate on /diagnostics.
        found = []

        def on_diag(arr):
            found.extend(s for s in arr.status if 'simulator' in s.name)

        sub = rospy.Subscriber('/diagnostics', DiagnosticArray, on_diag)
        deadline = time.time() + 20.0
        while time.time() < deadline and not found:
            time.sleep(0.1)
        sub.unregister()
        self.assertTrue(found, 'no simulator diagnostics')
        self.assertLessEqual(found[0].level, DiagnosticStatus.WARN, found[0].message)


if __name__ == '__main__':
    rospy.init_node('check_sim_nodelet')
    rostest.rosrun('orchard_sim', 'sim_nodelet', SimNodelet, sys.argv)
