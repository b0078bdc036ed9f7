#!/usr/bin/python3
"""rostest: the stereo nodelet turns the real Aloe pair into a cloud in stereo_link, passes a
vendor cloud through re-framed and range-filtered, and reports bad input on /diagnostics."""
import os
import struct
import sys
import threading
import unittest

import cv2
import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import CameraInfo, Image, PointCloud2, PointField

HERE = os.path.dirname(os.path.realpath(__file__))
DATA = os.path.join(HERE, '..', '..', '..', '..', 'shared', 'data', 'stereo')


def image_msg(img, stamp):
    m = Image()
    m.header.stamp = stamp
    m.header.frame_id = 'stereo_left_optical'
    m.height, m.width = img.shape
    m.encoding = 'mono8'
    m.step = m.width
    m.data = img.tobytes()
    return m


def info_msg(w, h, f, cx, cy, tx, stamp):
    m = CameraInfo()
    m.header.stamp = stamp
    m.width, m.height = w, h
    m.K = [f, 0, cx, 0, f, cy, 0, 0, 1]
    m.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    m.P = [f, 0, cx, tx, 0, f, cy, 0, 0, 0, 1, 0]
    return m


def xyz(cloud):
    """N x 3 float32 array of the x, y, z fields (checked to be FLOAT32)."""
    off = {}
    for f in cloud.fields:
        off[f.name] = f
    for n in 'xyz':
        assert off[n].datatype == PointField.FLOAT32, n
    raw = np.frombuffer(bytes(cloud.data), dtype=np.uint8).reshape(-1, cloud.point_step)
    cols = [raw[:, off[n].offset:off[n].offset + 4].copy().view('<f4')[:, 0] for n in 'xyz']
    return np.stack(cols, axis=1)


class Collector:
    def __init__(self, topic, cls):
        self.msgs = []
        self.cond = threading.Condition()
        self.sub = rospy.Subscriber(topic, cls, self.cb, queue_size=20)

    def cb(self, m):
        with self.cond:
            self.msgs.append(m)
            self.cond.notify_all()

    def wait(self, pred, timeout):
        end = rospy.get_time() + timeout
        with self.cond:
            while not rospy.is_shutdown():
                for m in self.msgs:
                    if pred(m):
                        return m
                left = end - rospy.get_time()
                if left <= 0:
                    return None
                self.cond.wait(min(left, 0.2))
        return None


def wait_connected(pubs, timeout=20.0):
    end = rospy.get_time() + timeout
    while rospy.get_time() < end and not all(p.get_num_connections() > 0 for p in pubs):
        rospy.sleep(0.1)


def diag_status(array, prefix):
    for s in array.status:
        if s.name.startswith(prefix):
            return s
    return None


