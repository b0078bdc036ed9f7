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


def bench_simulator_live(root, quick):
    """The same with everything that exists running, as scripts/demo runs it: the simulator
    nodelet on /clock, the map nodes and a recorder of every topic. At each factor: the wall
    time (launch start-up included) and how complete the recording is (a stack that cannot
    keep up drops messages)."""
    import rosbag
    import yaml
    print('simulator live (demo launch: nodelet + map + rosbag record --all):', flush=True)
    duration = 60.0 if quick else 120.0
    expected = {'/scan': 37.5, '/stereo/points': 10.0, '/gps/fix': 10.0, '/imu/data': 100.0}
    for factor in (600.0 / 180.0, 10.0):
        with tempfile.TemporaryDirectory() as tmp:
            with open(os.path.join(root, 'scenarios', 'fault_free.yaml')) as f:
                scen = yaml.safe_load(f)
            scen['map'] = os.path.join(root, scen['map'])
            scen['duration'] = duration
            path = os.path.join(tmp, 'scenario.yaml')
            with open(path, 'w') as f:
                yaml.safe_dump(scen, f)
            port = str(11800 + os.getpid() % 90)
            env = dict(os.environ, ROS_MASTER_URI='http://localhost:' + port)
            bag = os.path.join(tmp, 'live.bag')
            start = time.time()
            out = subprocess.run(['roslaunch', '-p', port,
                                  os.path.join(root, 'launch', 'demo.launch'),
                                  'scenario:=' + path, 'realtime_factor:=%g' % factor,
                                  'record:=' + bag, 'stack:=false'],
                                 env=env, capture_output=True, text=True, timeout=1200)
            wall = time.time() - start
            m = re.search(r'scenario finished at t = ([\d.]+)', out.stdout + out.stderr)
            if not m or not os.path.exists(bag):
                print('  the run did not finish: ' + (out.stdout + out.stderr)[-500:])
                continue
            simulated = float(m.group(1))
            with rosbag.Bag(bag) as b:
                topics = b.get_type_and_topic_info().topics
            complete = min(topics[t].message_count / (r * simulated) if t in topics else 0.0
                           for t, r in expected.items())
        row('factor %.1f: simulated / wall time' % factor, simulated / wall, 'x',
            600.0 / 180.0, 'target (10 min in 3 min)')
        row('factor %.1f: recorded / published (worst topic)' % factor, complete, '',
            1.0, 'complete')
        print('  (%.0f s simulated in %.1f s wall)' % (simulated, wall))


def bench_drivers(root, quick):
    """Issue 4: decode throughput against the instruments' needs (LMS-200 75 telegrams/s at
    1 deg, NMEA 4 sentences x 10 Hz = 40 lines/s), stereo frames/s at 640x480 (10 Hz)."""
    print('drivers (bench_drivers):', flush=True)
    tool = os.path.join(root, 'catkin_ws', 'devel', 'lib', 'orchard_drivers', 'bench_drivers')
    out = subprocess.run([tool, os.path.join(root, '..', 'shared', 'data')], capture_output=True,
                         text=True)
    if out.returncode != 0:
        print('  bench_drivers failed: ' + out.stderr.strip()[-300:])
        return
    v = {line.split()[0]: float(line.split()[1]) for line in out.stdout.splitlines()}
    row('LMS-200 telegrams decoded per s (361 values)', v['lms200_telegrams_per_s'], '1/s', 75.0,
        'need (75 Hz)')
    row('NMEA sentences parsed per s', v['nmea_lines_per_s'], '1/s', 40.0, 'need (4 x 10 Hz)')
    row('stereo SGBM frames per s at 640x480', v['stereo_frames_per_s'], '1/s', 10.0,
        'need (10 Hz)')
    print('  (%.0f points per stereo frame)' % v['stereo_points_per_frame'])


