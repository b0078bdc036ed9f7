"""End to end: a calibration drive from the simulator's bag writer through calibrate_odometry.

The scenario (winter: bare trees, RTK fixed all the way) has an encoder scale fault of 1.05
and a gyro bias fault of 0.01 rad/s over the whole 120 s run; the simulator's steering
transducer has no offset. Expected (orchard_sim sensors.hpp / tractor.hpp defaults):
- encoder_scale = 1.05 / (1 - slip_base) = 1.05 / 0.99 = 1.0606: on straight stretches the
  ground speed is the wheel speed times (1 - 0.01), so the encoders indicate that much more
  than the RTK-GPS track, and the calibration rightly puts it into the scale.
- gyro_bias = OdometryParams::gyro_bias 0.001 + the fault 0.01 = 0.011 rad/s, up to the
  bias random walk (1e-4 rad/s/sqrt(s)): its mean over T = 120 s has a standard deviation
  1e-4 sqrt(T / 3) = 6.3e-4 rad/s.
- steering_offset = 0 (OdometryParams::steering_offset).
"""
import math
import os
import subprocess
import tempfile

import pytest
import rosbag
import yaml
from orchard_msgs.msg import WheelTicks

HERE = os.path.dirname(os.path.realpath(__file__))
REPO = os.path.realpath(os.path.join(HERE, '..', '..', '..'))
SIMULATE = os.environ.get('SIMULATE_TO_BAG',
                          os.path.join(REPO, 'catkin_ws', 'devel', 'lib', 'orchard_sim',
                                       'simulate_to_bag'))
CALIBRATE = os.environ.get('CALIBRATE_ODOMETRY', 'calibrate_odometry')
SCALE_FAULT, BIAS_FAULT = 1.05, 0.01
SLIP_BASE, SIM_GYRO_BIAS, BIAS_WALK = 0.01, 0.001, 1e-4
DURATION = 120.0

SCENARIO = {
    'map': 'maps/default_orchard.yaml',
    'duration': DURATION,
    'seed': 5,
    'season': 'winter',
    'actors': [],
    'faults': [
        {'sensor': 'encoder', 'type': 'scale', 'start': 0, 'duration': 1e9,
         'magnitude': SCALE_FAULT},
        {'sensor': 'gyro', 'type': 'bias', 'start': 0, 'duration': 1e9, 'magnitude': BIAS_FAULT},
    ],
}


@pytest.fixture(scope='module')
def calibration():
    assert os.access(SIMULATE, os.X_OK), (
        'simulate_to_bag not found at %s: build orchard_sim (scripts/build) or set '
        'SIMULATE_TO_BAG' % SIMULATE)
    with tempfile.TemporaryDirectory() as tmp:
        scen = os.path.join(tmp, 'calibration_drive.yaml')
        with open(scen, 'w') as f:
            yaml.safe_dump(SCENARIO, f)
        bag = os.path.join(tmp, 'calibration_drive.bag')
        sim = subprocess.run([SIMULATE, '--scenario', scen, '--out', bag, '--repo-root', REPO,
                              '--quiet'], capture_output=True, text=True, timeout=300)
        assert sim.returncode == 0, sim.stderr
        out = os.path.join(tmp, 'odometry_calibrated.yaml')
        run = subprocess.run([CALIBRATE, '--bag', bag, '--out', out, '--lever-arm', '0.3,0'],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stderr
        with open(out) as f:
            result = yaml.safe_load(f)
        yield result, run, tmp


def test_recovers_the_encoder_scale_fault(calibration):
    result, run, _ = calibration
    expected = SCALE_FAULT / (1.0 - SLIP_BASE)
    # Tolerance: the GPS error (0.02 m, correlated over 20 s) enters once per straight lane
    # of ~90 m: 3e-4; slip that grows with the small steering corrections in the lanes
    # (0.08 / rad * |delta| < 0.02 rad): < 1.6e-3 -> 0.003.
    assert result['encoder_scale'] == pytest.approx(expected, abs=0.003)
    # ... and tells the fault (1.05) from a fault-free encoder (1 / 0.99 = 1.0101).
    assert abs(result['encoder_scale'] - 1.0 / (1.0 - SLIP_BASE)) > 0.04
    assert 0.0 < result['calibration']['encoder_scale']['std_error'] < 0.002


def test_recovers_the_gyro_bias(calibration):
    result, _, _ = calibration
    # Tolerance: the random walk's mean over the run (6.3e-4, 1 sigma) and the estimator's
    # GPS heading noise (~6e-4 on two lanes) -> 9e-4 combined, 3 sigma = 0.0027 -> 0.003,
    # which excludes the fault-free value 0.001.
    expected = SIM_GYRO_BIAS + BIAS_FAULT
    assert result['gyro_bias'] == pytest.approx(expected, abs=0.003)
    se = result['calibration']['gyro_bias']['std_error']
    assert 0.0 < se < 0.002


def test_steering_offset_is_zero(calibration):
    result, _, _ = calibration
    # The offset error follows the bias error times L / v = 1.9 / 1.5: 1.27 * 9e-4 = 1.1e-3
    # (1 sigma), 3 sigma -> 0.0035; the lateral slip at |delta| < 0.15 rad adds < 0.5e-3.
    assert result['steering_offset'] == pytest.approx(0.0, abs=0.004)


def test_report_and_file(calibration):
    result, run, _ = calibration
    for name in ('encoder_scale', 'steering_offset', 'gyro_bias'):
        assert name in run.stdout and '+-' in run.stdout
    # The geometry is the nominal one, the file is a full parameter set for the nodelet.
    assert result['wheel_radius'] == 0.42 and result['counts_per_rev'] == 2048
    assert result['heading_source'] == 'gyro'
    assert result['calibration']['rtk_fixes'] >= 1190  # 10 Hz, all RTK fixed in winter


def test_a_bag_without_the_needed_topics_is_refused(calibration):
    _, _, tmp = calibration
    bag = os.path.join(tmp, 'ticks_only.bag')
    import rospy
    with rosbag.Bag(bag, 'w') as b:
        for i in range(10):
            m = WheelTicks()
            m.header.stamp = rospy.Time.from_sec(1.0 + 0.02 * i)
            m.left = m.right = 10 * i
            b.write('/wheel/ticks', m, m.header.stamp)
    out = os.path.join(tmp, 'never.yaml')
    run = subprocess.run([CALIBRATE, '--bag', bag, '--out', out], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 1
    assert '/gps/fix' in run.stderr and '/imu/data' in run.stderr and 'missing' in run.stderr
    assert not os.path.exists(out)
    bad = subprocess.run([CALIBRATE, '--bag', bag, '--out', out, '--lever-arm', '0.3'],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and '--lever-arm' in bad.stderr
