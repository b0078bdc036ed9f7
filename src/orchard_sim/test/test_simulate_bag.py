"""The bag scripts/simulate writes (through simulate_to_bag), read back with rosbag.

Checks the contract of INTERFACES.md: topics, types, frames, rates, REP-117 ranges, /tf and
/tf_static, scripted faults exactly in their windows, determinism by seed.
"""
import math
import os
import subprocess
import tempfile

import pytest
import rosbag
import yaml

HERE = os.path.dirname(os.path.realpath(__file__))
REPO = os.path.realpath(os.path.join(HERE, '..', '..', '..'))
TOOL = os.environ.get('SIMULATE_TO_BAG', 'simulate_to_bag')
DURATION = 12.0

SCENARIO = {
    'map': 'maps/default_orchard.yaml',
    'duration': DURATION,
    'seed': 3,
    'season': 'summer',
    'faults': [
        {'sensor': 'gps', 'type': 'step', 'start': 4.0, 'duration': 2.0, 'magnitude': [2.0, 0.0]},
        {'sensor': 'laser', 'type': 'blackout', 'start': 7.0, 'duration': 1.0},
        {'sensor': 'gps', 'type': 'dropout', 'start': 9.0, 'duration': 1.5},
    ],
}

EXPECTED_RATES = {  # Hz, the instruments' rates (sensors.hpp defaults)
    '/scan': 37.5, '/stereo/points': 10.0, '/gps/fix': 10.0, '/gps/status': 10.0,
    '/wheel/ticks': 50.0, '/steering/angle': 50.0, '/imu/data': 100.0,
    '/sim/ground_truth': 50.0, '/sim/semantic_label': 50.0, '/sim/faults': 50.0,
}
TYPES = {
    '/scan': 'sensor_msgs/LaserScan', '/stereo/points': 'sensor_msgs/PointCloud2',
    '/gps/fix': 'sensor_msgs/NavSatFix', '/gps/status': 'orchard_msgs/GnssStatus',
    '/wheel/ticks': 'orchard_msgs/WheelTicks', '/steering/angle': 'orchard_msgs/SteeringAngle',
    '/imu/data': 'sensor_msgs/Imu', '/sim/ground_truth': 'nav_msgs/Odometry',
    '/sim/semantic_label': 'orchard_msgs/SemanticState', '/sim/faults': 'orchard_msgs/ActiveFaults',
    '/tf': 'tf2_msgs/TFMessage', '/tf_static': 'tf2_msgs/TFMessage',
}


