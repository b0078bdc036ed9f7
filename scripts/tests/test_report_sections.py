"""The semantic and mission sections of the demo report (scripts/lib/report_semantic.py,
report_mission.py, called by report.py) compute the right metrics from a bag.

A tiny synthetic bag (20 s at 10 Hz, the tractor driving straight along x at 1 m/s) carries a
known confusion of the semantic estimate against the truth, a known sprayer valve history
and a known sequence of mission modes; report.py runs on it as scripts/demo runs it, and
metrics.json must hold exactly those numbers. A bag with none of the sections' topics must
leave them out (no key, no figure).
"""
import json
import math
import os
import subprocess
import sys

import pytest

rosbag = pytest.importorskip('rosbag')  # ROS Python (Debian); scripts/test sources devel
import rospy  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Odometry, Path  # noqa: E402
from orchard_msgs.msg import DriveCommand, MissionState, SemanticState, SprayerState  # noqa

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
REPORT = os.path.join(ROOT, 'scripts', 'lib', 'report.py')
MAP = os.path.join(ROOT, 'maps', 'default_orchard.yaml')
T0, DT, FRAMES, SPEED = 100.0, 0.1, 200, 1.0  # s, s, frames, m/s


def stamp(k, offset=0.0):
    return rospy.Time.from_sec(T0 + k * DT + offset)


def truth_state(k):
    return 3 if k < 100 else 2  # dense_trees for 10 s, then headland


def estimated_state(k):
    # 10 dense_trees frames taken for end_of_row, 4 headland frames for dense_trees.
    if 90 <= k < 100:
        return 5
    if 100 <= k < 104:
        return 3
    return truth_state(k)


def valve(k):
    """(on, allowed_here): on for k in [20, 80) inside the block, and for k in [85, 88) where
    spraying is not allowed (one unsafe event)."""
    return (20 <= k < 80 or 85 <= k < 88), k < 80


def mission_mode(k):
    if k == FRAMES - 1:
        return 'finished', 'none'
    if 50 <= k < 60:
        return 'halted', 'direct'  # 1.0 s halted
    if 60 <= k < 70 or 150 <= k < 160:
        return 'avoiding', 'avoidance'  # two avoidance episodes
    return 'running', 'direct'


def path(points, k):
    p = Path()
    p.header.frame_id = 'map'
    p.header.stamp = stamp(k)
    for x, y in points:
        ps = PoseStamped()
        ps.header.frame_id = 'map'
        ps.pose.position.x, ps.pose.position.y = x, y
        ps.pose.orientation.w = 1.0
        p.poses.append(ps)
    return p


def write_bag(path_, full=True):
    with rosbag.Bag(path_, 'w') as bag:
        events = 0
        for k in range(FRAMES):
            t = stamp(k)
            gt = Odometry()
            gt.header.stamp, gt.header.frame_id, gt.child_frame_id = t, 'map', 'base_link'
            gt.pose.pose.position.x = SPEED * k * DT
            gt.pose.pose.orientation.w = 1.0
            gt.twist.twist.linear.x = SPEED
            bag.write('/sim/ground_truth', gt, t)
            lab = SemanticState()
            lab.header.stamp, lab.state = t, truth_state(k)
            bag.write('/sim/semantic_label', lab, t)
            if not full:
                continue
            # The estimate lags the truth by half a frame: its truth is the label before it.
            te = stamp(k, DT / 2)
            est = SemanticState()
            est.header.stamp, est.state = te, estimated_state(k)
            est.probabilities = [0.1] * 5
            est.probabilities[est.state - 1] = 0.6
            est.possible_states = [1, 2, 3, 4, 5]
            est.map_state = truth_state(k)
            est.consistent = est.state == est.map_state
            est.input_consistent = k != 120
            est.row_features_trusted = est.consistent
            bag.write('/semantic/state', est, te)
            on, allowed = valve(k)
            unsafe = on and not allowed
            was_on, was_allowed = valve(k - 1)
            if unsafe and not (was_on and not was_allowed):
                events += 1  # an onset of `unsafe`, as the simulator counts them
            sp = SprayerState()
            sp.header.stamp = t
            sp.commanded, sp.on, sp.allowed_here, sp.unsafe = on, on, allowed, unsafe
            sp.unsafe_events = events
            bag.write('/sim/sprayer', sp, t)
            ms = MissionState()
            ms.header.stamp = t
            ms.task_index = 0 if k < 100 else 1
            ms.task = 'row r01' if k < 100 else 'turn r01->r03'
            ms.semantic_state = estimated_state(k)
            ms.mode, ms.path_status = mission_mode(k)
            ms.obstacle_behaviour = 'halt' if ms.mode == 'halted' else 'avoid'
            ms.allowed_services = ['drive', 'spray']
            ms.max_speed = 0.0 if ms.mode == 'halted' else 1.5
            bag.write('/mission/state', ms, t)
            cmd = DriveCommand()
            cmd.header.stamp = t
            cmd.speed = 0.0 if ms.mode == 'halted' else SPEED
            bag.write('/drive/command', cmd, t)
            if k == 0:
                bag.write('/mission/path', path([(0.0, 0.0), (30.0, 0.0)], k), t)
            if k % 50 == 0 or k == FRAMES - 1:
                bag.write('/mission/driven_path',
                          path([(SPEED * i * DT, 0.0) for i in range(k + 1)], k), t)


