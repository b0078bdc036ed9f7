#!/usr/bin/python3
"""rostest: bag replay of a generated faulted run through odometry + localiser nodelets.

The test writes a 130 s simulated run of the default orchard (summer, lane d01|d02 then the
turn into d03|d04) with simulate_to_bag, then plays it with `rosbag play --clock`, the
bag's truth /tf remapped away (the stack publishes map -> odom -> base_link itself).
Two cases (private parameter ~case), times from the first ground-truth stamp:

step_bias (localisation_replay.test):
  - gps step of 2 m across the rows at 40 s for 8 s (under the canopy of d01|d02);
  - gyro bias of 0.02 rad/s at 85 s for 12 s (lane d03|d04).
slow_faults (localisation_slow_faults_replay.test), faults a Mahalanobis gate does not see:
  - gps ramp of 2 cm/s across the rows at 30 s for 20 s (RTK float under the canopy);
  - encoder scale 1.05 at 65 s for 55 s.

Asserted for step_bias (bounds from the issue's targets, widened where the replay adds
transport):
  - the localiser initialises and publishes /localisation/odometry in map with covariance,
    map -> odom on /tf and its /diagnostics;
  - fault-free lateral error RMS in the lane (before 40 s) <= 5 cm (target 3 cm in-process;
    + the 50 ms reorder delay of stamps vs the truth interpolation);
  - the GPS step: gps excluded within 0.5 s + 0.1 s (supervisor published at 10 Hz) of the
    fault's start, position error <= 0.15 m throughout (target 10 cm lateral), and gps
    re-included no earlier than its 5 s hold time after the fault's end and within 5 + 4 s;
  - the gyro bias: gyro excluded while it lasts (isolated, not gps nor encoder), re-included
    after it ends; the estimate keeps a pose (mode not lost) all along.
Asserted for slow_faults:
  - through the ramp the lateral error stays <= 10 cm (target: worst lateral through the GPS
    faults) and the localiser's GNSS error state (/diagnostics) has taken at least half of
    the ramp's 0.4 m across the rows by its end: estimated against the laser rows, not
    followed;
  - the encoder scale: the encoder is excluded during the fault and only it (not gps, gyro
    or steering), the lateral error stays <= 10 cm, the along-track error until the
    exclusion stays below half the 5 % drift of the distance driven (the scale state), the
    mode is never lost.
"""
import bisect
import math
import os
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest
import tf2_ros
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from orchard_msgs.msg import ActiveFaults, LocalisationSupervisorState, Residuals

HERE = os.path.dirname(os.path.realpath(__file__))
REPO = os.path.realpath(os.path.join(HERE, '..', '..', '..'))
SIMULATE = os.path.join(REPO, 'catkin_ws', 'devel', 'lib', 'orchard_sim', 'simulate_to_bag')
DURATION = 130.0
STEP_START, STEP_LEN = 40.0, 8.0
BIAS_START, BIAS_LEN = 85.0, 12.0
RAMP_START, RAMP_LEN, RAMP_RATE = 30.0, 20.0, 0.02
# 55 s: under RTK float (sigma 0.25 m) the 5 s windows of speed_encoder_gps see a 5 % scale
# error at about 2 sigma; starting in the headland turn it is isolated after 40-45 s.
SCALE_START, SCALE_LEN, SCALE = 65.0, 55.0, 1.05
GPS_HOLD = 5.0  # config/localisation_supervisor.yaml gps hold_time
FAULTS = {
    'step_bias': [
        {'sensor': 'gps', 'type': 'step', 'start': STEP_START, 'duration': STEP_LEN,
         'magnitude': [2.0, 0.0]},
        {'sensor': 'gyro', 'type': 'bias', 'start': BIAS_START, 'duration': BIAS_LEN,
         'magnitude': 0.02},
    ],
    'slow_faults': [
        {'sensor': 'gps', 'type': 'ramp', 'start': RAMP_START, 'duration': RAMP_LEN,
         'magnitude': [RAMP_RATE, 0.0]},
        {'sensor': 'encoder', 'type': 'scale', 'start': SCALE_START, 'duration': SCALE_LEN,
         'magnitude': SCALE},
    ],
}


def scenario(case):
    return {'map': 'maps/default_orchard.yaml', 'duration': DURATION, 'seed': 3,
            'season': 'summer', 'actors': [], 'faults': FAULTS[case]}