def bench_localisation(root, quick):
    """Issue 5: this localiser, the same EKF fusing everything unsupervised and the same EKF
    with only a Mahalanobis gate (robot_localization's option), on the same simulated sensor
    streams (evaluate_localisation, in-process): fault-free runs (the full suite: 6 seeds x
    10 min = 1 h) and one run per single fault of the model."""
    import json
    print('localisation (evaluate_localisation --suite %s, three variants on the same data):'
          % ('quick' if quick else 'full'), flush=True)
    tool = os.path.join(root, 'catkin_ws', 'devel', 'lib', 'orchard_evaluation',
                        'evaluate_localisation')
    with tempfile.TemporaryDirectory() as tmp:
        out_json = os.path.join(tmp, 'loc.json')
        start = time.time()
        out = subprocess.run([tool, '--suite', 'quick' if quick else 'full', '--json', out_json],
                             capture_output=True, text=True)
        wall = time.time() - start
        if out.returncode != 0:
            print('  evaluate_localisation failed: ' + out.stderr.strip()[-500:])
            return
        with open(out_json) as f:
            runs = json.load(f)['runs']
    variants = ('supervised', 'unsupervised', 'gated')
    agg = {v: {'lat2': 0.0, 'head2': 0.0, 'n': 0.0, 'fa': 0, 'hours': 0.0} for v in variants}
    for r in runs:
        for v in variants:
            x = r['variants'][v]
            w = x['outside_fault_time']
            agg[v]['lat2'] += x['lateral_rmse'] ** 2 * w
            agg[v]['head2'] += x['heading_rmse_deg'] ** 2 * w
            agg[v]['n'] += w
            agg[v]['fa'] += x['false_alarms']
            agg[v]['hours'] += w / 3600.0
    lat = {v: 100.0 * (agg[v]['lat2'] / agg[v]['n']) ** 0.5 for v in variants}
    head = {v: (agg[v]['head2'] / agg[v]['n']) ** 0.5 for v in variants}
    row('lateral RMSE in rows, outside faults (cm)', lat['supervised'], 'cm', 3.0, 'target',
        higher_is_better=False)
    row('heading RMSE outside faults (deg)', head['supervised'], 'deg', 0.5, 'target',
        higher_is_better=False)
    for v in ('unsupervised', 'gated'):
        row('lateral RMSE vs %s' % v, lat['supervised'], 'cm', lat[v], v, higher_is_better=False)
    hours = agg['supervised']['hours']
    fa = agg['supervised']['fa']
    print('  %-46s %10d in %.2f h (unsupervised %d, gated %d; target 0 in 1 h)' % (
        'false alarms, fault-free driving', fa, hours, agg['unsupervised']['fa'],
        agg['gated']['fa']))
    detected = isolated = total = 0
    for r in runs:
        sup = r['variants']['supervised']
        for f in sup['faults']:
            total += 1
            detected += bool(f['detected'])
            isolated += bool(f['isolated'])
            worst = {v: 100.0 * max(g['worst_lateral'] for g in r['variants'][v]['faults'])
                     for v in variants}
            label = '%s %s' % (f['sensor'], f['type'])
            delay = f['detection_delay'] if f['detected'] else float('nan')
            print('  %-22s detected %-3s in %6.2f s, isolated %-3s, worst lateral %5.1f cm '
                  '(unsupervised %5.1f, gated %5.1f)' % (
                      label, 'yes' if f['detected'] else 'NO', delay,
                      'yes' if f['isolated'] else 'NO', worst['supervised'],
                      worst['unsupervised'], worst['gated']), flush=True)
            if f['sensor'] == 'gps' and f['type'] == 'step':
                row('GPS 2 m step: worst lateral error (cm)', worst['supervised'], 'cm', 10.0,
                    'target', higher_is_better=False)
                row('GPS 2 m step: detection delay (s)', max(delay, 1e-3), 's', 0.5, 'target',
                    higher_is_better=False)
    if total:
        row('single faults detected', detected / total, '', 1.0, 'target (all)')
        row('single faults isolated', isolated / total, '', 1.0, 'target (all isolable)')
    print('  (%d runs in %.0f s wall; localiser %.2f ms per laser scan)' % (
        len(runs), wall, runs[0]['variants']['supervised']['ms_per_scan']))


