#!/usr/bin/python3
"""Benchmarks of Orchard Supervisor (see scripts/benchmark)."""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

ROWS = []


def row(name, value, unit, reference, ref_label, higher_is_better=True):
    ratio = value / reference if higher_is_better else reference / value
    ROWS.append((name, value, unit, reference, ref_label, ratio))
    print('  %-46s %10.2f %-8s %-28s ratio %.2f' % (name, value, unit,
                                                   '%s %.2f' % (ref_label, reference), ratio),
          flush=True)


def bench_simulator(root, quick):
    """Issue 3: a 10-minute mission simulated in <= 3 min wall (>= 3.33x real time)."""
    print('simulator (scripts/simulate, default scenario, all sensors):', flush=True)
    duration = 60.0 if quick else 600.0
    with tempfile.TemporaryDirectory() as tmp:
        bag = os.path.join(tmp, 'bench.bag')
        tool = os.path.join(root, 'catkin_ws', 'devel', 'lib', 'orchard_sim', 'simulate_to_bag')
        start = time.time()
        out = subprocess.run([tool, '--scenario', os.path.join(root, 'scenarios', 'default.yaml'),
                              '--out', bag, '--repo-root', root, '--duration', str(duration)],
                             capture_output=True, text=True)
        wall = time.time() - start
        if out.returncode != 0:
            print('  simulate_to_bag failed: ' + out.stderr.strip()[-500:])
            return
        m = re.search(r'([\d.]+) s simulated', out.stdout)
        simulated = float(m.group(1)) if m else duration
        size = os.path.getsize(bag) / 1e6
    row('simulated time / wall time', simulated / wall, 'x', 600.0 / 180.0,
        'target (10 min in 3 min)')
    row('wall time per simulated minute', 60.0 * wall / simulated, 's', 60.0, 'real time',
        higher_is_better=False)
    print('  (%.0f s simulated in %.1f s, bag %.0f MB)' % (simulated, wall, size))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--root', required=True)
    ap.add_argument('--quick', action='store_true', help='shorter runs')
    a = ap.parse_args()
    print('Orchard Supervisor benchmarks (%s)' % time.strftime('%Y-%m-%d %H:%M'))
    bench_simulator(a.root, a.quick)
    print('%d figures measured' % len(ROWS))


if __name__ == '__main__':
    sys.exit(main())
