#!/usr/bin/python3
"""rostest: start real rviz under Xvfb with a shipped config, screenshot it, check the map shows.

Not blank means: the picture has structure (grey-level spread) and the orchard is drawn
(a visible share of green pixels from the tree-block zones and canopies; rviz's empty
scene is a uniform dark grey).
"""
import os
import shutil
import subprocess
import sys
import time
import unittest

import rospy
import rostest
from PIL import Image, ImageStat


def start_xvfb():
    r, w = os.pipe()
    proc = subprocess.Popen(['Xvfb', '-displayfd', str(w), '-screen', '0', '1280x800x24',
                             '-nolisten', 'tcp'], pass_fds=(w,), stderr=subprocess.DEVNULL)
    os.close(w)
    with os.fdopen(r) as f:
        display = f.readline().strip()
    if not display:
        proc.kill()
        raise RuntimeError('Xvfb did not report a display')
    return proc, ':' + display


class RvizScreenshot(unittest.TestCase):
    def test_map_is_drawn(self):
        config = rospy.get_param('~config')
        shot = rospy.get_param('~screenshot')
        self.assertTrue(os.path.isfile(config), config)
        xvfb, display = start_xvfb()
        env = dict(os.environ, DISPLAY=display)
        rviz = subprocess.Popen(['rviz', '-d', config], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        try:
            deadline = time.time() + 60.0
            while time.time() < deadline:
                tree = subprocess.run(['xwininfo', '-root', '-tree'], env=env,
                                      capture_output=True, text=True).stdout
                if 'RViz' in tree or 'rviz' in tree:
                    break
                self.assertIsNone(rviz.poll(), 'rviz exited with %s' % rviz.poll())
                time.sleep(0.2)
            else:
                self.fail('no rviz window within 60 s')
            # markers arrive latched; give software GL a few frames (~settle: longer for a
            # scene that has to develop, e.g. a closed-loop run)
            time.sleep(rospy.get_param('~settle', 8.0))
            os.makedirs(os.path.dirname(shot), exist_ok=True)
            subprocess.run(['import', '-window', 'root', shot], env=env, check=True)
        finally:
            rviz.terminate()
            try:
                rviz.wait(10)
            except subprocess.TimeoutExpired:
                rviz.kill()
            xvfb.terminate()
        img = Image.open(shot).convert('RGB')
        stat = ImageStat.Stat(img.convert('L'))
        self.assertGreater(stat.stddev[0], 15.0, 'screenshot is flat (stddev %.1f)' % stat.stddev[0])
        small = img.resize((320, 200))
        pixels = list(small.getdata())
        green = sum(1 for r, g, b in pixels if g > r + 25 and g > b + 25)
        share = green / float(len(pixels))
        rospy.loginfo('rviz screenshot %s: stddev %.1f, green share %.3f', shot, stat.stddev[0],
                      share)
        self.assertGreater(share, 0.03, 'the orchard is not drawn (green share %.3f)' % share)


if __name__ == '__main__':
    rospy.init_node('check_rviz_screenshot')
    rostest.rosrun('orchard_map', 'rviz_screenshot', RvizScreenshot, sys.argv)