class StereoNodelet(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.diag = Collector('/diagnostics', DiagnosticArray)

    def test_sgbm_cloud_of_aloe(self):
        f = rospy.get_param('~focal_px')
        b = rospy.get_param('~baseline_m')
        step = rospy.get_param('~pixel_step')
        left = cv2.imread(os.path.join(DATA, 'aloeL.jpg'), cv2.IMREAD_GRAYSCALE)
        right = cv2.imread(os.path.join(DATA, 'aloeR.jpg'), cv2.IMREAD_GRAYSCALE)
        gt = cv2.imread(os.path.join(DATA, 'aloeGT.png'), cv2.IMREAD_UNCHANGED)
        self.assertIsNotNone(left, DATA)
        self.assertIsNotNone(right, DATA)
        self.assertIsNotNone(gt, DATA)
        h, w = left.shape
        cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
        clouds = Collector('/stereo/points', PointCloud2)
        pubs = [rospy.Publisher(t, c, queue_size=2) for t, c in (
            ('/stereo/left/image_rect', Image), ('/stereo/right/image_rect', Image),
            ('/stereo/left/camera_info', CameraInfo), ('/stereo/right/camera_info', CameraInfo))]
        wait_connected(pubs)
        stamps = []
        cloud = None
        for _ in range(6):
            stamp = rospy.Time.now()
            stamps.append(stamp)
            pubs[0].publish(image_msg(left, stamp))
            pubs[1].publish(image_msg(right, stamp))
            pubs[2].publish(info_msg(w, h, f, cx, cy, 0.0, stamp))
            pubs[3].publish(info_msg(w, h, f, cx, cy, -f * b, stamp))
            cloud = clouds.wait(lambda m: True, 1.5)
            if cloud is not None:
                break
        self.assertIsNotNone(cloud, 'no cloud on /stereo/points')
        self.assertEqual(cloud.header.frame_id, 'stereo_link')
        self.assertIn(cloud.header.stamp, stamps)
        p = xyz(cloud)
        grid = len(range(0, h, step)) * len(range(0, w, step))
        # Plausible size: SGBM covers ~70 % of Aloe (gtest: 72.6 % of GT-known pixels); the
        # left 224 columns (min + num disparities) can never match, so at most 82.5 % of the
        # sampled grid, and at least half of it.
        rospy.loginfo('cloud: %d points of a %d-pixel grid', len(p), grid)
        self.assertGreater(len(p), 0.5 * grid)
        self.assertLess(len(p), (w - 224) / w * grid + 1)
        self.assertTrue(np.all(np.isfinite(p)))
        # Depth x = f B / d, and d lies in the searched range 32..223 px.
        self.assertTrue(np.all(p[:, 0] >= f * b / 224.0 - 1e-3), p[:, 0].min())
        self.assertTrue(np.all(p[:, 0] <= f * b / 32.0 + 1e-3), p[:, 0].max())
        # Back to the pixel and its disparity through the stereo_link convention
        # (x forward = optical z, y left = -optical x, z up = -optical y): u = cx - f y / x,
        # v = cy - f z / x, d = f B / x. The pixels must be the sampled grid, and d must agree
        # with the Middlebury ground truth (scale 1 at full size, value 0 = unknown) within
        # 2 px for at least 90 % of the points where it is known (gtest: 97 % on this pair).
        u = cx - f * p[:, 1] / p[:, 0]
        v = cy - f * p[:, 2] / p[:, 0]
        d = f * b / p[:, 0]
        ui, vi = np.rint(u).astype(int), np.rint(v).astype(int)
        self.assertLess(np.max(np.abs(u - ui)), 0.05)
        self.assertLess(np.max(np.abs(v - vi)), 0.05)
        self.assertTrue(np.all(ui % step == 0) and np.all(vi % step == 0))
        g = gt[vi, ui].astype(float)
        known = g > 0
        self.assertGreater(known.mean(), 0.9)
        good = np.abs(d[known] - g[known]) <= 2.0
        rospy.loginfo('cloud vs ground truth: %.1f %% within 2 px', 100 * good.mean())
        self.assertGreater(good.mean(), 0.90)
        # Median depth of the scene from the ground truth (same pixels): within 2 %.
        self.assertAlmostEqual(np.median(p[known, 0]), np.median(f * b / g[known]),
                               delta=0.02 * np.median(f * b / g[known]))
        # Diagnostics report the clouds.
        st = self.diag.wait(lambda m: any(s.name.startswith('stereo:') and
                                          s.level == DiagnosticStatus.OK for s in m.status), 10)
        self.assertIsNotNone(st, 'no OK status of /stereo on /diagnostics')
        s = diag_status(st, 'stereo:')
        values = {kv.key: kv.value for kv in s.values}
        rospy.loginfo('diagnostics of /stereo: %s', values)
        self.assertGreater(int(values['points per cloud']), 0)
        self.assertGreater(float(values['time per frame [ms]']), 0.0)
        # A right camera_info without baseline (P[3] = 0) fails the frame, named on /diagnostics.
        stamp = rospy.Time.now()
        pubs[0].publish(image_msg(left, stamp))
        pubs[1].publish(image_msg(right, stamp))
        pubs[2].publish(info_msg(w, h, f, cx, cy, 0.0, stamp))
        pubs[3].publish(info_msg(w, h, f, cx, cy, 0.0, stamp))
        st = self.diag.wait(lambda m: any(
            s.name.startswith('stereo:') and s.level == DiagnosticStatus.ERROR and
            'baseline = 0' in s.message for s in m.status), 10)
        self.assertIsNotNone(st, 'no ERROR naming the zero baseline on /diagnostics')

    def make_cloud(self, points, frame, z_type=PointField.FLOAT32):
        c = PointCloud2()
        c.header.stamp = rospy.Time(1234, 5678)
        c.header.frame_id = frame
        zsize = 4 if z_type == PointField.FLOAT32 else 8
        c.fields = [PointField('x', 0, PointField.FLOAT32, 1),
                    PointField('y', 4, PointField.FLOAT32, 1),
                    PointField('z', 8, z_type, 1),
                    PointField('intensity', 8 + zsize, PointField.FLOAT32, 1)]
        c.point_step = 12 + zsize
        c.height, c.width = 1, len(points)
        c.row_step = c.point_step * c.width
        fmt = '<ffff' if z_type == PointField.FLOAT32 else '<ffdf'
        c.data = b''.join(struct.pack(fmt, *pt) for pt in points)
        c.is_dense = False
        return c

    def test_passthrough_reframes_and_filters(self):
        out = Collector('/pt/stereo/points', PointCloud2)
        pub = rospy.Publisher('/pt/stereo/vendor_points', PointCloud2, queue_size=2)
        wait_connected([pub])
        nan = float('nan')
        # x, y, z, intensity in a vendor frame; the nodelet limit is 5 m (range from the origin).
        pts = [(1.0, 0.0, 0.0, 10.0),   # kept
               (0.0, 0.0, 4.5, 11.0),   # kept
               (3.0, 4.0, 0.1, 12.0),   # 5.001 m: dropped
               (nan, 0.0, 0.0, 13.0),   # invalid: dropped
               (0.0, 0.0, 20.0, 14.0),  # far: dropped
               (2.0, -2.0, 2.0, 15.0)]  # 3.46 m: kept
        cloud = None
        for _ in range(10):
            pub.publish(self.make_cloud(pts, 'vendor_camera'))
            cloud = out.wait(lambda m: True, 1.0)
            if cloud is not None:
                break
        self.assertIsNotNone(cloud, 'no cloud on /pt/stereo/points')
        self.assertEqual(cloud.header.frame_id, 'stereo_link')
        self.assertEqual(cloud.header.stamp, rospy.Time(1234, 5678))
        self.assertEqual(cloud.width * cloud.height, 3)
        got = [struct.unpack_from('<ffff', bytes(cloud.data), i * cloud.point_step)
               for i in range(cloud.width)]
        self.assertEqual(got, [pts[0], pts[1], pts[5]])
        # A cloud whose z is FLOAT64 is refused, and the error names the field.
        pub.publish(self.make_cloud(pts, 'vendor_camera', PointField.FLOAT64))
        st = self.diag.wait(lambda m: any(
            s.name.startswith('pt/stereo:') and s.level == DiagnosticStatus.ERROR and
            "'z'" in s.message and 'FLOAT64' in s.message for s in m.status), 10)
        self.assertIsNotNone(st, 'no ERROR naming field z on /diagnostics')

    def test_passthrough_from_an_optical_frame(self):
        # ~input_optical: the vendor cloud is x right, y down, z forward; stereo_link is
        # x forward = z, y left = -x, z up = -y.
        out = Collector('/pto/stereo/points', PointCloud2)
        pub = rospy.Publisher('/pto/stereo/vendor_points', PointCloud2, queue_size=2)
        wait_connected([pub])
        cloud = None
        for _ in range(10):
            pub.publish(self.make_cloud([(1.0, 2.0, 3.0, 7.0), (0.0, 0.0, 9.0, 8.0)],
                                        'vendor_optical'))
            cloud = out.wait(lambda m: True, 1.0)
            if cloud is not None:
                break
        self.assertIsNotNone(cloud, 'no cloud on /pto/stereo/points')
        self.assertEqual(cloud.header.frame_id, 'stereo_link')
        self.assertEqual(cloud.width * cloud.height, 1)  # 9 m is beyond the 5 m limit
        self.assertEqual(struct.unpack_from('<ffff', bytes(cloud.data), 0), (3.0, -1.0, -2.0, 7.0))

    def test_bad_parameter_is_reported(self):
        st = self.diag.wait(lambda m: any(
            s.name.startswith('bad/stereo:') and s.level == DiagnosticStatus.ERROR and
            'num_disparities' in s.message and '40' in s.message for s in m.status), 15)
        self.assertIsNotNone(st, 'no ERROR naming num_disparities = 40 on /diagnostics')


if __name__ == '__main__':
    rospy.init_node('check_stereo_nodelet')
    rostest.rosrun('orchard_drivers', 'stereo_nodelet', StereoNodelet, sys.argv)