def yaw(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


class Replay(unittest.TestCase):
    """Writes the case's bag, plays it through the stack and records what it publishes."""
    CASE = None

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        scen = os.path.join(cls.tmp.name, 'faulted.yaml')
        with open(scen, 'w') as f:
            yaml.safe_dump(scenario(cls.CASE), f)
        cls.bag = os.path.join(cls.tmp.name, 'faulted.bag')
        sim = subprocess.run([SIMULATE, '--scenario', scen, '--out', cls.bag, '--repo-root', REPO,
                              '--quiet'], capture_output=True, text=True, timeout=300)
        assert sim.returncode == 0, sim.stderr
        cls.est, cls.truth, cls.sup, cls.faults, cls.res, cls.diag = [], [], [], [], [], []
        rospy.Subscriber('/localisation/odometry', Odometry, cls.est.append)
        rospy.Subscriber('/sim/ground_truth', Odometry, cls.truth.append)
        rospy.Subscriber('/localisation/supervisor', LocalisationSupervisorState, cls.sup.append)
        rospy.Subscriber('/sim/faults', ActiveFaults, cls.faults.append)
        rospy.Subscriber('/localisation/residuals', Residuals, cls.res.append)
        cls.gnss_error = []  # (stamp, "east north") of the localiser's GNSS error state
        rospy.Subscriber('/diagnostics', DiagnosticArray, cls.on_diagnostics)
        cls.tf = tf2_ros.Buffer(rospy.Duration(300))
        cls.listener = tf2_ros.TransformListener(cls.tf)
        time.sleep(3.0)  # wall clock: no /clock before the bag plays; let the nodes subscribe
        rate = rospy.get_param('~rate', 2.0)
        play = subprocess.run(['rosbag', 'play', '--clock', '--quiet', '-d', '1', '-r', str(rate), cls.bag,
                               '/tf:=/sim/truth_tf'], capture_output=True, text=True,
                              timeout=DURATION / rate + 120)
        assert play.returncode == 0, play.stderr
        time.sleep(1.0)
        cls.t0 = cls.truth[0].header.stamp.to_sec() if cls.truth else 0.0
        cls.truth_t = [m.header.stamp.to_sec() for m in cls.truth]

    @classmethod
    def on_diagnostics(cls, m):
        for s in m.status:
            if 'localiser' not in s.name:
                continue
            cls.diag.append(s)
            for kv in s.values:
                if kv.key == 'GNSS error estimate (m)':
                    cls.gnss_error.append((m.header.stamp.to_sec(), kv.value))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def truth_at(self, t):
        i = bisect.bisect_left(self.truth_t, t)
        if i <= 0 or i >= len(self.truth_t):
            return None
        a, b = self.truth[i - 1], self.truth[i]
        ta, tb = self.truth_t[i - 1], self.truth_t[i]
        w = (t - ta) / (tb - ta)
        pa, pb = a.pose.pose.position, b.pose.pose.position
        ya, yb = yaw(a.pose.pose.orientation), yaw(b.pose.pose.orientation)
        dy = math.atan2(math.sin(yb - ya), math.cos(yb - ya))
        return pa.x + w * (pb.x - pa.x), pa.y + w * (pb.y - pa.y), ya + w * dy

    def errors(self, t_from, t_to):
        """(lateral, along, total, heading) errors of the estimates in [t_from, t_to] (rel.)."""
        out = []
        for m in self.est:
            t = m.header.stamp.to_sec()
            if not self.t0 + t_from <= t <= self.t0 + t_to:
                continue
            tr = self.truth_at(t)
            if tr is None:
                continue
            ex, ey = m.pose.pose.position.x - tr[0], m.pose.pose.position.y - tr[1]
            c, s = math.cos(tr[2]), math.sin(tr[2])
            eh = yaw(m.pose.pose.orientation) - tr[2]
            out.append((-s * ex + c * ey, c * ex + s * ey, math.hypot(ex, ey),
                        math.atan2(math.sin(eh), math.cos(eh))))
        return out

    def distance(self, t_from, t_to):
        """Path length of the truth in [t_from, t_to] (relative times)."""
        pts = [(m.pose.pose.position.x, m.pose.pose.position.y) for m, t in
               zip(self.truth, self.truth_t) if self.t0 + t_from <= t <= self.t0 + t_to]
        return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:]))

    def validity(self, sensor):
        """[(t_rel, valid)] from the supervisor messages."""
        out = []
        for m in self.sup:
            if sensor in m.sensors and m.mode != 'initialising':
                out.append((m.header.stamp.to_sec() - self.t0, m.valid[m.sensors.index(sensor)]))
        return out


