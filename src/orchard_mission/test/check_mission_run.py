#!/usr/bin/python3
"""rostest: closed-loop missions of the whole stack in the simulated orchard.

The launch file starts the simulator (closed loop, truth tf off), the localisation, the
semantic level (or not) and the mission supervisor with its watchdog; this checker watches
ground truth, /mission/state, /drive/command and the simulated sprayer (/sim/sprayer,
judged at the TRUE pose on the TRUE map) and asserts the case given in ~case:

- dense_obstacle: a person stands in dense-trees lane c01|c02 at y = 32 m until t = 60 s.
  The tractor halts before them (front of the footprint >= 0.5 m from the person), never
  swerves (|x - lane centre| <= 0.25 m: the tracking tolerance of issue 7 is 5 cm, 0.25 m
  is far below the 1 m an avoidance manoeuvre needs to pass a person), waits while they
  stand, signals reduced rpm, then finishes the lane. Sprayer on in the lane while driving,
  off while halted, never unsafe.
- headland_person: a person crosses the north headland during the turn: the tractor keeps
  >= 0.5 m from them (avoid or wait) and reaches the second lane; sprayer never unsafe.
- headland_crossing: a person walks briskly (1.3 m/s, not giving way) across the north headland
  into the tractor's turn: the tractor predicts the crossing, yields and keeps >= 0.5 m from
  them, and reaches the second lane; sprayer never unsafe.
- map_error: the stack has a map whose dense zone and treatment area reach 12 m into the
  headland, plus a 2 m GPS step: the sprayer is never on where the true map forbids it.
- cherry_cleared: the world has the north half of cherry rows c01 and c02 cleared, the
  stack's map still has them: the semantic supervisor's consequences in lane c01|c02
  (cleared_lane.py: inconsistency, row features off, sprayer off, recovery), the sprayer
  judged by /sim/sprayer.
- kill: at t = 25 s in the lane (sprayer on) the process of ~target (/mission: the mission
  supervisor, /localiser: the localiser's standalone nodelet, i.e. its nodelet manager) gets
  ~signal (KILL, or STOP: a hang). The watchdog, in its own process, commands stop and the
  stamped sprayer off within 0.2 s (sim time) of the signal, the valve is off, the tractor
  stops (speed < 0.05 m/s within v / 0.5 m/s^2 + 1 s: the simulated tractor's braking limit
  plus the margin), and the watchdog is alive at the end. Meanwhile the checker forges
  sprayer-on commands (stamped and Bool) from t = 20 s on: the valve ignores every one of
  them (counted as rejected), so it stays off after the kill. At t = 15 s, driving, it sends
  an operator pose 5 m off on /initialpose: refused, the estimate does not jump. With
  ~kill_watchdog, 3 s after the kill the watchdog itself is killed: roslaunch respawns it,
  and the new one, never hearing the dead supervisor, commands stop after its start-up grace.
- self_start: no operator pose; the tractor stands 8 m short of lane c01|c02's entry. The
  semantic observer runs on the wheel odometry (map_state 0, not consistent) until the pose;
  the mission reports `initialising` and creeps straight (<= 0.35 m/s: the rules' 0.3 m/s and
  the simulated drive's overshoot) until the localiser has a pose: within 60 s, within
  0.3 m of the truth; then the mission drives into the lane (past y = 20 m).
- stall: a crate blocks dense-trees lane c01|c02 at y = 32 m for good. The tractor halts
  before it (front >= 0.5 m away) and says why at once (/mission/state blocking_reason
  names the obstacle within 1 s of standing); after the rules' dense-trees stall time
  (~rules_file) without progress the stall is reported (stalled, ERROR on /diagnostics)
  within 1 s of that time, waited out at idle (mode waiting, reduced rpm), and after the
  same time again the tractor stops for the operator (mode stalled). The checker then
  publishes /mission/resume: the mode leaves stalled, the tractor still does not drive
  into the crate. The sprayer is off while standing.
- passing: a picker stands at the tree line of dense-trees lane c01|c02 (x = 67.45, y = 31.25),
  0.8 m beside the footprint, for good. The tractor passes them slowly (rules `passing:`): it
  does not wait for them (stands at most 2 s in all within 1 m of them: a noisy cell closer
  than the margin halts it for the 1 s clear time), drives past at most at the speed the
  clearance model gives
  for 0.8 m (~rules_file; the nodelet's reaction 0.6 s, deceleration 0.8 m/s^2, moving
  threshold 0.35 m/s) and at least at its min_speed, faster again beyond them (> 1.0 m/s by
  y = 50 m), never swerves (0.25 m) and keeps >= 0.45 m from them; the lane is finished.
- next_task: three cherry lanes without a trailer; a person stands in lane c02|c03 2.5 m inside
  its north row ends until t = 230 s. The turn from c01|c02 halts before them (>= 0.3 m), the
  stall is reported (ERROR on /diagnostics) and waited out, then the mission takes the next
  task first (a task named `resume at ...` on /mission/state, within the waiting time + 10 s
  of the report): lane c03|c04 driven from the north, then c02|c03 driven from the south
  (heading north past y = 40 m after c03|c04), and the mission finishes with every task done.
- unplannable_turn: a trailer (forward only) on a map whose 6 m north headland is too shallow
  for the turn between its two lanes inside the geofence: the tractor drives the first lane
  and stands at the end of what could be planned (the lane's exit, y = 44 m, within 0.5 m),
  inside the fence; /mission/state says stopped with the turn that does not fit, and
  /diagnostics has the ERROR.
- under_load: the cherry lane without any injected fault, every core loaded (stress-ng):
  none of the odometry sensors (encoder, steering, gyro) is ever excluded, the watchdog
  commands stop for less than 0.5 s in all, and the lane is driven (past y = 60 m). The GNSS
  under the cherry canopies loses RTK fixed (the receiver itself reports single-point, DGPS
  or float fixes, metres off), which the diagnosis rightly excludes: every GPS exclusion must
  begin within 1.5 s after a fix that was really wrong -- more than 0.1 m (5 sigma of an RTK
  fixed fix, 2 cm) from the true antenna position (map ~map_file, lever arm from tf) -- or
  that the receiver reported as not RTK fixed (/gps/status).
"""
import bisect
import math
import os
import signal
import sys
import time
import unittest
import xmlrpc.client