def simulate(tmp, seed):
    scen = os.path.join(tmp, 'scenario_%d.yaml' % seed)
    s = dict(SCENARIO, seed=seed)
    with open(scen, 'w') as f:
        yaml.safe_dump(s, f)
    bag = os.path.join(tmp, 'run_%d.bag' % seed)
    out = subprocess.run([TOOL, '--scenario', scen, '--out', bag, '--repo-root', REPO, '--quiet'],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return bag


@pytest.fixture(scope='module')
def run():
    with tempfile.TemporaryDirectory() as tmp:
        bag = simulate(tmp, 3)
        with rosbag.Bag(bag) as b:
            info = b.get_type_and_topic_info().topics
            msgs = {}
            for topic, msg, t in b.read_messages():
                msgs.setdefault(topic, []).append((t.to_sec(), msg))
        yield info, msgs, tmp


def test_topics_and_types(run):
    info, _, _ = run
    for topic, typ in TYPES.items():
        assert topic in info, 'missing %s' % topic
        assert info[topic].msg_type == typ


def test_rates_match_the_instruments(run):
    _, msgs, _ = run
    for topic, rate in EXPECTED_RATES.items():
        stamps = [m.header.stamp.to_sec() for _, m in msgs[topic]]
        span = stamps[-1] - stamps[0]
        measured = (len(stamps) - 1) / span
        # Dropout faults remove messages: compare over the fault-free part where needed.
        if topic.startswith('/gps'):
            measured = (len(stamps) - 1) / (span - 1.5)
        assert measured == pytest.approx(rate, rel=0.03), topic


def test_frames_and_static_mounts(run):
    _, msgs, _ = run
    assert msgs['/scan'][0][1].header.frame_id == 'laser'
    assert msgs['/stereo/points'][0][1].header.frame_id == 'stereo_link'
    assert msgs['/gps/fix'][0][1].header.frame_id == 'gps_antenna'
    odom = msgs['/sim/ground_truth'][0][1]
    assert (odom.header.frame_id, odom.child_frame_id) == ('map', 'base_link')
    static = {t.child_frame_id: t.header.frame_id
              for _, m in msgs['/tf_static'] for t in m.transforms}
    for child in ('laser', 'stereo_link', 'gps_antenna', 'imu_link'):
        assert static.get(child) == 'base_link', child
    dynamic = {(t.header.frame_id, t.child_frame_id) for _, m in msgs['/tf'] for t in m.transforms}
    assert ('map', 'odom') in dynamic and ('odom', 'base_link') in dynamic


def test_scan_follows_rep117(run):
    _, msgs, _ = run
    for _, s in msgs['/scan']:
        assert len(s.ranges) == round((s.angle_max - s.angle_min) / s.angle_increment) + 1
        assert s.angle_min == pytest.approx(-math.pi / 2, abs=1e-6)
        assert s.angle_max == pytest.approx(math.pi / 2, abs=1e-6)
        for r in s.ranges:
            assert not math.isnan(r)
            assert math.isinf(r) or s.range_min <= r <= s.range_max


def test_faults_exactly_in_their_windows(run):
    _, msgs, _ = run
    t0 = msgs['/sim/ground_truth'][0][1].header.stamp.to_sec() - 1.0 / 50.0
    for _, f in msgs['/sim/faults']:
        t = f.header.stamp.to_sec() - t0
        active = set(zip(f.sensors, f.types))
        for spec in SCENARIO['faults']:
            inside = spec['start'] <= t < spec['start'] + spec['duration']
            # stamps are on a 1/300 s grid: keep a one-step margin at the edges
            if abs(t - spec['start']) < 0.004 or abs(t - spec['start'] - spec['duration']) < 0.004:
                continue
            assert ((spec['sensor'], spec['type']) in active) == inside, (t, spec)
    # the laser blackout: no return at all
    for _, s in msgs['/scan']:
        t = s.header.stamp.to_sec() - t0
        if 7.01 < t < 7.99:
            assert all(math.isinf(r) for r in s.ranges)
    # the gps dropout: no fix at all in the window
    for _, fix in msgs['/gps/fix']:
        t = fix.header.stamp.to_sec() - t0
        assert not (9.01 < t < 10.49), t


def test_ground_truth_moves_along_the_route(run):
    _, msgs, _ = run
    truth = [m for _, m in msgs['/sim/ground_truth']]
    x0, y0 = truth[0].pose.pose.position.x, truth[0].pose.pose.position.y
    x1, y1 = truth[-1].pose.pose.position.x, truth[-1].pose.pose.position.y
    travelled = math.hypot(x1 - x0, y1 - y0)
    # It starts from rest and accelerates to the route's lane speed (1.5 m/s).
    assert 5.0 < travelled < 1.5 * DURATION + 0.5


def test_determinism_by_seed(run):
    _, msgs, tmp = run
    again = simulate(tmp, 3)
    other = simulate(tmp, 4)

    def ranges(bag):
        with rosbag.Bag(bag) as b:
            return [tuple(m.ranges) for _, m, _ in b.read_messages(topics=['/scan'])][:50]

    first = [tuple(m.ranges) for _, m in msgs['/scan']][:50]
    assert ranges(again) == first
    assert ranges(other) != first


def test_replay_runs_the_stack_on_the_bag(run):
    """launch/replay.launch plays the bag on its clock; the stack's nodes (today the map and
    FixToMap) run on it and a recording of the replay carries their outputs."""
    _, msgs, tmp = run
    bag = os.path.join(tmp, 'run_3.bag')
    out = os.path.join(tmp, 'replayed.bag')
    port = str(11900 + os.getpid() % 90)
    env = dict(os.environ, ROS_MASTER_URI='http://localhost:' + port)
    proc = subprocess.run(['roslaunch', '-p', port, os.path.join(REPO, 'launch', 'replay.launch'),
                           'bag:=' + bag, 'record:=' + out, 'rate:=4'],
                          env=env, capture_output=True, text=True, timeout=120)
    assert os.path.exists(out), proc.stdout[-2000:] + proc.stderr[-2000:]
    with rosbag.Bag(out) as b:
        topics = b.get_type_and_topic_info().topics
    assert '/gps/fix_map' in topics, sorted(topics)
    # FixToMap converted (nearly) every fix the replay played (rate 4: a few may be lost at
    # the start while the recorder subscribes).
    assert topics['/gps/fix_map'].message_count >= 0.8 * len(msgs['/gps/fix'])
    assert '/orchard_map/markers' in topics
