#!/usr/bin/python3
"""rostest: the map nodelet latches its markers and datum and reports on /diagnostics."""
import math
import os
import sys
import time
import unittest

import rospy
import rostest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import NavSatFix
from visualization_msgs.msg import MarkerArray

MAP = os.path.join(os.path.dirname(os.path.realpath(__file__)), '..', '..', '..', 'maps',
                   'default_orchard.yaml')


class MapMarkers(unittest.TestCase):
    def setUp(self):
        with open(MAP) as f:
            self.map = yaml.safe_load(f)

    def test_markers_are_latched_and_complete(self):
        # Subscribe late, after the publisher is long up: only a latched topic answers.
        rospy.sleep(2.0)
        msg = rospy.wait_for_message('/orchard_map/markers', MarkerArray, timeout=20.0)
        by_ns = {}
        for m in msg.markers:
            by_ns.setdefault(m.ns, []).append(m)
            self.assertEqual(m.header.frame_id, 'map')
        self.assertEqual(len(by_ns['zones']), len(self.map['zones']))
        self.assertEqual(len(by_ns['structures']), 2 * len(self.map['structures']))  # wall + top line
        # Trunks: every planted, non-missing tree, by the rule of INTERFACES.md.
        expected = 0
        for r in self.map['rows']:
            length = math.dist(r['start'], r['end'])
            expected += int(math.floor(length / r['tree_spacing'] + 1e-9)) + 1
            expected -= len(r.get('missing_trees', []))
        self.assertEqual(sum(len(m.points) for m in by_ns['trunks']), expected)
        self.assertEqual(len(by_ns['row_ids']), len(self.map['rows']))
        self.assertIn('treatment_areas', by_ns)
        # Zone fills are triangle lists: a multiple of 3 vertices, n-2 triangles per polygon.
        for m, z in zip(sorted(by_ns['zones'], key=lambda m: m.id), self.map['zones']):
            self.assertEqual(len(m.points) % 3, 0)

    def test_datum_is_latched(self):
        rospy.sleep(1.0)
        fix = rospy.wait_for_message('/orchard_map/datum', NavSatFix, timeout=20.0)
        self.assertAlmostEqual(fix.latitude, 55.67, delta=0.05)
        self.assertAlmostEqual(fix.longitude, 12.30, delta=0.05)

    def test_diagnostics_ok(self):
        # One subscriber for the whole wait: the map's and FixToMap's arrays alternate.
        found = []

        def on_diag(arr):
            found.extend(s for s in arr.status if s.name.endswith(': map'))

        sub = rospy.Subscriber('/diagnostics', DiagnosticArray, on_diag)
        deadline = time.time() + 20.0
        while time.time() < deadline and not found and not rospy.is_shutdown():
            time.sleep(0.1)
        sub.unregister()
        self.assertTrue(found, 'no map diagnostics received')
        s = found[0]
        self.assertEqual(s.level, DiagnosticStatus.OK, s.message)
        values = {kv.key: kv.value for kv in s.values}
        self.assertEqual(int(values['rows']), len(self.map['rows']))


if __name__ == '__main__':
    rospy.init_node('check_markers')
    rostest.rosrun('orchard_map', 'map_markers', MapMarkers, sys.argv)
