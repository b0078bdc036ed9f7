#!/usr/bin/python3
"""rostest: the LMS-200 nodelet configures an emulated scanner through the real telegram
protocol on a pseudo-terminal and publishes its scans; garbage and bad CRCs are dropped and
counted; after an unplug the driver reconnects, repeats the dialogue and streams again."""
import math
import sys
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import LaserScan


class Lms200Pty(unittest.TestCase):
    def setUp(self):
        self.scans, self.diag = [], {}
        rospy.Subscriber('/scan', LaserScan, self.on_scan, queue_size=1000)
        rospy.Subscriber('/diagnostics', DiagnosticArray, self.on_diag)

    def on_scan(self, m):
        self.scans.append((time.time(), m))

    def on_diag(self, arr):
        for s in arr.status:
            if s.name.endswith(': lms200'):
                self.diag = {kv.key: kv.value for kv in s.values}

    def test_dialogue_stream_faults_and_replug(self):
        end = time.time() + 7.0
        while time.time() < end and len(self.scans) < 100:
            time.sleep(0.05)
        self.assertGreater(len(self.scans), 60, 'no stream after the dialogue: %s' % self.diag)
        m = self.scans[-1][1]
        self.assertEqual(len(m.ranges), 361)  # 180 deg at 0.5 deg, as configured
        self.assertAlmostEqual(m.angle_min, -math.pi / 2, places=5)
        self.assertAlmostEqual(m.angle_increment, math.pi / 360, places=6)
        self.assertEqual(m.header.frame_id, 'laser')
        self.assertTrue(math.isinf(m.ranges[7]))  # no return -> +Inf (REP-117)
        # The emulator's pattern: beam i of scan k at 1 + 0.01 ((i + k) mod 500) m, in mm.
        k = int(round((m.ranges[0] - 1.0) / 0.01))
        for i, r in enumerate(m.ranges):
            if i != 7:
                self.assertAlmostEqual(r, 1.0 + 0.01 * ((i + k) % 500), delta=0.0011)
        # Unplug at 8 s for 2 s (emulator clock): a gap, then scans again.
        end = time.time() + 25.0
        while time.time() < end and int(self.diag.get('reconnects', 0)) < 1:
            time.sleep(0.1)
        n = len(self.scans)
        end = time.time() + 15.0
        while time.time() < end and len(self.scans) < n + 60:
            time.sleep(0.1)
        self.assertGreater(len(self.scans), n + 30, 'no scans after the replug: %s' % self.diag)
        gaps = [b[0] - a[0] for a, b in zip(self.scans, self.scans[1:])]
        self.assertGreater(max(gaps), 1.5)  # the unplug shows as a gap
        self.assertGreater(int(self.diag['crc_errors']), 0)
        self.assertGreater(int(self.diag['garbage_bytes']), 0)
        self.assertGreaterEqual(int(self.diag['reconnects']), 1)
        # Rate while streaming: 37.5 Hz less the corrupted telegrams (1 in 7).
        t = [s[0] for s in self.scans[-40:]]
        rate = (len(t) - 1) / (t[-1] - t[0])
        self.assertGreater(rate, 37.5 * 6 / 7 * 0.8)
        self.assertLess(rate, 37.5 * 1.2)


if __name__ == '__main__':
    rospy.init_node('check_lms200_pty')
    rostest.rosrun('orchard_drivers', 'lms200_pty', Lms200Pty, sys.argv)