def run_report(tmp_path, full, world=MAP, stack=None):
    bag = str(tmp_path / 'synthetic.bag')
    write_bag(bag, full)
    out = tmp_path / 'report'
    r = subprocess.run(['/usr/bin/python3', REPORT, bag, str(out), '--map', world] +
                       (['--stack-map', stack] if stack else []),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    with open(out / 'metrics.json') as f:
        return json.load(f), sorted(os.listdir(out)), r.stdout


def test_semantic_and_mission_metrics_from_a_known_bag(tmp_path):
    metrics, files, stdout = run_report(tmp_path, full=True)
    s = metrics['semantic']
    assert s['frames'] == FRAMES and s['frames_with_truth'] == FRAMES
    # Counts are exact integers; only the ratios are floats (1e-12: double rounding).
    assert s['confusion']['counts'] == [[0, 0, 0, 0, 0],
                                        [0, 96, 4, 0, 0],
                                        [0, 0, 90, 0, 10],
                                        [0, 0, 0, 0, 0],
                                        [0, 0, 0, 0, 0]]
    assert s['frame_accuracy'] == pytest.approx(186 / 200, abs=1e-12)
    assert s['recall_by_class']['dense_trees'] == pytest.approx(0.9, abs=1e-12)
    assert s['recall_by_class']['headland'] == pytest.approx(0.96, abs=1e-12)
    assert s['recall_by_class']['open_field'] is None  # no such truth frame
    assert s['precision_by_class']['dense_trees'] == pytest.approx(90 / 94, abs=1e-12)
    assert s['inconsistent_share'] == pytest.approx(14 / 200, abs=1e-12)
    assert s['input_inconsistent_frames'] == 1
    assert s['map_state_accuracy'] == pytest.approx(1.0)

    mi = metrics['mission']
    assert mi['finished'] is True and mi['last_mode'] == 'finished'
    assert mi['tasks_reached'] == 2 and mi['last_task_index'] == 1
    # Distances: 0.1 m segments summed; 1e-9 m covers the float sums of a few hundred terms.
    assert mi['distance_m'] == pytest.approx(SPEED * DT * (FRAMES - 1), abs=1e-9)
    assert mi['sprayed_distance_m'] == pytest.approx(SPEED * DT * 63, abs=1e-9)
    assert mi['unsafe_sprayed_distance_m'] == pytest.approx(SPEED * DT * 3, abs=1e-9)
    assert mi['sprayable_distance_m'] == pytest.approx(SPEED * DT * 80, abs=1e-9)
    assert mi['sprayer_unsafe_events'] == 1 and mi['sprayer_unsafe_frames'] == 3
    # Stamps are nanosecond-rounded floats: 1e-6 s.
    assert mi['time_halted_s'] == pytest.approx(1.0, abs=1e-6) and mi['halts'] == 1
    assert mi['longest_halt_s'] == pytest.approx(1.0, abs=1e-6)
    assert mi['time_on_last_task_s'] == pytest.approx(DT * (FRAMES - 1 - 100), abs=1e-6)
    assert mi['avoidance_episodes'] == 2
    assert mi['planned_path_length_m'] == pytest.approx(30.0)
    assert mi['driven_path_length_m'] == pytest.approx(SPEED * DT * (FRAMES - 1), abs=1e-9)
    for png in ('semantic_timeline.png', 'semantic_confusion.png', 'mission_path.png',
                'mission_timeline.png'):
        assert png in files
    assert 'semantic: 200 frames, accuracy 0.930' in stdout
    assert 'unsafe events 1  <-- MUST BE 0' in stdout
    assert 'mission: finished' in stdout


def test_sections_are_silent_without_their_topics(tmp_path):
    metrics, files, stdout = run_report(tmp_path, full=False)
    assert 'semantic' not in metrics and 'mission' not in metrics
    assert not [f for f in files if f.startswith(('semantic_', 'mission_'))]
    assert 'semantic:' not in stdout and 'mission:' not in stdout
    assert 'trajectory.png' in files  # the rest of the report is still there


def test_the_report_draws_where_the_stack_map_differs_from_the_world(tmp_path):
    # World: rows d03 and d04 grubbed out (scenarios/map_errors); the stack believes the
    # default orchard: the trees of d03 (73) and d04 (73, one missing) are in the map only.
    world = os.path.join(ROOT, 'maps', 'map_errors', 'grubbed_rows.yaml')
    metrics, files, _ = run_report(tmp_path, full=False, world=world, stack=MAP)
    assert metrics['map_difference']['trees_in_map_only'] == 73 + 72
    assert metrics['map_difference']['trees_in_world_only'] == 0
    assert 'trajectory.png' in files
    # The same map twice: nothing to draw, no key.
    metrics, _, _ = run_report(tmp_path, full=False, world=MAP, stack=MAP)
    assert 'map_difference' not in metrics


def test_geofence_distance_is_that_of_the_watchdogs_fence():
    np = pytest.importorskip('numpy')
    sys.path.insert(0, os.path.join(ROOT, 'scripts', 'lib'))
    import report
    # The same two zones and points as the C++ gtest Geofence.InsideZonesAndWithinTheMarginIsInside
    # (margin 2 m): inside, within the margin, 1 m and 3 m beyond, and beyond a corner.
    m = {'zones': [{'polygon': [[0, 0], [10, 0], [10, 20], [0, 20]]},
                   {'polygon': [[16, 0], [30, 0], [30, 20], [16, 20]]}]}
    xy = np.array([[5, 10], [11.5, 10], [13, 10], [5, 25], [35, 26]], float)
    out = report.outside_geofence(m, xy, 2.0)
    assert np.allclose(out, [0.0, 0.0, 1.0, 3.0, math.hypot(5.0, 6.0) - 2.0])