def bench_semantic(root, quick):
    """Issue 6: the shipped semantic model on HELD-OUT simulated runs (scenarios/default.yaml
    and winter.yaml: other actors and faults than scenarios/training/, seeds that training
    does not use), against the per-frame classifier on the same quantised features and naive
    Bayes on the continuous features. Targets: frame accuracy >= 98 %, state changes detected
    within 1 s, ahead of both baselines."""
    import filecmp
    import json
    print('semantic observer (held-out runs, automaton vs per-frame baselines):', flush=True)
    ws = os.path.join(root, 'catkin_ws')
    shipped = os.path.join(root, 'src', 'orchard_semantic', 'config', 'semantic_model.yaml')
    data = os.path.join(ws, 'build', 'semantic_training')
    runs = [('default', 101), ('winter', 101)] if quick else \
        [('default', 101), ('winter', 101), ('default', 102), ('winter', 102)]
    with tempfile.TemporaryDirectory() as tmp:
        # The training CSVs (cached in catkin_ws/build/semantic_training) for the baselines, and a
        # retrained model: the shipped one must come out again (reproducibility).
        model = os.path.join(tmp, 'model.yaml')
        out = subprocess.run([os.path.join(root, 'scripts', 'train_semantic'), '--data', data,
                              '--out', model], capture_output=True, text=True)
        if out.returncode != 0:
            print('  train_semantic failed: ' + out.stderr.strip()[-500:])
            return
        train = sorted(os.path.join(data, f) for f in os.listdir(data) if f.endswith('.csv'))
        held = []
        frame_ms = []
        for name, seed in runs:
            csv = os.path.join(tmp, '%s_seed%d.csv' % (name, seed))
            tool = os.path.join(ws, 'devel', 'lib', 'orchard_evaluation', 'semantic_dataset')
            r = subprocess.run([tool, '--scenario', os.path.join(root, 'scenarios', name + '.yaml'),
                                '--seed', str(seed), '--repo-root', root, '--out', csv, '--quiet'],
                               capture_output=True, text=True)
            if r.returncode != 0:
                print('  semantic_dataset failed: ' + r.stderr.strip()[-500:])
                return
            m = re.search(r'indicators ([\d.]+) ms per frame mean, ([\d.]+) ms max', r.stdout)
            if m:
                frame_ms.append((float(m.group(1)), float(m.group(2))))
            held.append(csv)
        js = os.path.join(tmp, 'eval.json')
        cmd = [os.path.join(ws, 'devel', 'lib', 'orchard_semantic', 'evaluate_semantic'),
               '--model', shipped, '--json', js]
        for t in train:
            cmd += ['--train', t]
        for h in held:
            cmd += ['--samples', h]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            print('  evaluate_semantic failed: ' + r.stderr.strip()[-500:])
            return
        with open(js) as f:
            ev = json.load(f)
        reproduced = filecmp.cmp(model, shipped, shallow=False)
    a, fc, kd = ev['automaton'], ev['frame_classifier'], ev['kde_naive_bayes']
    row('automaton: frame accuracy', 100.0 * a['accuracy'], '%', 98.0, 'target')
    row('automaton / per-frame (quantised) accuracy', a['accuracy'], '', fc['accuracy'],
        'baseline')
    row('automaton / KDE naive Bayes accuracy', a['accuracy'], '', kd['accuracy'], 'baseline')
    # Where the misses are: end_of_row is a 5 m band around the row ends at base_link, partly
    # outside what the forward-looking laser (1.9 m ahead, 180 deg) and camera can see.
    c = a['confusion']
    outside = sum(c[i][i] for i in range(4)) / max(1, sum(sum(c[i]) for i in range(4)))
    row('automaton: frame accuracy outside end_of_row', 100.0 * outside, '%', 98.0, 'target')
    for name, s in (('automaton', a), ('per-frame (quantised)', fc), ('KDE naive Bayes', kd)):
        if s['delay_mean'] is not None:
            row('%s: mean change detection delay' % name, s['delay_mean'], 's', 1.0, 'target',
                higher_is_better=False)
        if s['delay_max'] is not None:
            row('%s: max change detection delay' % name, s['delay_max'], 's', 1.0, 'target',
                higher_is_better=False)
        row('%s: changes detected within 1 s' % name,
            s['detected_within_1s'] / max(1, s['changes']), '', 1.0, 'all')
    if frame_ms:
        mean = sum(m for m, _ in frame_ms) / len(frame_ms)
        row('indicators: time per frame (mean)', mean, 'ms', 1000.0 / 37.5, 'laser period',
            higher_is_better=False)
        row('indicators: time per frame (max)', max(x for _, x in frame_ms), 'ms',
            1000.0 / 37.5, 'laser period', higher_is_better=False)
    print('  (%d held-out frames, %d true state changes; recall automaton %s)' % (
        a['frames'], a['changes'],
        ', '.join('%s %.3f' % (k, v) for k, v in a['recall'].items() if v is not None)))
    print('  (training CSVs: %d; retrained model identical to the shipped one: %s)' % (
        len(train), 'yes' if reproduced else 'NO'))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--root', required=True)
    ap.add_argument('--quick', action='store_true', help='shorter runs')
    a = ap.parse_args()
    print('Orchard Supervisor benchmarks (%s)' % time.strftime('%Y-%m-%d %H:%M'))
    bench_simulator(a.root, a.quick)
    bench_simulator_live(a.root, a.quick)
    bench_drivers(a.root, a.quick)
    bench_localisation(a.root, a.quick)
    bench_semantic(a.root, a.quick)
    print('%d figures measured' % len(ROWS))


if __name__ == '__main__':
    sys.exit(main())
