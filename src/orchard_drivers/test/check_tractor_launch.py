#!/usr/bin/python3
"""rostest: launch/tractor.launch brings the drivers up in one nodelet manager: /scan from
the (emulated) LMS-200 after its start-up dialogue, /gps/fix and /gps/status from the
(real, replayed) RTK receiver log, the sensor mounts on /tf_static, the map latched."""
import os
import pty
import sys
import threading
import time
import tty
import unittest

import rospy
import rostest
import tf2_ros
from orchard_msgs.msg import GnssStatus
from sensor_msgs.msg import LaserScan, NavSatFix
from visualization_msgs.msg import MarkerArray


class TractorLaunch(unittest.TestCase):
    def setUp(self):
        self.scans, self.fixes, self.status = [], [], []
        rospy.Subscriber('/scan', LaserScan, self.scans.append, queue_size=500)
        rospy.Subscriber('/gps/fix', NavSatFix, self.fixes.append, queue_size=500)
        rospy.Subscriber('/gps/status', GnssStatus, self.status.append, queue_size=500)
        master, slave = pty.openpty()
        tty.setraw(slave)
        self.fds = (master, slave)
        link = rospy.get_param('~gnss')
        if os.path.lexists(link):
            os.unlink(link)
        os.symlink(os.ttyname(slave), link)
        with open(rospy.get_param('~log'), 'rb') as f:
            self.lines = f.read().splitlines()
        self.stop = False
        threading.Thread(target=self.receiver, daemon=True).start()

    def receiver(self):  # the receiver's 2 Hz output (one GNRMC + GNGGA pair per epoch)
        i = 0
        while not self.stop:
            for line in self.lines[i:i + 2]:
                os.write(self.fds[0], line + b'\r\n')
            i = (i + 2) % len(self.lines)
            time.sleep(0.5)

    def tearDown(self):
        self.stop = True
        link = rospy.get_param('~gnss')
        if os.path.lexists(link):
            os.unlink(link)

    def test_drivers_publish(self):
        end = time.time() + 40.0
        while time.time() < end and (len(self.scans) < 50 or len(self.fixes) < 5):
            time.sleep(0.1)
        self.assertGreaterEqual(len(self.scans), 50, 'scans: %d' % len(self.scans))
        self.assertEqual(len(self.scans[-1].ranges), 361)
        self.assertGreaterEqual(len(self.fixes), 5, 'fixes: %d' % len(self.fixes))
        self.assertEqual(self.status[-1].quality, 4)  # RTK fixed, kept apart from float
        buf = tf2_ros.Buffer()
        tf2_ros.TransformListener(buf)
        for frame in ('laser', 'stereo_link', 'gps_antenna', 'imu_link'):
            t = buf.lookup_transform('base_link', frame, rospy.Time(0), rospy.Duration(5.0))
            self.assertGreater(t.transform.translation.z, 0.0, frame)
        markers = rospy.wait_for_message('/orchard_map/markers', MarkerArray, timeout=10.0)
        self.assertGreater(len(markers.markers), 10)


if __name__ == '__main__':
    rospy.init_node('check_tractor_launch')
    rostest.rosrun('orchard_drivers', 'tractor_launch', TractorLaunch, sys.argv)
