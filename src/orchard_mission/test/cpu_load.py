#!/usr/bin/python3
"""Loads every core (stress-ng --cpu N) while it runs: the test bed of the 'decisions do not
depend on the machine's load' rostest. ~workers (0: one per core), ~timeout s."""
import shutil
import subprocess
import sys
import time

import rospy

rospy.init_node('cpu_load')
if not shutil.which('stress-ng'):
    rospy.logfatal('cpu_load: stress-ng is not installed (scripts/debian-packages.txt)')
    sys.exit(1)
workers = int(rospy.get_param('~workers', 0))
timeout = float(rospy.get_param('~timeout', 300.0))
proc = subprocess.Popen(['stress-ng', '--cpu', str(workers), '--timeout', '%ds' % timeout,
                         '--quiet'])
rospy.loginfo('cpu_load: stress-ng --cpu %d (pid %d)', workers, proc.pid)
rospy.on_shutdown(proc.terminate)
while not rospy.is_shutdown() and proc.poll() is None:
    time.sleep(0.5)
proc.terminate()