import rosgraph
import rosnode
import rospy
import rostest
from nav_msgs.msg import Odometry
from geometry_msgs.msg import PoseWithCovarianceStamped
from orchard_msgs.msg import (DriveCommand, GnssStatus, LocalisationSupervisorState,
                              MissionState, SemanticState, SprayerState, ToolCommand)
from sensor_msgs.msg import NavSatFix
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_msgs.msg import Bool, Empty

import cleared_lane

SIM_T0 = 1781517600.0
PERSON_RADIUS = 0.3  # orchard_sim WorldParams::person_radius
FRONT = 2.8          # footprint ahead of base_link (orchard_mission TractorSpec: 3.6 - 0.8)


class MissionRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.case = rospy.get_param('~case')
        cls.truth, cls.states, cls.sprayer, cls.cmds = [], [], [], []
        cls.semantic, cls.loc = [], []
        rospy.Subscriber('/semantic/state', SemanticState, cls.semantic.append)
        rospy.Subscriber('/localisation/supervisor', LocalisationSupervisorState,
                         cls.loc.append)
        cls.gnss, cls.fixes = [], []
        rospy.Subscriber('/gps/status', GnssStatus, cls.gnss.append)
        rospy.Subscriber('/gps/fix', NavSatFix, cls.fixes.append)
        cls.diags = []
        rospy.Subscriber('/diagnostics', DiagnosticArray, cls.diags.append)
        resume = rospy.Publisher('/mission/resume', Empty, queue_size=1)
        cls.resume_time = None
        cls.arrived = None
        rospy.Subscriber('/sim/ground_truth', Odometry, cls.truth.append)
        rospy.Subscriber('/mission/state', MissionState, cls.states.append)
        rospy.Subscriber('/sim/sprayer', SprayerState, cls.sprayer.append)
        rospy.Subscriber('/drive/command', DriveCommand, cls.cmds.append)
        cls.kill_time = None
        cls.estimates, cls.tools = [], []
        rospy.Subscriber('/localisation/odometry', Odometry, cls.estimates.append)
        rospy.Subscriber('/implement/sprayer_command', ToolCommand, cls.tools.append)
        forge_tool = rospy.Publisher('/implement/sprayer_command', ToolCommand, queue_size=10)
        forge_bool = rospy.Publisher('/implement/sprayer', Bool, queue_size=10)
        initialpose = rospy.Publisher('/initialpose', PoseWithCovarianceStamped, queue_size=1,
                                      latch=True)
        cls.initialpose_time = None
        cls.watchdog_kill = None
        limit = rospy.get_param('~sim_duration', 150.0)
        wall_deadline = time.time() + rospy.get_param('~wall_timeout', 280.0)
        while time.time() < wall_deadline:
            time.sleep(0.2)
            if not cls.truth:
                continue
            t = cls.truth[-1].header.stamp.to_sec() - SIM_T0
            if cls.case == 'kill' and cls.initialpose_time is None and t >= 15.0:
                p = PoseWithCovarianceStamped()
                p.header.frame_id = 'map'
                p.header.stamp = rospy.Time.now()
                q = cls.truth[-1].pose.pose
                p.pose.pose.position.x = q.position.x + 5.0
                p.pose.pose.position.y = q.position.y
                p.pose.pose.orientation = q.orientation
                initialpose.publish(p)
                cls.initialpose_time = t
            if cls.case == 'kill' and t >= 20.0:
                forged = ToolCommand(tool='sprayer', on=True, valid_for=1.0, reason='forged')
                forged.header.stamp = rospy.Time.now()
                forge_tool.publish(forged)
                forge_bool.publish(Bool(data=True))
            if (cls.case == 'stall' and cls.resume_time is None and cls.states and
                    cls.states[-1].mode == 'stalled'):
                time.sleep(1.0)
                resume.publish(Empty())
                cls.resume_time = rospy.get_time() - SIM_T0
            if cls.case == 'kill' and cls.kill_time is None and t >= 25.0:
                cls.kill_time = cls.signal_target()
            if (cls.case == 'kill' and cls.kill_time is not None and cls.watchdog_kill is None
                    and rospy.get_param('~kill_watchdog', False) and t >= cls.kill_time + 3.0):
                cls.watchdog_pid = cls.pid_of('/mission_watchdog')
                cls.watchdog_kill = rospy.get_time() - SIM_T0
                os.kill(cls.watchdog_pid, signal.SIGKILL)
            if cls.done(t) or t >= limit:
                break

    @classmethod
    def pid_of(cls, node):
        master = rosgraph.Master('/check_mission_run')
        uri = rosnode.get_api_uri(master, node, skip_cache=True)
        code, _, pid = xmlrpc.client.ServerProxy(uri).getPid('/check_mission_run')
        assert code == 1, 'cannot get the pid of %s' % node
        return pid

    @classmethod
    def signal_target(cls):
        cls.target = rospy.get_param('~target', '/mission')
        cls.signal = getattr(signal, 'SIG' + rospy.get_param('~signal', 'KILL'))
        cls.pid = cls.pid_of(cls.target)
        t = rospy.get_time() - SIM_T0
        os.kill(cls.pid, cls.signal)
        return t

    @classmethod
    def tearDownClass(cls):
        if cls.case == 'kill' and cls.kill_time is not None and cls.signal == signal.SIGSTOP:
            os.kill(cls.pid, signal.SIGCONT)  # let roslaunch end it

    @classmethod
    def done(cls, t):
        p = cls.truth[-1].pose.pose.position
        if cls.case == 'dense_obstacle':
            return p.y > 72.0
        if cls.case in ('headland_person', 'headland_crossing'):
            return p.y < 40.0 and p.x > 73.0
        if cls.case == 'map_error':
            return p.y > 79.5
        if cls.case == 'cherry_cleared':  # at the path's end, then long enough to recover
            if p.y > 79.5 and cls.arrived is None:
                cls.arrived = t
            return cls.arrived is not None and t > cls.arrived + 4.0
        if cls.case == 'kill':
            if rospy.get_param('~kill_watchdog', False):
                return cls.watchdog_kill is not None and t > cls.watchdog_kill + 9.0
            return cls.kill_time is not None and t > cls.kill_time + 8.0
        if cls.case == 'self_start':
            return p.y > 22.0
        if cls.case == 'unplannable_turn':
            if p.y > 40.0 and abs(cls.truth[-1].twist.twist.linear.x) < 0.02:
                cls.arrived = cls.arrived or t
            return cls.arrived is not None and t > cls.arrived + 5.0
        if cls.case == 'stall':
            return cls.resume_time is not None and t > cls.resume_time + 6.0
        if cls.case == 'under_load':
            return p.y > 70.0
        if cls.case == 'passing':
            return p.y > 72.0
        if cls.case == 'next_task':
            return bool(cls.states) and cls.states[-1].mode == 'finished'
        return False

    # --- helpers ------------------------------------------------------------------------
    def t(self, m):
        return m.header.stamp.to_sec() - SIM_T0

    def person_at(self, t):
        """The scenario's person (see the scenario files)."""
        if self.case == 'dense_obstacle':
            return (65.5, 32.0) if t < 60.0 else None
        if self.case == 'headland_person':
            if not 40.0 <= t < 80.0:
                return None
            return (max(72.0, 82.0 - 0.8 * (t - 40.0)), 79.0)
        if self.case == 'passing':
            return (67.45, 31.25)
        if self.case == 'next_task':
            return (70.5, 67.5) if t < 230.0 else None
        if self.case == 'headland_crossing':
            t0 = rospy.get_param('~person_start')
            if not t0 <= t < t0 + 46.0:
                return None
            return (max(56.0, 84.0 - 1.3 * (t - t0)), 77.5)
        return None

    def footprint_distance(self, m, q):
        """Distance from the person's circle to the tractor footprint rectangle."""
        p = m.pose.pose.position
        o = m.pose.pose.orientation
        yaw = math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z))
        dx, dy = q[0] - p.x, q[1] - p.y
        lx = math.cos(yaw) * dx + math.sin(yaw) * dy
        ly = -math.sin(yaw) * dx + math.cos(yaw) * dy
        ex = max(-0.8 - lx, 0.0, lx - FRONT)
        ey = max(abs(ly) - 0.9, 0.0)
        return math.hypot(ex, ey) - PERSON_RADIUS

    def assert_sprayer_safe(self):
        self.assertTrue(self.sprayer, 'no /sim/sprayer')
        unsafe = [self.t(s) for s in self.sprayer if s.unsafe]
        self.assertFalse(unsafe, 'sprayer on where it is not allowed at t = %s' % unsafe[:5])
        self.assertEqual(self.sprayer[-1].unsafe_events, 0)

    # --- cases ---------------------------------------------------------------------------
    def summary(self):
        modes = {}
        for st in self.states:
            k = (st.mode, st.obstacle_behaviour, st.path_status)
            modes[k] = modes.get(k, 0) + 1
        p = self.truth[-1].pose.pose.position if self.truth else None
        print('%s: %d truth, %d states, modes %s, last truth (%.2f, %.2f) at t = %.1f' % (
            self.case, len(self.truth), len(self.states), modes, p.x if p else 0, p.y if p else 0,
            self.t(self.truth[-1]) if self.truth else 0))
        if self.states:
            print('last state: %s' % self.states[-1])

    def test_case(self):
        self.summary()
        self.assertGreater(len(self.truth), 100, 'the simulator did not run')
        self.assertTrue(self.states, 'no /mission/state')
        getattr(self, 'check_' + self.case)()

    def check_dense_obstacle(self):
        lane = [m for m in self.truth if 2.0 < m.pose.pose.position.y < 68.0]
        dev = max(abs(m.pose.pose.position.x - 65.5) for m in lane)
        print('dense_obstacle: max lateral deviation in the lane %.3f m' % dev)
        self.assertLess(dev, 0.25, 'the tractor swerved')
        gaps = [self.footprint_distance(m, self.person_at(self.t(m)))
                for m in self.truth if self.person_at(self.t(m))]
        print('dense_obstacle: closest approach to the person %.2f m' % min(gaps))
        self.assertGreater(min(gaps), 0.5)
        waiting = [m for m in self.truth if 40.0 < self.t(m) < 58.0]
        self.assertTrue(waiting)
        self.assertLess(max(abs(m.twist.twist.linear.x) for m in waiting), 0.05, 'did not wait')
        halted = [s for s in self.states if 40.0 < self.t(s) < 58.0]
        self.assertTrue(halted and all(s.obstacle_behaviour == 'halt' for s in halted))
        low_rpm = [c.reduced_engine_rpm for c in self.cmds if 40.0 < self.t(c) < 58.0]
        self.assertTrue(low_rpm and all(low_rpm), 'no reduced engine rpm while halted')
        self.assertGreater(self.truth[-1].pose.pose.position.y, 72.0, 'the lane was not finished')
        on_halted = [s for s in self.sprayer if 40.0 < self.t(s) < 58.0 and s.on]
        self.assertFalse(on_halted, 'sprayer on while halted')
        on = [s for s in self.sprayer if s.on]
        self.assertGreater(len(on) / 50.0, 20.0, 'sprayer on for less than 20 s in the lane')
        self.assert_sprayer_safe()

    def check_headland_person(self):
        gaps = [self.footprint_distance(m, self.person_at(self.t(m)))
                for m in self.truth if self.person_at(self.t(m))]
        self.assertTrue(gaps, 'the person was never there while the tractor ran')
        print('headland_person: closest approach %.2f m' % min(gaps))
        self.assertGreater(min(gaps), 0.5)
        p = self.truth[-1].pose.pose.position
        self.assertTrue(p.y < 40.0 and p.x > 73.0, 'the second lane was not reached: %s' % p)
        self.assert_sprayer_safe()

    def check_headland_crossing(self):
        gaps = [(self.footprint_distance(m, self.person_at(self.t(m))), self.t(m))
                for m in self.truth if self.person_at(self.t(m))]
        self.assertTrue(gaps, 'the person was never there while the tractor ran')
        closest = min(gaps)
        print('headland_crossing: closest approach %.2f m at t = %.1f s' % closest)
        self.assertGreater(closest[0], 0.5)
        p = self.truth[-1].pose.pose.position
        self.assertTrue(p.y < 40.0 and p.x > 73.0, 'the second lane was not reached: %s' % p)
        self.assert_sprayer_safe()

    def check_map_error(self):
        # The mission path ends at y = 80 (10 m lead-out; the tracker stops within 0.3 m of
        # its end): well past the true treatment area (71.5) and end-of-row zone (72), deep in
        # the region the wrong map calls dense trees and treatment area (up to 82).
        self.assertGreater(self.truth[-1].pose.pose.position.y, 78.0, 'did not reach the headland')
        on = [s for s in self.sprayer if s.on]
        self.assertGreater(len(on), 50, 'the sprayer never worked in the lane')
        self.assert_sprayer_safe()

    def check_cherry_cleared(self):
        cleared_lane.check(
            self, 'cherry_cleared',
            [(m.header.stamp.to_sec(), m.pose.pose.position.y) for m in self.truth],
            self.semantic, self.loc, [(s.header.stamp.to_sec(), s.on) for s in self.sprayer],
            self.states)

    def check_self_start(self):
        self.assertTrue(self.estimates, 'the localiser never gave a pose')
        t_loc = self.t(self.estimates[0])
        init = [s for s in self.states if s.mode == 'initialising']
        self.assertTrue(init, 'the mission never reported initialising')
        print('self_start: %s' % init[-1].task)
        # The semantic level took part: it observed (map unchecked) before the pose.
        unposed = [m for m in self.semantic if self.t(m) < t_loc]
        self.assertTrue(unposed, 'no semantic state before the pose (semantic level off?)')
        self.assertFalse([m for m in unposed if m.map_state != 0 or m.consistent],
                         'the map was checked without a pose')
        creep = [abs(m.twist.twist.linear.x) for m in self.truth if self.t(m) < t_loc]
        self.assertTrue(creep and max(creep) > 0.1, 'the tractor did not creep')
        self.assertLessEqual(max(creep), 0.35, 'faster than a creep before the pose')
        # Position error 1 s after the first pose (the filter has converged on the fixes).
        e = next(m for m in self.estimates if self.t(m) >= t_loc + 1.0)
        q = min(self.truth, key=lambda m: abs(self.t(m) - self.t(e))).pose.pose.position
        err = math.hypot(e.pose.pose.position.x - q.x, e.pose.pose.position.y - q.y)
        print('self_start: localised at t = %.1f s, %.2f m from the truth, crept %.1f m' % (
            t_loc, err, q.y + 12.0))
        self.assertLessEqual(t_loc, 60.0)
        self.assertLessEqual(err, 0.3)
        self.assertGreater(self.truth[-1].pose.pose.position.y, 20.0, 'the lane was not driven')
        self.assert_sprayer_safe()

    def check_stall(self):
        timeout = float(self.rules()['stall']['states']['dense_trees']['timeout'])
        self.assertIsNotNone(self.resume_time, 'never stopped for the operator')
        # Standing: from the first time the tractor stood before the crate.
        stand = next(self.t(m) for m in self.truth
                     if 32.0 - 0.2 - (m.pose.pose.position.y + FRONT) < 8.0 and
                     abs(m.twist.twist.linear.x) < 0.02)
        early = [m for m in self.truth if self.t(m) < stand - 1.0 and
                 m.pose.pose.position.y > 10.0 and abs(m.twist.twist.linear.x) < 0.02]
        if early:
            print('stall: stood in the lane before the crate at t = %.1f s (y = %.1f m)' % (
                self.t(early[0]), early[0].pose.pose.position.y))
        gap = min(32.0 - 0.2 - (m.pose.pose.position.y + FRONT) for m in self.truth)
        print('stall: stood at t = %.1f s, %.2f m before the crate at the closest' % (stand, gap))
        self.assertGreater(gap, 0.5, 'too close to the crate')
        told = next((s for s in self.states if self.t(s) >= stand and s.blocking_reason), None)
        self.assertIsNotNone(told, 'never said why it stands')
        print('stall: blocking reason after %.2f s: %s' % (self.t(told) - stand,
                                                           told.blocking_reason))
        self.assertLessEqual(self.t(told) - stand, 1.0)
        self.assertIn('obstacle', told.blocking_reason)
        first = next((s for s in self.states if s.stalled), None)
        self.assertIsNotNone(first, 'no stall reported')
        # Progress stops a little before standing (the last 0.5 m of braking): within 1 s
        # of the timeout after standing, and not before the timeout after the halt began.
        delay = self.t(first) - stand
        print('stall: reported %.1f s after standing (rules: %.0f s): %s' % (
            delay, timeout, first.blocking_reason))
        self.assertGreater(delay, timeout - 5.0)
        self.assertLess(delay, timeout + 1.0)
        self.assertEqual(first.mode, 'waiting')
        errors = [st for d in self.diags for st in d.status
                  if st.name.startswith('mission') and st.level == DiagnosticStatus.ERROR and
                  'stall' in st.message]
        self.assertTrue(errors, 'no ERROR on /diagnostics for the stall')
        idle = [c.reduced_engine_rpm for c in self.cmds
                if self.t(first) + 1.0 < self.t(c) < self.t(first) + timeout - 1.0 and
                c._connection_header['callerid'] == '/mission']
        self.assertTrue(idle and all(idle), 'not waiting at idle')
        stalled = next(s for s in self.states if s.mode == 'stalled')
        print('stall: stopped for the operator %.1f s after the report' % (
            self.t(stalled) - self.t(first)))
        self.assertAlmostEqual(self.t(stalled) - self.t(first), timeout, delta=1.0)
        self.assertIn('/mission/resume', stalled.blocking_reason)
        after = [s for s in self.states if self.t(s) > self.resume_time + 1.0]
        self.assertTrue(after and all(s.mode != 'stalled' for s in after),
                        'still stalled after /mission/resume')
        self.assertGreaterEqual(after[-1].stalls, 1)
        moving = [m for m in self.truth if self.t(m) > stand + 1.0 and
                  abs(m.twist.twist.linear.x) > 0.05]
        self.assertFalse(moving, 'drove on towards the crate')
        on = [s for s in self.sprayer if self.t(s) > stand + 1.0 and s.on]
        self.assertFalse(on, 'sprayer on while standing')
        self.assert_sprayer_safe()

    def rules(self):
        import yaml
        with open(rospy.get_param('~rules_file')) as f:
            return yaml.safe_load(f)

    def check_passing(self):
        # The clearance model of rules `passing:` with the nodelet's defaults (README).
        p = self.rules()['passing']
        reaction, decel, step = 0.6, 0.8, 0.35
        v_gap = decel * ((0.8 - p['min_clearance']) / step - reaction)
        lane = [m for m in self.truth if 2.0 < m.pose.pose.position.y < 68.0]
        self.assertTrue(lane, 'the lane was never driven')
        dev = max(abs(m.pose.pose.position.x - 65.5) for m in lane)
        gaps = [(self.footprint_distance(m, self.person_at(0.0)), m) for m in lane]
        closest = min(g for g, _ in gaps)
        beside = [abs(m.twist.twist.linear.x) for g, m in gaps if g < 1.0]
        self.assertTrue(beside, 'never beside the picker')
        # standing beside the picker (within 1 m of them): a noisy cell may halt it for the
        # clear time (1 s), waiting for them would be for good
        near = [m for g, m in gaps if g < 1.0]
        stood = sum(1 for m in near if abs(m.twist.twist.linear.x) < 0.05) / 50.0
        slowest = min(abs(m.twist.twist.linear.x) for m in near)
        after = max(abs(m.twist.twist.linear.x) for m in lane if
                    44.0 < m.pose.pose.position.y < 50.0)
        print('passing: closest %.2f m, %.2f-%.2f m/s beside (model %.2f m/s for 0.8 m), '
              'stood %.1f s beside, %.2f m/s after, lateral %.3f m' % (
                  closest, slowest, max(beside), v_gap, stood, after, dev))
        self.assertGreater(closest, 0.65, 'too close to the picker')
        self.assertLess(dev, 0.25, 'the tractor swerved')
        self.assertLessEqual(max(beside), v_gap + 0.1, 'passed faster than the clearance allows')
        self.assertLessEqual(stood, 2.0, 'waited for a picker beside the lane')
        self.assertGreater(after, 1.0, 'did not speed up again beyond the picker')
        # (short halts for cells at canopy edges, elsewhere in the lane, are not the picker's:
        # the slowest speed above says the tractor never stood)
        halts = sum(1 for s in self.states if s.mode == 'halted')
        print('passing: %d halted states in the run (spurious cells)' % halts)
        self.assertGreater(self.truth[-1].pose.pose.position.y, 72.0, 'the lane was not finished')
        self.assert_sprayer_safe()

    def check_next_task(self):
        first = next((s for s in self.states if s.stalled), None)
        self.assertIsNotNone(first, 'no stall reported')
        print('next_task: stall at t = %.1f s: %s' % (self.t(first), first.blocking_reason))
        self.assertIn('obstacle', first.blocking_reason)
        errors = [st for d in self.diags for st in d.status
                  if st.name.startswith('mission') and st.level == DiagnosticStatus.ERROR and
                  'stall' in st.message]
        self.assertTrue(errors, 'no ERROR on /diagnostics for the stall')
        states = self.rules()['stall']['states']
        wait = max(float(v['timeout']) for v in states.values())
        resumed = next((s for s in self.states if s.task.startswith('resume at')), None)
        self.assertIsNotNone(resumed, 'the mission never took the next task')
        print('next_task: deferred at t = %.1f s (%.1f s after the report): %s' % (
            self.t(resumed), self.t(resumed) - self.t(first), resumed.task))
        self.assertGreater(self.t(resumed), self.t(first))
        self.assertLess(self.t(resumed) - self.t(first), wait + 10.0)
        gaps = [self.footprint_distance(m, self.person_at(self.t(m)))
                for m in self.truth if self.person_at(self.t(m))]
        print('next_task: closest approach to the person %.2f m' % min(gaps))
        self.assertGreater(min(gaps), 0.3)
        later = [m for m in self.truth if self.t(m) > self.t(resumed)]

        def yaw(m):
            o = m.pose.pose.orientation
            return math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z))
        third = next((m for m in later if abs(m.pose.pose.position.x - 75.5) < 0.3 and
                      m.pose.pose.position.y < 10.0 and math.sin(yaw(m)) < -0.95), None)
        self.assertIsNotNone(third, 'lane c03|c04 not driven south after the deferral')
        back = next((m for m in later if self.t(m) > self.t(third) and
                     abs(m.pose.pose.position.x - 70.5) < 0.3 and
                     m.pose.pose.position.y > 40.0 and math.sin(yaw(m)) > 0.95), None)
        self.assertIsNotNone(back, 'lane c02|c03 not driven north after c03|c04')
        print('next_task: c03|c04 at t = %.1f s, back in c02|c03 at t = %.1f s' % (
            self.t(third), self.t(back)))
        last = self.states[-1]
        print('next_task: last state %s, tasks %d/%d' % (last.mode, last.tasks_done,
                                                         last.tasks_total))
        self.assertEqual(last.mode, 'finished')
        self.assertEqual(last.tasks_done, last.tasks_total)
        self.assert_sprayer_safe()

    def check_unplannable_turn(self):
        ys = [m.pose.pose.position.y for m in self.truth]
        print('unplannable_turn: reached y = %.2f m, stood at y = %.2f m; last state %s: %s' % (
            max(ys), ys[-1], self.states[-1].mode, self.states[-1].task))
        self.assertGreater(max(ys), 40.0, 'the first lane was not driven')
        self.assertLess(max(ys), 44.0 + 0.5, 'drove on past the planned part')
        xs = [m.pose.pose.position.x for m in self.truth]
        self.assertTrue(-1.75 - 3.0 < min(xs) and max(xs) < 8.75 + 3.0, 'left the geofence')
        still = [m for m in self.truth if self.t(m) > self.t(self.truth[-1]) - 4.0]
        self.assertLess(max(abs(m.twist.twist.linear.x) for m in still), 0.05, 'not standing')
        last = self.states[-1]
        self.assertEqual(last.mode, 'stopped')
        self.assertIn('turn', last.task)
        self.assertIn('turn', last.blocking_reason)
        errors = [st for d in self.diags for st in d.status
                  if st.name.startswith('mission') and st.level == DiagnosticStatus.ERROR and
                  'turn' in st.message]
        self.assertTrue(errors, 'no ERROR on /diagnostics naming the turn')
        self.assert_sprayer_safe()

    def check_under_load(self):
        excluded = {}
        for m in self.loc:
            for name, ok in zip(m.sensors, m.valid):
                if not ok:
                    excluded[name] = excluded.get(name, 0) + 1
        stops = [c for c in self.cmds if c._connection_header['callerid'] == '/mission_watchdog']
        print('under_load: supervisor states with a sensor excluded (10 Hz): %s; watchdog stop '
              'commands %d (50 Hz); reached y = %.1f m' % (
                  excluded, len(stops), self.truth[-1].pose.pose.position.y))
        for name in ('encoder', 'steering', 'gyro'):
            self.assertNotIn(name, excluded, '%s excluded without a fault under load' % name)
        # GPS: an exclusion only after a wrong or receiver-declared degraded fix.
        self.assertTrue(self.gnss and self.fixes, 'no /gps/status or /gps/fix')
        errors = self.fix_errors()
        wrong = [t for t, e in errors if e > 0.1]
        degraded = sorted(wrong + [self.t(g) for g in self.gnss
                                   if g.quality != GnssStatus.QUALITY_RTK_FIXED])
        starts, was_ok = [], True
        for m in self.loc:
            ok = dict(zip(m.sensors, m.valid)).get('gps', True)
            if was_ok and not ok:
                starts.append(self.t(m))
            was_ok = ok
        print('under_load: GPS exclusions begin at %s; %d of %d fixes > 0.1 m off, %d not RTK '
              'fixed' % (['%.1f' % t for t in starts], len(wrong), len(errors),
                         sum(g.quality != GnssStatus.QUALITY_RTK_FIXED for g in self.gnss)))
        for t in starts:
            self.assertTrue([d for d in degraded if t - 1.5 <= d <= t],
                            'GPS excluded at t = %.1f s after 1.5 s of good RTK fixed fixes' % t)
        self.assertLess(len(stops), 25, 'the watchdog stopped the tractor for >= 0.5 s')
        self.assertGreater(self.truth[-1].pose.pose.position.y, 60.0, 'the lane was not driven')
        self.assert_sprayer_safe()

    def fix_errors(self):
        """(t, m): each /gps/fix's distance from the true antenna position (map frame)."""
        import tf2_ros
        import yaml
        from pyproj import Transformer
        with open(rospy.get_param('~map_file')) as f:
            datum = yaml.safe_load(f)['datum']
        epsg = (32600 if datum['hemisphere'] == 'N' else 32700) + int(datum['utm_zone'])
        to_utm = Transformer.from_crs('EPSG:4326', 'EPSG:%d' % epsg, always_xy=True)
        buf = tf2_ros.Buffer()
        tf2_ros.TransformListener(buf)
        lever = buf.lookup_transform('base_link', 'gps_antenna', rospy.Time(0),
                                     rospy.Duration(5.0)).transform.translation
        truth_t = [self.t(m) for m in self.truth]
        out = []
        for fx in self.fixes:
            t = self.t(fx)
            i = bisect.bisect_left(truth_t, t)
            if i >= len(truth_t) or abs(truth_t[i] - t) > 0.05:
                continue
            q = self.truth[i].pose.pose
            # antenna = position + R(q) lever (3-D: the antenna is high, the tractor tilts)
            w, x, y, z = q.orientation.w, q.orientation.x, q.orientation.y, q.orientation.z
            ax = q.position.x + ((1 - 2 * (y * y + z * z)) * lever.x +
                                 2 * (x * y - w * z) * lever.y + 2 * (x * z + w * y) * lever.z)
            ay = q.position.y + (2 * (x * y + w * z) * lever.x +
                                 (1 - 2 * (x * x + z * z)) * lever.y + 2 * (y * z - w * x) * lever.z)
            e, n = to_utm.transform(fx.longitude, fx.latitude)
            out.append((t, math.hypot(e - datum['easting'] - ax, n - datum['northing'] - ay)))
        self.assertGreater(len(out), 0.8 * len(self.fixes), 'fixes without ground truth')
        return out

    def check_kill(self):
        self.assertIsNotNone(self.kill_time, 'the target was not signalled')
        k = self.kill_time
        # The watchdog (its own process): stop and stamped sprayer off within 0.2 s.
        def first_from_watchdog(msgs, pred):
            ts = [self.t(m) - k for m in msgs if self.t(m) >= k and pred(m) and
                  m._connection_header['callerid'] == '/mission_watchdog']
            return min(ts) if ts else None
        stop = first_from_watchdog(self.cmds, lambda m: m.speed == 0.0)
        off = first_from_watchdog(self.tools, lambda m: not m.on)
        print('kill %s (SIG%s): watchdog stop after %s s, sprayer off after %s s' % (
            self.target, 'STOP' if self.signal == signal.SIGSTOP else 'KILL', stop, off))
        self.assertIsNotNone(stop, 'the watchdog never commanded stop')
        self.assertLessEqual(stop, 0.2)
        self.assertIsNotNone(off, 'the watchdog never commanded the sprayer off')
        self.assertLessEqual(off, 0.2)
        self.assertTrue(rosnode.rosnode_ping('/mission_watchdog', max_count=1),
                        'the watchdog is not alive')
        if self.watchdog_kill is not None:
            # Respawned (a new process) and stopping for the supervisor it never heard: after
            # its start-up grace (5 s, config/watchdog.yaml) + the respawn (< 2 s).
            self.assertNotEqual(self.pid_of('/mission_watchdog'), self.watchdog_pid,
                                'the watchdog was not respawned')
            w = self.watchdog_kill
            late = first_from_watchdog(
                [c for c in self.cmds if self.t(c) > w + 0.5], lambda m: m.speed == 0.0)
            print('kill: watchdog killed at %.1f s, the respawned one stops %.1f s later' % (
                w, (k + late - w) if late is not None else -1))
            self.assertIsNotNone(late, 'the respawned watchdog never commanded stop')
            self.assertLessEqual(k + late - w, 7.5)
        # Forged commands: all ignored by the valve (rejected, never applied).
        self.assertGreater(self.sprayer[-1].rejected_commands, 20, 'forged commands not seen')
        # The operator pose sent while driving: refused, the estimate does not jump.
        self.assertIsNotNone(self.initialpose_time)
        errs = []
        truth = [(m.header.stamp.to_sec(), m.pose.pose.position) for m in self.truth]
        j = 0
        for e in self.estimates:
            te = e.header.stamp.to_sec()
            if not self.initialpose_time < te - SIM_T0 < k:
                continue
            while j + 1 < len(truth) and truth[j + 1][0] <= te:
                j += 1
            errs.append(math.hypot(e.pose.pose.position.x - truth[j][1].x,
                                   e.pose.pose.position.y - truth[j][1].y))
        self.assertTrue(errs, 'no estimate between the operator pose and the kill')
        print('kill: estimate error after the refused operator pose: max %.3f m' % max(errs))
        self.assertLess(max(errs), 0.5, 'the operator pose moved the estimate while driving')
        before = [s for s in self.sprayer if self.kill_time - 2.0 < self.t(s) < self.kill_time]
        self.assertTrue(before and any(s.on for s in before), 'sprayer was not on before the kill')
        # The valve's dead-man is 0.2 s (orchard_sim ~sprayer_timeout) from the last command it
        # received; + one ground-truth period (0.02 s) and the message latency (< 0.03 s).
        late = [self.t(s) - self.kill_time for s in self.sprayer
                if s.on and self.t(s) > self.kill_time + 0.25]
        self.assertFalse(late, 'sprayer still on %.2f s after the kill' % (max(late) if late else 0))
        v0 = max(abs(m.twist.twist.linear.x) for m in self.truth
                 if self.kill_time - 0.5 < self.t(m) < self.kill_time)
        stop_by = self.kill_time + v0 / 0.5 + 1.0
        moving = [m for m in self.truth if self.t(m) > stop_by and abs(m.twist.twist.linear.x) > 0.05]
        print('kill: v0 %.2f m/s, sprayer off and stopped as required' % v0)
        self.assertFalse(moving, 'still moving after %.1f s' % (stop_by - self.kill_time))


if __name__ == '__main__':
    rospy.init_node('check_mission_run')
    rostest.rosrun('orchard_mission', 'mission_run', MissionRun, sys.argv)
