#!/usr/bin/python3
"""rostest: the odometry nodelet fed synthetic encoder ticks, steering and gyro.

A 2 s straight run at 1.5 m/s, then 2 s on a circle of R = 6 m (yaw rate 0.25 rad/s), with
the counts and the gyro of a tractor whose parameters are config/odometry.yaml (so the
nodelet must have loaded the file: its encoder scale and gyro bias are in the data).
Checks /odom (frames, pose, twist, covariance) and odom -> base_link on /tf.
"""
import math
import os
import sys
import unittest

import rospy
import rostest
import tf2_ros
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from orchard_msgs.msg import SteeringAngle, WheelTicks
from sensor_msgs.msg import Imu

HERE = os.path.dirname(os.path.realpath(__file__))
with open(os.path.join(HERE, '..', 'config', 'odometry.yaml')) as f:
    P = yaml.safe_load(f)
Q = 2 * math.pi * P['wheel_radius'] / P['counts_per_rev']  # nominal metres per count
V, R, T_STRAIGHT, T_TURN = 1.5, 6.0, 2.0, 2.0
W = V / R


class OdometryNodelet(unittest.TestCase):
    def setUp(self):
        self.odom = []
        self.diag = []
        rospy.Subscriber('/odom', Odometry, self.odom.append)
        rospy.Subscriber('/diagnostics', DiagnosticArray, self.on_diag)
        self.ticks = rospy.Publisher('/wheel/ticks', WheelTicks, queue_size=100)
        self.steer = rospy.Publisher('/steering/angle', SteeringAngle, queue_size=100)
        self.imu = rospy.Publisher('/imu/data', Imu, queue_size=100)
        self.tf = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.tf)
        deadline = rospy.get_time() + 20.0
        while self.ticks.get_num_connections() == 0 or self.imu.get_num_connections() == 0:
            rospy.sleep(0.1)
            self.assertLess(rospy.get_time(), deadline, 'the nodelet did not subscribe')

    def on_diag(self, m):
        self.diag.extend(s for s in m.status if 'odometry' in s.name)

    def run_drive(self):
        """Publishes at 100 Hz (ticks and steering every 2nd sample); returns the last stamp."""
        t0 = rospy.get_time()
        wl = wr = 0.0
        rate = rospy.Rate(100)
        n = int(round((T_STRAIGHT + T_TURN) * 100))
        stamp = None
        for i in range(n + 1):
            turning = i > T_STRAIGHT * 100
            w = W if turning else 0.0
            if i > 0:
                wl += (V - w * P['track_width'] / 2) * 0.01
                wr += (V + w * P['track_width'] / 2) * 0.01
            stamp = rospy.Time.from_sec(t0 + 0.01 * i)
            g = Imu()
            g.header.stamp = stamp
            g.header.frame_id = 'imu_link'
            g.angular_velocity.z = w + P['gyro_bias']
            self.imu.publish(g)
            if i % 2 == 0:
                s = SteeringAngle()
                s.header.stamp = stamp
                s.angle = math.atan(P['wheelbase'] / R) if turning else 0.0
                self.steer.publish(s)
                k = WheelTicks()
                k.header.stamp = stamp
                k.left = int(round(wl * P['encoder_scale'] / Q))
                k.right = int(round(wr * P['encoder_scale'] / Q))
                self.ticks.publish(k)
            if i == T_STRAIGHT * 100:
                rospy.sleep(0.3)
                self.check_pose(3.0, 0.0, 0.0, 0.005, 0.002)
            rate.sleep()
        return stamp

    def check_pose(self, x, y, yaw, pos_tol, yaw_tol):
        deadline = rospy.get_time() + 2.0
        while not self.odom and rospy.get_time() < deadline:
            rospy.sleep(0.05)
        self.assertTrue(self.odom, 'no /odom')
        o = self.odom[-1]
        p = o.pose.pose
        self.assertAlmostEqual(p.position.x, x, delta=pos_tol)
        self.assertAlmostEqual(p.position.y, y, delta=pos_tol)
        got_yaw = 2 * math.atan2(p.orientation.z, p.orientation.w)
        self.assertAlmostEqual(got_yaw, yaw, delta=yaw_tol)

    def test_straight_then_turn(self):
        last = self.run_drive()
        rospy.sleep(0.5)
        # Tolerances: the count quantisation (1.3 mm) and, at the start of the turn, up to
        # two encoder steps (40 ms) whose gyro samples arrived after the ticks on their own
        # connection: 0.04 s * 0.25 rad/s = 0.01 rad, times the 3 m driven since.
        yaw = W * T_TURN
        self.check_pose(3.0 + R * math.sin(yaw), R * (1 - math.cos(yaw)), yaw, 0.04, 0.012)
        o = self.odom[-1]
        self.assertEqual(o.header.frame_id, 'odom')
        self.assertEqual(o.child_frame_id, 'base_link')
        self.assertEqual(o.header.stamp, last)
        # 50 Hz: one /odom per tick message (the first one included).
        self.assertGreaterEqual(len(self.odom), 195)
        self.assertLessEqual(len(self.odom), 201 + 25)  # + the still messages before, none
        self.assertAlmostEqual(o.twist.twist.linear.x, V, delta=0.01)  # quantisation / 20 ms
        self.assertAlmostEqual(o.twist.twist.angular.z, W, delta=0.01)
        cov = o.pose.covariance
        self.assertGreater(cov[0], 0.0)
        self.assertGreater(cov[7], 0.0)
        self.assertGreater(cov[35], 0.0)
        # after 6 m: var along track ~ sigma_distance^2 * 6 m (order of magnitude)
        self.assertLess(cov[0] + cov[7], 0.05)
        self.assertGreater(cov[0] + cov[7], P['sigma_distance'] ** 2 * 6.0 * 0.3)
        # The same pose on /tf.
        tr = self.tf.lookup_transform('odom', 'base_link', last, rospy.Duration(2.0))
        self.assertAlmostEqual(tr.transform.translation.x, o.pose.pose.position.x, places=6)
        self.assertAlmostEqual(tr.transform.translation.y, o.pose.pose.position.y, places=6)
        self.assertAlmostEqual(tr.transform.rotation.z, o.pose.pose.orientation.z, places=6)
        # /diagnostics (1 Hz): while driving ~50 Hz ticks, nothing rejected, the gyro used;
        # once the ticks stop, an error within the next two updates.
        driving = [d for d in self.diag if float(dict((kv.key, kv.value)
                                                      for kv in d.values)['encoder rate (Hz)']) > 0]
        self.assertTrue(driving, 'no odometry status on /diagnostics while driving')
        # The test publishes from Python at 50 Hz; on a loaded 2-core CI machine it can lag, so
        # the reported rate only has to be of that order (a per-second count, +-10 Hz).
        full = [d for d in driving
                if abs(float({kv.key: kv.value for kv in d.values}['encoder rate (Hz)']) - 50) < 10]
        self.assertTrue(full, 'encoder rate never ~50 Hz on /diagnostics')
        values = {kv.key: kv.value for kv in full[-1].values}
        self.assertEqual(values['rejected count jumps'], '0')
        self.assertEqual(values['heading source used'], 'gyro')
        self.assertLessEqual(int(values['encoder messages']), len(self.odom))
        self.assertEqual(full[-1].level, DiagnosticStatus.OK)
        deadline = rospy.get_time() + 3.0
        while self.diag[-1].level != DiagnosticStatus.ERROR and rospy.get_time() < deadline:
            rospy.sleep(0.1)
        self.assertEqual(self.diag[-1].level, DiagnosticStatus.ERROR)
        self.assertIn('no wheel encoder', self.diag[-1].message)

if __name__ == '__main__':
    rospy.init_node('check_odometry_nodelet')
    rostest.rosrun('orchard_drivers', 'odometry_nodelet', OdometryNodelet, sys.argv)
