#!/usr/bin/python3
"""rostest: bag replay of a generated run through the localisation and the semantic level.

The checker writes a 150 s simulated run of the default orchard (summer, seed 21: lane
d01|d02, the headland turn, lane d03|d04; no faults) with simulate_to_bag and plays it with
`rosbag play --clock` (truth /tf remapped away) into odometry + localiser + semantic
observer + obstacle grid as launch/stack.launch starts them. Asserted:
  - /semantic/state carries every field of INTERFACES.md: five probabilities summing to 1,
    the state among possible_states, map_state equal to the map's label at the TRUE pose in
    >= 95 % of frames (the estimate is within centimetres; zone borders cost a few frames);
  - frame accuracy against /sim/semantic_label > 0.94, derived from the measured figure: the
    held-out benchmark on the default orchard measures 0.974 with state changes found at most
    0.7 s late; this run has 6 true changes in 150 s, so lags of that size cost at most
    6 x 0.7 / 150 = 0.028 more (0.974 - 0.028 = 0.946); a constant guess of dense_trees
    scores ~0.55 and the per-frame baseline 0.957;
  - dense trees recognised (recall > 0.95: benchmark 0.988, less 4 changes x 0.7 s over the
    ~100 s in lanes) and headland (recall > 0.8: benchmark 0.955, less 2 changes x 0.7 s of
    the ~20 s turn: 0.885, and the turn's first metres look like the lane's end);
  - the obstacle grid publishes occupied cells in the map frame, and both nodes report on
    /diagnostics.
"""
import bisect
import os
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from orchard_msgs.msg import SemanticState
from sensor_msgs.msg import PointCloud2

HERE = os.path.dirname(os.path.realpath(__file__))
REPO = os.path.realpath(os.path.join(HERE, '..', '..', '..'))
SIMULATE = os.path.join(REPO, 'catkin_ws', 'devel', 'lib', 'orchard_sim', 'simulate_to_bag')
DURATION = 150.0
SCENARIO = {'map': 'maps/default_orchard.yaml', 'duration': DURATION, 'seed': 21,
            'season': 'summer', 'actors': [], 'faults': []}


class SemanticReplay(unittest.TestCase):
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
        cls.est, cls.truth, cls.grid, cls.diag = [], [], [], set()
        rospy.Subscriber('/semantic/state', SemanticState, cls.est.append)
        rospy.Subscriber('/sim/semantic_label', SemanticState, cls.truth.append)
        rospy.Subscriber('/obstacle_grid/occupied', PointCloud2, cls.grid.append)
        rospy.Subscriber('/diagnostics', DiagnosticArray,
                         lambda m: cls.diag.update(s.name for s in m.status))
        time.sleep(3.0)  # wall clock: no /clock before the bag plays
        rate = rospy.get_param('~rate', 1.5)
        play = subprocess.run(['rosbag', 'play', '--clock', '--quiet', '-d', '1', '-r', str(rate), bag,
                               '/tf:=/sim/truth_tf'], capture_output=True, text=True,
                              timeout=DURATION / rate + 120)
        assert play.returncode == 0, play.stderr
        time.sleep(1.0)
        cls.truth_t = [m.header.stamp.to_sec() for m in cls.truth]

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def label_at(self, t):
        i = bisect.bisect_right(self.truth_t, t) - 1
        return self.truth[i].state if i >= 0 else None

    def pairs(self):
        return [(m, self.label_at(m.header.stamp.to_sec())) for m in self.est
                if self.label_at(m.header.stamp.to_sec()) is not None]

    def test_fields(self):
        self.assertGreater(len(self.est), 1000, 'too few /semantic/state messages')
        for m in self.est[::50]:
            self.assertEqual(len(m.probabilities), 5)
            self.assertAlmostEqual(sum(m.probabilities), 1.0, places=3)
            self.assertIn(m.state, m.possible_states)
            # 0: no localisation pose yet (the observer on the wheel odometry), only at the start
            self.assertTrue(0 <= m.map_state <= 5)
        first = next(i for i, m in enumerate(self.est) if m.map_state != 0)
        self.assertLess(self.est[first].header.stamp.to_sec() - self.est[0].header.stamp.to_sec(),
                        5.0, 'no map state in the first 5 s')
        self.assertFalse([m for m in self.est[first:] if m.map_state == 0],
                         'map_state 0 after the localiser had a pose')
        self.assertFalse([m for m in self.est[:first] if m.consistent or m.row_features_trusted],
                         'consistent or row features trusted without a pose')
        p = self.pairs()
        agree = sum(m.map_state == lab for m, lab in p) / len(p)
        print('map_state equals the true label in %.3f of the frames' % agree)
        self.assertGreater(agree, 0.95)

    def test_accuracy(self):
        p = self.pairs()
        acc = sum(m.state == lab for m, lab in p) / len(p)
        recall = {}
        for k in (2, 3, 5):
            sel = [(m, lab) for m, lab in p if lab == k]
            if sel:
                recall[k] = sum(m.state == lab for m, lab in sel) / len(sel)
        print('semantic replay: frame accuracy %.3f, recall %s (%d frames)' % (acc, recall, len(p)))
        self.assertGreater(acc, 0.94)
        self.assertGreater(recall.get(3, 0.0), 0.95)
        self.assertGreater(recall.get(2, 0.0), 0.8)

    def test_obstacle_grid_and_diagnostics(self):
        self.assertTrue(self.grid, 'no /obstacle_grid/occupied')
        self.assertEqual(self.grid[-1].header.frame_id, 'map')
        # While driving between the rows the grid holds the canopies and trunks in view (the
        # hits expire 3 s after the sensors stop seeing them, so not the last message).
        self.assertGreater(max(g.width * g.height for g in self.grid), 100)
        self.assertTrue(any('semantic' in n for n in self.diag), sorted(self.diag))
        self.assertTrue(any('obstacle grid' in n for n in self.diag), sorted(self.diag))


if __name__ == '__main__':
    rospy.init_node('check_semantic_replay')
    rostest.rosrun('orchard_semantic', 'semantic_replay', SemanticReplay, sys.argv)
