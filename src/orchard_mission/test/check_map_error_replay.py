#!/usr/bin/python3
"""rostest: bag replay of a map-error run through the whole stack's nodelets.

The checker writes an open-loop run of the world maps/map_errors/cherry_cleared.yaml (the
north half of cherry rows c01 and c02 cleared: last trees at y = 35, the world's treatment
area ends at 36.5) with simulate_to_bag: the tractor comes up lane c01|c02 from the south
headland (an `approach:` along the lane centre, x = 65.5) into the north headland. It plays
the bag with `rosbag play --clock` (truth /tf remapped away) into launch/stack.launch --
odometry, localiser, semantic observer and supervisor, obstacle grid, mission supervisor --
whose map is maps/default_orchard.yaml (the rows still there up to y = 70, dense trees and
treatment area) and whose mission is lane c01|c02 north with the sprayer on `auto`. The
tractor's motion is the bag's; the decisions are the stack's, from the localiser's pose.
Asserted (cleared_lane.py, shared with the closed-loop case): the inconsistency, row
features off and no row line fused in the cleared part, the sprayer command
(/implement/sprayer) on in the trees and off where the world has none (0.5 s tolerance), the
recovery in the north headland.
"""
import os
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest
import yaml
from nav_msgs.msg import Odometry
from orchard_msgs.msg import LocalisationSupervisorState, MissionState, SemanticState
from std_msgs.msg import Bool

import cleared_lane

HERE = os.path.dirname(os.path.realpath(__file__))
REPO = os.path.realpath(os.path.join(HERE, '..', '..', '..'))
SIMULATE = os.path.join(REPO, 'catkin_ws', 'devel', 'lib', 'orchard_sim', 'simulate_to_bag')
# From y = -6 to y = 84 at the approach's 2 m/s, and a little standing time in the headland.
DURATION = 52.0
SCENARIO = {'map': 'maps/map_errors/cherry_cleared.yaml', 'duration': DURATION, 'seed': 23,
            'season': 'summer', 'approach': [[65.5, -6.0], [65.5, 84.0]], 'actors': [],
            'faults': []}


class MapErrorReplay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        scen = os.path.join(cls.tmp.name, 'run.yaml')
        with open(scen, 'w') as f:
            yaml.safe_dump(SCENARIO, f)
        bag = os.path.join(cls.tmp.name, 'run.bag')
        sim = subprocess.run([SIMULATE, '--scenario', scen, '--out', bag, '--repo-root', REPO,
                              '--quiet'], capture_output=True, text=True, timeout=300)
        assert sim.returncode == 0, sim.stderr
        cls.semantic, cls.loc, cls.sprayer, cls.truth = [], [], [], []
        rospy.Subscriber('/semantic/state', SemanticState, cls.semantic.append)
        rospy.Subscriber('/localisation/supervisor', LocalisationSupervisorState,
                         cls.loc.append)
        rospy.Subscriber('/implement/sprayer', Bool,
                         lambda m: cls.sprayer.append((rospy.get_time(), m.data)))
        rospy.Subscriber('/sim/ground_truth', Odometry, cls.truth.append)
        cls.mission = []
        rospy.Subscriber('/mission/state', MissionState, cls.mission.append)
        time.sleep(3.0)  # wall clock: no /clock before the bag plays
        rate = rospy.get_param('~rate', 1.0)
        play = subprocess.run(['rosbag', 'play', '--clock', '--quiet', '-d', '1', '-r', str(rate),
                               bag, '/tf:=/sim/truth_tf'], capture_output=True, text=True,
                              timeout=DURATION / rate + 120)
        assert play.returncode == 0, play.stderr
        time.sleep(1.0)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_the_wrong_map_is_caught_and_its_consequences_applied(self):
        self.assertGreater(len(self.truth), 1000, 'no ground truth from the bag')
        cleared_lane.check(
            self, 'map-error replay',
            [(m.header.stamp.to_sec(), m.pose.pose.position.y) for m in self.truth],
            self.semantic, self.loc, self.sprayer, self.mission)


if __name__ == '__main__':
    rospy.init_node('check_map_error_replay')
    rostest.rosrun('orchard_mission', 'map_error_replay', MapErrorReplay, sys.argv)
