#!/usr/bin/python3
"""rostest: real receiver logs (../shared/data/nmea, read in place) written to a
pseudo-terminal; the GNSS nodelet must publish one fix per GGA with the quality kept as
received, GST sigmas where the receiver sent GST, no checksum errors on clean logs, and
reconnect after every unplug (the pty is closed and recreated between logs)."""
import math
import os
import pty
import re
import sys
import time
import tty
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from orchard_msgs.msg import GnssStatus
from sensor_msgs.msg import NavSatFix, NavSatStatus

EXPECTED = {  # log -> (GGA quality, NavSatStatus)
    'rtk-fixed-gnrmc-gngga.log': (4, NavSatStatus.STATUS_GBAS_FIX),
    'gpsd-skytraq-dgps.log': (2, NavSatStatus.STATUS_SBAS_FIX),
    'gpsd-ublox-zed-f9p-nmea.log': (1, NavSatStatus.STATUS_FIX),
    'gpsd-polarx2.log': (None, None),
}
GGA = re.compile(r'^\$..GGA,')


class Device:
    """A pseudo-terminal behind a stable name, like a USB receiver with a udev link."""

    def __init__(self, link):
        self.link = link
        self.master = None

    def plug(self):
        self.master, slave = pty.openpty()
        tty.setraw(slave)
        self.slave = slave
        tmp = self.link + '.tmp'
        if os.path.lexists(tmp):
            os.unlink(tmp)
        os.symlink(os.ttyname(slave), tmp)
        os.rename(tmp, self.link)

    def unplug(self):
        os.close(self.master)
        os.close(self.slave)
        self.master = None


class GnssRealLogs(unittest.TestCase):
    def setUp(self):
        self.fixes, self.status, self.diag = [], [], {}
        rospy.Subscriber('/gps/fix', NavSatFix, self.fixes.append, queue_size=1000)
        rospy.Subscriber('/gps/status', GnssStatus, self.status.append, queue_size=1000)
        rospy.Subscriber('/diagnostics', DiagnosticArray, self.on_diag)
        self.dev = Device(rospy.get_param('~link'))
        self.logs = rospy.get_param('~logs')
        self.assertTrue(os.path.isdir(self.logs), 'real NMEA logs missing: %s' % self.logs)

    def tearDown(self):
        if os.path.lexists(self.dev.link):
            os.unlink(self.dev.link)

    def on_diag(self, arr):
        for s in arr.status:
            if s.name.endswith(': gnss'):
                self.diag = {kv.key: kv.value for kv in s.values}
                self.diag['message'] = s.message

    def wait(self, cond, timeout):
        end = time.time() + timeout
        while time.time() < end and not cond():
            time.sleep(0.05)
        return cond()

    def play(self, name):
        with open(os.path.join(self.logs, name), 'rb') as f:
            lines = f.read().splitlines(keepends=True)
        ggas = sum(1 for l in lines if GGA.match(l.decode('ascii', 'replace')))
        start = len(self.fixes)
        first = 'message' not in self.diag
        reconnects = int(self.diag.get('reconnects', 0))
        self.dev.plug()
        # Wait until the driver has (re)opened the port (it retries once a second).
        if first:
            opened = self.wait(lambda: 'message' in self.diag and
                               'not open' not in self.diag['message'], 10)
        else:
            opened = self.wait(lambda: int(self.diag.get('reconnects', 0)) > reconnects, 10)
        self.assertTrue(opened, self.diag)
        for i, line in enumerate(lines):
            os.write(self.dev.master, line if line.endswith(b'\n') else line + b'\r\n')
            if i % 20 == 0:
                time.sleep(0.01)
        got = self.wait(lambda: len(self.fixes) - start >= ggas, 15)
        time.sleep(0.5)
        self.dev.unplug()
        return ggas, self.fixes[start:], self.status[start:], got

    def test_real_logs(self):
        for name, (quality, status) in EXPECTED.items():
            ggas, fixes, status_msgs, got = self.play(name)
            self.assertTrue(got, '%s: %d of %d fixes' % (name, len(fixes), ggas))
            self.assertEqual(len(fixes), ggas, name)
            for f in fixes:
                self.assertEqual(f.header.frame_id, 'gps_antenna')
            if quality is not None:
                self.assertTrue(all(s.quality == quality for s in status_msgs), name)
                self.assertTrue(all(f.status.status == status for f in fixes), name)
            if name == 'rtk-fixed-gnrmc-gngga.log':
                self.assertTrue(all(s.satellites == 12 for s in status_msgs))
                # RTK fixed and near-stationary: every fix within a metre of the first.
                lat0, lon0 = fixes[0].latitude, fixes[0].longitude
                for f in fixes:
                    dn = (f.latitude - lat0) * 111320.0
                    de = (f.longitude - lon0) * 111320.0 * math.cos(math.radians(lat0))
                    self.assertLess(math.hypot(dn, de), 1.0)
            if name == 'gpsd-polarx2.log':
                with_gst = [s for s in status_msgs if not math.isnan(s.sigma_lat)]
                self.assertGreaterEqual(len(with_gst), len(status_msgs) - 1)
                known = [f for f in fixes
                         if f.position_covariance_type == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN]
                self.assertGreaterEqual(len(known), len(fixes) - 1)
        self.assertTrue(self.wait(lambda: int(self.diag.get('reconnects', 0)) >= 3, 10),
                        self.diag)
        self.assertEqual(int(self.diag.get('checksum_errors', -1)), 0, self.diag)


if __name__ == '__main__':
    rospy.init_node('check_gnss_real_logs')
    rostest.rosrun('orchard_drivers', 'gnss_real_logs', GnssRealLogs, sys.argv)
