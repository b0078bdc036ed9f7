#!/usr/bin/python3
"""rostest: /scan and /gps/fix from the real drivers, fed by the simulator's serial
emulation, match what the simulator sent (published on sim/emulated/*): ranges to the
LMS-200's millimetre, positions to the NMEA resolution, qualities unchanged."""
import bisect
import math
import sys
import time
import unittest

import rospy
import rostest
from orchard_msgs.msg import GnssStatus
from sensor_msgs.msg import LaserScan, NavSatFix


class SimSerialDrivers(unittest.TestCase):
    def setUp(self):
        self.data = {k: [] for k in ('scan', 'sim_scan', 'fix', 'sim_fix', 'status',
                                     'sim_status')}
        for key, topic, typ in (('scan', '/scan', LaserScan),
                                ('sim_scan', '/sim/emulated/scan', LaserScan),
                                ('fix', '/gps/fix', NavSatFix),
                                ('sim_fix', '/sim/emulated/gps/fix', NavSatFix),
                                ('status', '/gps/status', GnssStatus),
                                ('sim_status', '/sim/emulated/gps/status', GnssStatus)):
            rospy.Subscriber(topic, typ, self.data[key].append, queue_size=2000)

    def test_drivers_reproduce_the_simulated_instruments(self):
        end = time.time() + 40.0
        while time.time() < end and (len(self.data['scan']) < 300 or len(self.data['fix']) < 80):
            time.sleep(0.1)
        scans, sims = self.data['scan'], self.data['sim_scan']
        self.assertGreaterEqual(len(scans), 300, 'driver scans: %d' % len(scans))
        # Each driver scan is one the simulator sent, to the millimetre (mm telegrams).
        sim_by_stamp = sorted(sims, key=lambda m: m.header.stamp.to_sec())
        stamps = [m.header.stamp.to_sec() for m in sim_by_stamp]
        matched, offsets = 0, []
        for s in scans[-250:]:
            t = s.header.stamp.to_sec()
            i = bisect.bisect_left(stamps, t)
            for j in range(max(0, i - 8), min(len(stamps), i + 8)):
                ref = sim_by_stamp[j].ranges
                if len(ref) != len(s.ranges):
                    continue
                if all((math.isinf(a) and math.isinf(b)) or abs(a - b) <= 0.0006
                       for a, b in zip(s.ranges, ref)):
                    matched += 1
                    offsets.append(t - stamps[j])
                    break
        last = scans[-1]
        near = min(sim_by_stamp, key=lambda m: abs(m.header.stamp.to_sec() - last.header.stamp.to_sec()))
        self.assertGreaterEqual(matched, 0.95 * 250, 'matched %d of 250 scans; last driver scan '
                                '%.3f %s, nearest simulated %.3f %s' % (
                                    matched, last.header.stamp.to_sec(), list(last.ranges[:4]),
                                    near.header.stamp.to_sec(), list(near.ranges[:4])))
        self.assertEqual(len(scans[-1].ranges), 361)
        # Stamps corrected to the first beam land within a scan period of the truth.
        offsets.sort()
        self.assertLess(abs(offsets[len(offsets) // 2]), 1.0 / 37.5)
        # Fixes: same position (NMEA carries 1e-7 arc minutes) and quality as simulated.
        fixes, sim_fixes = self.data['fix'], self.data['sim_fix']
        self.assertGreaterEqual(len(fixes), 80)
        fstamps = [m.header.stamp.to_sec() for m in sim_fixes]
        close = 0
        for f in fixes[-60:]:
            i = bisect.bisect_left(fstamps, f.header.stamp.to_sec())
            cands = sim_fixes[max(0, i - 3):i + 3]
            if any(abs(c.latitude - f.latitude) < 1e-8 and abs(c.longitude - f.longitude) < 1e-8
                   and abs(c.altitude - f.altitude) < 0.002 and c.status.status == f.status.status
                   for c in cands):
                close += 1
        self.assertGreaterEqual(close, 57, '%d of 60 fixes match' % close)
        q_driver = {m.quality for m in self.data['status'][-60:]}
        q_sim = {m.quality for m in self.data['sim_status']}
        self.assertTrue(q_driver <= q_sim, (q_driver, q_sim))


if __name__ == '__main__':
    rospy.init_node('check_sim_serial_drivers')
    rostest.rosrun('orchard_sim', 'sim_serial_drivers', SimSerialDrivers, sys.argv)