class LocalisationReplay(Replay):
    CASE = 'step_bias'

    def test_outputs(self):
        self.assertGreater(len(self.truth), 1000, 'the bag did not play')
        self.assertGreater(len(self.est), 1000, 'no /localisation/odometry')
        m = self.est[-1]
        self.assertEqual(m.header.frame_id, 'map')
        self.assertEqual(m.child_frame_id, 'base_link')
        self.assertGreater(m.pose.covariance[0], 0.0)
        self.assertGreater(m.pose.covariance[35], 0.0)
        self.assertTrue(self.tf.can_transform('map', 'odom', rospy.Time(0)), 'no map -> odom')
        self.assertTrue(self.diag, 'no /diagnostics of the localiser')
        self.assertTrue(self.res and self.res[-1].names, 'no /localisation/residuals')
        r = self.res[-1]
        self.assertEqual(len(r.names), len(r.values))
        self.assertEqual(len(r.names), len(r.thresholds))
        self.assertEqual(len(r.names), len(r.alarm))

    def test_fault_free_accuracy_in_the_lane(self):
        e = self.errors(15.0, STEP_START)
        self.assertGreater(len(e), 500)
        rms = math.sqrt(sum(x[0] ** 2 for x in e) / len(e))
        head = math.sqrt(sum(x[3] ** 2 for x in e) / len(e))
        print('fault-free lateral RMS %.3f m, heading RMS %.2f deg' % (rms, math.degrees(head)))
        self.assertLess(rms, 0.05)
        self.assertLess(math.degrees(head), 1.0)

    def test_gps_step_excluded_and_reincluded(self):
        v = self.validity('gps')
        off = [t for t, ok in v if not ok and t >= STEP_START - 0.5]
        self.assertTrue(off, 'gps never excluded')
        self.assertLess(off[0] - STEP_START, 0.6, 'detected late: %.2f s' % (off[0] - STEP_START))
        self.assertGreaterEqual(off[0], STEP_START - 0.05, 'excluded before the fault')
        end = STEP_START + STEP_LEN
        back = [t for t, ok in v if ok and t > off[0]]
        self.assertTrue(back, 'gps never re-included')
        self.assertGreaterEqual(back[0], end + GPS_HOLD - 0.2)
        self.assertLess(back[0], end + GPS_HOLD + 4.0)
        e = self.errors(STEP_START, end + GPS_HOLD + 4.0)
        worst = max(x[2] for x in e)
        print('gps step: excluded after %.2f s, re-included %.1f s after its end, worst error '
              '%.3f m' % (off[0] - STEP_START, back[0] - end, worst))
        self.assertLess(worst, 0.15)

    def test_gyro_bias_isolated(self):
        v = self.validity('gyro')
        off = [t for t, ok in v if not ok and BIAS_START <= t <= BIAS_START + BIAS_LEN]
        self.assertTrue(off, 'gyro never excluded during its bias fault')
        for s in ('gps', 'encoder'):
            wrong = [t for t, ok in self.validity(s) if not ok and BIAS_START <= t <= BIAS_START + BIAS_LEN]
            self.assertFalse(wrong, '%s excluded during the gyro fault' % s)
        back = [t for t, ok in v if ok and t > BIAS_START + BIAS_LEN]
        self.assertTrue(back, 'gyro never re-included')
        self.assertFalse([m for m in self.sup if m.mode == 'lost'])


class SlowFaultsReplay(Replay):
    CASE = 'slow_faults'

    def test_gps_ramp_goes_into_the_gnss_error_state(self):
        e = self.errors(RAMP_START, RAMP_START + RAMP_LEN + 2.0)
        self.assertGreater(len(e), 300)
        worst = max(abs(x[0]) for x in e)
        # The GNSS error estimate (east, north) at the ramp's end: the diagnostics published
        # in its last 2.5 s (every 1 s of wall time: 2 s of the bag played at 2x).
        self.assertTrue(self.gnss_error, 'no GNSS error estimate on /diagnostics')
        near_end = [v for t, v in self.gnss_error
                    if RAMP_START + RAMP_LEN - 2.5 <= t - self.t0 <= RAMP_START + RAMP_LEN]
        self.assertTrue(near_end, 'no diagnostics at the end of the ramp')
        east = float(near_end[-1].split()[0])
        print('gps ramp: worst lateral %.3f m, GNSS error estimate east %.3f m of %.2f m' % (
            worst, east, RAMP_RATE * RAMP_LEN))
        self.assertLess(worst, 0.10)
        self.assertGreater(east, 0.5 * RAMP_RATE * RAMP_LEN)

    def test_encoder_scale_isolated(self):
        v = self.validity('encoder')
        off = [t for t, ok in v if not ok and SCALE_START <= t <= SCALE_START + SCALE_LEN]
        self.assertTrue(off, 'encoder never excluded during its scale fault')
        for s in ('gps', 'gyro', 'steering'):
            wrong = [t for t, ok in self.validity(s)
                     if not ok and off[0] <= t <= SCALE_START + SCALE_LEN]
            self.assertFalse(wrong, '%s excluded during the encoder fault' % s)
        e = self.errors(SCALE_START, SCALE_START + SCALE_LEN)
        lateral = max(abs(x[0]) for x in e)
        along = max(abs(x[1]) for x in self.errors(SCALE_START, off[0]))
        # Until the exclusion the wrong scale would drift the estimate by 5 % of the distance
        # driven; the encoder scale state takes at least half of that out.
        driven = self.distance(SCALE_START, off[0])
        print('encoder scale: excluded after %.1f s (%.0f m), worst lateral %.3f m, worst along '
              '%.3f m (unestimated: %.2f m)' % (off[0] - SCALE_START, driven, lateral, along,
                                                (SCALE - 1.0) * driven))
        self.assertLess(lateral, 0.10)
        self.assertLess(along, 0.5 * (SCALE - 1.0) * driven)
        self.assertFalse([m for m in self.sup if m.mode == 'lost'])


CASES = {'step_bias': ('localisation_replay', LocalisationReplay),
         'slow_faults': ('localisation_slow_faults_replay', SlowFaultsReplay)}

if __name__ == '__main__':
    rospy.init_node('check_localisation_replay')
    name, cls = CASES[rospy.get_param('~case', 'step_bias')]
    rostest.rosrun('orchard_localisation', name, cls, sys.argv)
