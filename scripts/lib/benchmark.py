#!/usr/bin/python3
"""Benchmarks of Orchard Supervisor (see scripts/benchmark)."""
import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROWS = []


def row(name, value, unit, reference, ref_label, higher_is_better=True):
    if higher_is_better:
        ratio = value / reference if reference else float('inf')
    elif value:
        ratio = reference / value
    else:  # a target of zero (unsafe events) met, or a zero time
        ratio = 1.0 if reference == 0 else float('inf')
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


def run_evaluate_localisation(root, args):
    """Runs evaluate_localisation with `args`; returns (runs of its JSON, wall s), or
    (None, wall) with the error printed."""
    import json
    tool = os.path.join(root, 'catkin_ws', 'devel', 'lib', 'orchard_evaluation',
                        'evaluate_localisation')
    with tempfile.TemporaryDirectory() as tmp:
        out_json = os.path.join(tmp, 'loc.json')
        start = time.time()
        out = subprocess.run([tool, *args, '--json', out_json], capture_output=True, text=True)
        wall = time.time() - start
        if out.returncode != 0:
            print('  evaluate_localisation failed: ' + out.stderr.strip()[-500:])
            return None, wall
        with open(out_json) as f:
            return json.load(f)['runs'], wall


def bench_localisation(root, quick):
    """Issue 5: this localiser, the same EKF fusing everything unsupervised and the same EKF
    with only a Mahalanobis gate (robot_localization's option), on the same simulated sensor
    streams (evaluate_localisation, in-process): fault-free runs (the full suite: 6 seeds x
    10 min = 1 h) and one run per single fault of the model."""
    print('localisation (evaluate_localisation --suite %s, three variants on the same data):'
          % ('quick' if quick else 'full'), flush=True)
    runs, wall = run_evaluate_localisation(root, ['--suite', 'quick' if quick else 'full'])
    if runs is None:
        return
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
    # Along the lane and the covariance's consistency (NEES of the position: 2 on average and
    # 1 % beyond 9.21 when the filter's covariance is honest), fault-free runs.
    ff = [r['variants']['supervised'] for r in runs if not r['variants']['supervised']['faults']]
    if ff and all(x.get('nees_mean') is not None for x in ff):
        w = [x['outside_fault_time'] for x in ff]
        along = (sum(x['along_rmse'] ** 2 * wi for x, wi in zip(ff, w)) / sum(w)) ** 0.5
        nees = sum(x['nees_mean'] * wi for x, wi in zip(ff, w)) / sum(w)
        beyond = sum(x['nees_outside_99'] * wi for x, wi in zip(ff, w)) / sum(w)
        print('  %-46s %10.1f cm (fault-free runs, no target)' % ('along-lane RMSE in rows',
                                                                  100.0 * along))
        row('position NEES, fault-free (consistent: 2)', nees, '', 2.0, 'consistent',
            higher_is_better=False)
        row('position NEES beyond the 99 % ellipse', 100.0 * beyond, '%', 1.0, 'consistent',
            higher_is_better=False)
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


# Generated orchards (scripts/lib/make_orchard.py): rows at other angles, spacings, canopies
# and gaps than the default orchard. The development seeds are the ones the localiser's
# generalisation was worked on (and its test runs); the held-out seeds are looked at only
# here: no parameter was chosen on them.
DEV_ORCHARDS = (101, 102, 103)
HELD_OUT_ORCHARDS = (201, 202, 203, 204, 205, 206)


def bench_localisation_held_out(root, quick):
    """Issue 13: the localiser on orchards it was not tuned on."""
    bench_localisation_orchards(root, quick, 'development', DEV_ORCHARDS)
    bench_localisation_orchards(root, quick, 'held-out', HELD_OUT_ORCHARDS)


FALSE_ALARM_ORCHARDS = tuple(range(301, 331))


def bench_localisation_false_alarms(root, quick):
    """Issue 13: 0 false alarms in >= 10 h of fault-free driving on held-out layouts, summer
    and winter: 30 layouts (seeds 301-330, used for no parameter) x two seasons, each run
    its route over every row (about 10 minutes)."""
    bench_localisation_orchards(root, quick, 'false-alarm run', FALSE_ALARM_ORCHARDS,
                                duration=3600.0)


def bench_localisation_random(root, quick):
    """Issue 13: a fault suite beyond the simulator's fixed faults (evaluate_localisation
    --suite random, seed 1000, used for no parameter): GPS ramps 1-5 cm/s and steps 0.2-0.5 m
    in random directions, multipath bursts leaving the canopy, freezes, gyro bias, encoder
    scale and steering offsets of random size and sign, laser blackouts, double faults, a
    third of the odometry faults in headland turns, summer or winter. Per fault kind:
    detected, isolated, the worst lateral error against the gated EKF's."""
    count = 9 if quick else 27
    print('localisation, randomised fault suite (%d runs, seed 1000):' % count, flush=True)
    runs, wall = run_evaluate_localisation(root, ['--suite', 'random', '--count', str(count)])
    if runs is None:
        return
    kinds = {}
    for r in runs:
        faults = r['variants']['supervised']['faults']
        for k, f in enumerate(faults):
            sensor = 'laser_rows' if f['sensor'] == 'laser' else f['sensor']
            single = len(faults) == 1
            iso = f['excluded'] == [sensor] if single else sensor in f['excluded']
            worst = {v: r['variants'][v]['faults'][k]['worst_lateral'] for v in r['variants']}
            kinds.setdefault(f['label'], []).append((f['detected'], iso, worst))
    gps_worst, ratios = 0.0, []
    for name in sorted(kinds):
        xs = kinds[name]
        det = sum(1 for d, _, _ in xs if d) / len(xs)
        iso = sum(1 for _, i, _ in xs if i) / len(xs)
        ours = max(w['supervised'] for _, _, w in xs)
        gated = max(w['gated'] for _, _, w in xs)
        print('  %-24s n %2d  detected %3.0f %%  isolated %3.0f %%  worst lateral %6.1f cm '
              '(gated %6.1f cm)' % (name, len(xs), 100 * det, 100 * iso, 100 * ours,
                                    100 * gated), flush=True)
        if name.startswith('gps'):
            gps_worst = max(gps_worst, ours)
        if name in ('gps_ramp', 'gps_step'):
            ratios.append((name, gated / ours if ours > 0 else float('inf')))
    allf = [x for xs in kinds.values() for x in xs]
    row('random suite: faults detected', 100.0 * sum(1 for d, _, _ in allf if d) / len(allf),
        '%', 100.0, 'target')
    row('random suite: faults isolated', 100.0 * sum(1 for _, i, _ in allf if i) / len(allf),
        '%', 100.0, 'target')
    row('random suite: worst lateral in GPS faults (cm)', 100.0 * gps_worst, 'cm', 10.0,
        'target', higher_is_better=False)
    for name, ratio in ratios:
        row('random suite: gated / ours worst lateral, %s' % name, ratio, 'x', 5.0, 'target')
    print('  (%d runs in %.0f s wall)' % (len(runs), wall))


def bench_localisation_orchards(root, quick, label, all_seeds, duration=600.0):
    """Fault-free, summer and winter (evaluate_localisation --scenario on generated layouts,
    in-process): lateral error, false alarms per hour and the covariance's consistency,
    against the same EKF unsupervised and Mahalanobis-gated on the same data."""
    seeds = all_seeds[:1] if quick else all_seeds
    duration = 120.0 if quick else duration
    print('localisation on %s orchards (seeds %s, fault-free, %.0f s each, summer and '
          'winter):' % (label, ', '.join(map(str, seeds)), duration), flush=True)
    variants = ('supervised', 'unsupervised', 'gated')
    agg = {v: {'lat2': 0.0, 'n': 0.0, 'fa': 0, 'nees': 0.0, 'beyond': 0.0} for v in variants}
    with tempfile.TemporaryDirectory() as tmp:
        scenarios = []
        for seed in seeds:
            for season in ('summer', 'winter'):
                m = os.path.join(tmp, 'orchard_%d.yaml' % seed)
                sc = os.path.join(tmp, 'orchard_%d_%s.yaml' % (seed, season))
                subprocess.run([sys.executable, os.path.join(root, 'scripts', 'lib',
                                                             'make_orchard.py'),
                                '--seed', str(seed), '--out', m, '--scenario', sc,
                                '--season', season, '--duration', str(duration)],
                               check=True, capture_output=True)
                scenarios.append(sc)
        runs, wall = run_evaluate_localisation(
            root, [a for sc in scenarios for a in ('--scenario', sc)])
    if runs is None:
        return
    for r in runs:
        for v in variants:
            x = r['variants'][v]
            w = x['outside_fault_time']
            agg[v]['lat2'] += x['lateral_rmse'] ** 2 * w
            agg[v]['n'] += w
            agg[v]['fa'] += x['false_alarms']
            if x.get('nees_mean') is not None:
                agg[v]['nees'] += x['nees_mean'] * w
                agg[v]['beyond'] += x['nees_outside_99'] * w
        x = r['variants']['supervised']
        print('  %-34s lateral %5.2f cm, heading %5.2f deg, false alarms %d, NEES %.1f' % (
            os.path.basename(r.get('name', r.get('scenario', '?'))), 100.0 * x['lateral_rmse'],
            x['heading_rmse_deg'], x['false_alarms'], x.get('nees_mean') or float('nan')),
            flush=True)
    hours = agg['supervised']['n'] / 3600.0
    lat = {v: 100.0 * (agg[v]['lat2'] / max(agg[v]['n'], 1e-9)) ** 0.5 for v in variants}
    row('%s: lateral RMSE in rows (cm)' % label, lat['supervised'], 'cm', 2.0, 'target',
        higher_is_better=False)
    for v in ('unsupervised', 'gated'):
        row('%s: lateral RMSE vs %s' % (label, v), lat['supervised'], 'cm', lat[v], v,
            higher_is_better=False)
    print('  %-46s %10d in %.2f h (unsupervised %d, gated %d; target 0)' % (
        '%s: false alarms, fault-free' % label, agg['supervised']['fa'], hours,
        agg['unsupervised']['fa'], agg['gated']['fa']))
    by_residual = {}
    for r in runs:
        for name, n in r['variants']['supervised'].get('false_alarms_by_residual', {}).items():
            by_residual[name] = by_residual.get(name, 0) + n
    if by_residual:
        print('  %-46s %s' % ('%s: false alarms by residual' % label, ', '.join(
            '%s %d' % kv for kv in sorted(by_residual.items(), key=lambda kv: -kv[1]))))
    n = max(agg['supervised']['n'], 1e-9)
    row('%s: position NEES (consistent: 2)' % label, agg['supervised']['nees'] / n, '', 2.0,
        'consistent', higher_is_better=False)
    row('%s: NEES beyond the 99 %% ellipse' % label, 100.0 * agg['supervised']['beyond'] / n,
        '%', 2.0, 'target', higher_is_better=False)
    print('  (%d runs in %.0f s wall)' % (len(runs), wall))


SEMANTIC_HELD_OUT_FAMILY = (601, 602, 603, 604, 605, 606)  # make_orchard --family; odd: summer


def family_scenario(root, tmp, seed):
    """Writes held-out family layout `seed` (1500 s; odd seeds summer, even winter) into tmp
    and returns its scenario file."""
    scen = os.path.join(tmp, 'family_%d.yaml' % seed)
    subprocess.run(['/usr/bin/python3', os.path.join(root, 'scripts', 'lib', 'make_orchard.py'),
                    '--seed', str(seed), '--family', '--duration', '1500',
                    '--season', 'summer' if seed % 2 else 'winter',
                    '--out', os.path.join(tmp, 'family_%d_map.yaml' % seed),
                    '--scenario', scen], check=True, capture_output=True)
    return scen


def bench_semantic(root, quick):
    """Issues 6 and 14: the shipped semantic model (map-free observer) on HELD-OUT simulated
    runs, against the per-frame classifier on the same quantised features and naive Bayes on
    the continuous features, in two groups: the default orchard (scenarios/default.yaml and
    winter.yaml: other actors and faults than scenarios/training/, seeds that training does
    not use) and a held-out FAMILY of generated orchards (make_orchard.py --family, seeds
    601-606, summer and winter; training uses 401-408). Targets: frame accuracy >= 98 %, state
    changes detected within 1 s, ahead of both baselines; model load <= 0.2 s, file <= 300 kB."""
    import filecmp
    import json
    print('semantic observer (held-out runs, automaton vs per-frame baselines):', flush=True)
    ws = os.path.join(root, 'catkin_ws')
    shipped = os.path.join(root, 'src', 'orchard_semantic', 'config', 'semantic_model.yaml')
    data = os.path.join(ws, 'build', 'semantic_training')
    default_runs = [('default', 101), ('winter', 101)] if quick else \
        [('default', 101), ('winter', 101), ('default', 102), ('winter', 102)]
    family = SEMANTIC_HELD_OUT_FAMILY[:2] if quick else SEMANTIC_HELD_OUT_FAMILY
    tool = os.path.join(ws, 'devel', 'lib', 'orchard_evaluation', 'semantic_dataset')
    with tempfile.TemporaryDirectory() as tmp:
        # The training CSVs (cached in catkin_ws/build/semantic_training) for the baselines, and a
        # retrained model: the shipped one must come out again (reproducibility).
        model = os.path.join(tmp, 'model.yaml')
        out = subprocess.run([os.path.join(root, 'scripts', 'train_semantic'), '--data', data,
                              '--jobs', '2', '--out', model], capture_output=True, text=True)
        if out.returncode != 0:
            print('  train_semantic failed: ' + out.stderr.strip()[-500:])
            return
        train = sorted(os.path.join(data, f) for f in os.listdir(data) if f.endswith('.csv'))
        jobs = []  # (group, scenario, seed, csv)
        for name, seed in default_runs:
            jobs.append(('default orchard', os.path.join(root, 'scenarios', name + '.yaml'), seed,
                         os.path.join(tmp, '%s_seed%d.csv' % (name, seed))))
        for seed in family:
            scen = family_scenario(root, tmp, seed)
            jobs.append(('held-out family', scen, seed,
                         os.path.join(tmp, 'family_%d.csv' % seed)))
        procs, frame_ms = [], []
        for group, scen, seed, csv in jobs:  # two at a time (a 2-core machine)
            procs.append(subprocess.Popen([tool, '--scenario', scen, '--seed', str(seed),
                                           '--repo-root', root, '--out', csv, '--quiet'],
                                          stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                          text=True))
            if len(procs) == 2 or (group, scen, seed, csv) == jobs[-1]:
                for p in procs:
                    so, se = p.communicate()
                    if p.returncode != 0:
                        print('  semantic_dataset failed: ' + se.strip()[-500:])
                        return
                    m = re.search(r'indicators ([\d.]+) ms per frame mean, ([\d.]+) ms max', so)
                    if m:
                        frame_ms.append((float(m.group(1)), float(m.group(2))))
                procs = []
        groups = {}
        for group in ('default orchard', 'held-out family'):
            held = [csv for g, _, _, csv in jobs if g == group]
            if not held:
                continue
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
                groups[group] = json.load(f)
        reproduced = filecmp.cmp(model, shipped, shallow=False)
    for group, ev in groups.items():
        a, fc, kd = ev['automaton'], ev['frame_classifier'], ev['kde_naive_bayes']
        row('%s: automaton frame accuracy' % group, 100.0 * a['accuracy'], '%', 98.0, 'target')
        row('%s: automaton / per-frame (quantised) accuracy' % group, a['accuracy'], '',
            fc['accuracy'], 'baseline')
        row('%s: automaton / KDE naive Bayes accuracy' % group, a['accuracy'], '',
            kd['accuracy'], 'baseline')
        for name, sc in (('automaton', a), ('per-frame (quantised)', fc)):
            if sc['delay_mean'] is not None:
                row('%s: %s mean change detection delay' % (group, name), sc['delay_mean'], 's',
                    1.0, 'target', higher_is_better=False)
            row('%s: %s changes detected within 1 s' % (group, name),
                sc['detected_within_1s'] / max(1, sc['changes']), '', 1.0, 'all')
        print('  (%s: %d held-out frames, %d true state changes; recall automaton %s)' % (
            group, a['frames'], a['changes'],
            ', '.join('%s %.3f' % (k, v) for k, v in a['recall'].items() if v is not None)))
    if groups:
        ev = next(iter(groups.values()))
        row('model: load and validation time', ev['model_load_s'], 's', 0.2, 'target',
            higher_is_better=False)
    row('model: file size', os.path.getsize(shipped) / 1000.0, 'kB', 300.0, 'target',
        higher_is_better=False)
    if frame_ms:
        mean = sum(m for m, _ in frame_ms) / len(frame_ms)
        row('indicators: time per frame (mean)', mean, 'ms', 2.0, 'target',
            higher_is_better=False)
        row('indicators: time per frame (max)', max(x for _, x in frame_ms), 'ms',
            1000.0 / 37.5, 'laser period', higher_is_better=False)
    print('  (training CSVs: %d; retrained model identical to the shipped one: %s)' % (
        len(train), 'yes' if reproduced else 'NO'))


# (scenario, the stack's a-priori map, simulated s, route): the world is the scenario's own
# map; the route is the a-priori map's, or the world's where the map lacks the lanes
MAP_ERROR_SCENARIOS = (('grubbed_rows', 'default_orchard.yaml', 470, 'map'),
                       ('row_end_cleared', 'default_orchard.yaml', 470, 'map'),
                       ('dense_now_sparse', 'default_orchard.yaml', 470, 'map'),
                       ('row_planted', 'map_errors/grubbed_rows.yaml', 470, 'world'),
                       ('block_shifted', 'default_orchard.yaml', 470, 'map'),
                       ('cherry_cleared', 'default_orchard.yaml', 1250, 'map'))


def bench_semantic_map_errors(root, quick):
    """Issue 14: the semantic supervisor against a wrong a-priori map (semantic_map_check:
    the world of scenarios/map_errors/*.yaml, the stack's map maps/default_orchard.yaml or, for
    row_planted, the grubbed_rows world; open loop, in-process, the true pose), and with their
    own maps (where the map is right) on the default scenario and on the held-out family
    (make_orchard.py --family, seeds 601-606, as the semantic part). Targets: inconsistency
    flagged on >= 95 % of the changed frames from 2 s after entering the changed area, the
    state following the world there (>= 95 %), consistent on >= 99 % of the frames where the
    map is right; beside the "map says" baseline (state = the a-priori map at the pose)."""
    import json
    print('semantic supervisor against a wrong map (map-error scenarios):', flush=True)
    tool = os.path.join(root, 'catkin_ws', 'devel', 'lib', 'orchard_evaluation',
                        'semantic_map_check')
    runs = [(n, os.path.join(root, 'scenarios', 'map_errors', n + '.yaml'),
             os.path.join(root, 'maps', m), d, r)
            for n, m, d, r in (MAP_ERROR_SCENARIOS[:1] if quick else MAP_ERROR_SCENARIOS)]
    runs.append(('default (map right)', os.path.join(root, 'scenarios', 'default.yaml'), None,
                 470, 'map'))
    with tempfile.TemporaryDirectory() as tmp:
        for seed in (() if quick else SEMANTIC_HELD_OUT_FAMILY):
            scen = family_scenario(root, tmp, seed)
            runs.append(('held-out family %d (map right)' % seed, scen, None, 1500, 'map'))
        procs = []
        for k, (name, scen, m, duration, route) in enumerate(runs):
            js = os.path.join(tmp, '%d.json' % k)
            cmd = [tool, '--scenario', scen, '--json', js, '--quiet', '--duration', str(duration),
                   '--route', route]
            if m:
                cmd += ['--map', m]
            procs.append((name, js, subprocess.Popen(cmd, stdout=subprocess.PIPE,
                                                     stderr=subprocess.PIPE, text=True)))
            if len(procs) == 2 or k == len(runs) - 1:  # two at a time (a 2-core machine)
                for name_, js_, p in procs:
                    _, err = p.communicate()
                    if p.returncode != 0:
                        print('  semantic_map_check failed (%s): %s' % (name_, err.strip()[-500:]))
                        return
                    with open(js_) as f:
                        ev = json.load(f)
                    v = lambda key: ev[key]['value']  # noqa: E731
                    if v('flagged') is not None:
                        row('%s: inconsistency flagged (from 2 s in the changed area)' % name_,
                            100.0 * v('flagged'), '%', 95.0, 'target')
                        row('%s: state follows the world in the changed area' % name_,
                            100.0 * v('follows_world'), '%', 95.0, 'target')
                        row('%s: state compatible with the world in the changed area' % name_,
                            100.0 * v('follows_world_compatible'), '%', 95.0, 'target')
                    if v('tolerated_follows_world') is not None:
                        row('%s: state follows the world where tolerated' % name_,
                            100.0 * v('tolerated_follows_world'), '%', 95.0, 'target')
                    if v('consistent_where_right') is not None:
                        row('%s: consistent where the map is right' % name_,
                            100.0 * v('consistent_where_right'), '%', 99.0, 'target')
                    row('%s: observer / map-says frame accuracy' % name_, v('accuracy_observer'),
                        '', v('accuracy_map_says'), 'baseline')
                procs = []


# --- Issue 7: mission execution -------------------------------------------------------------

SIM_T0 = 1781517600.0  # the simulator's epoch of t = 0 (orchard_sim; check_mission_run.py)
LANE_X = (65.5, 70.5, 75.5)  # cherry lane centre lines c01|c02, c02|c03, c03|c04
FOOT_FRONT, FOOT_REAR, FOOT_HALF = 2.8, 0.8, 0.9  # orchard_mission Footprint (base_link)
PERSON_RADIUS = 0.3  # orchard_sim WorldParams::person_radius


def _pct(values, q):
    v = sorted(values)
    return v[min(len(v) - 1, max(0, int(math.ceil(q * len(v))) - 1))] if v else float('nan')


def bench_planner(root, quick):
    """Planning time per headland turn (target <= 50 ms) and per avoidance request, with the
    Mission nodelet's planner parameters (src/orchard_mission/tools/bench_planner.cpp)."""
    print('mission planner (bench_planner, default mission on maps/default_orchard.yaml):',
          flush=True)
    tool = os.path.join(root, 'catkin_ws', 'devel', 'lib', 'orchard_mission', 'bench_planner')
    out = subprocess.run([tool, '--map', os.path.join(root, 'maps', 'default_orchard.yaml'),
                          '--samples', '2' if quick else '5'], capture_output=True, text=True)
    if out.returncode != 0:
        print('  bench_planner failed: ' + out.stderr.strip()[-500:])
        return
    v = {}
    for line in out.stdout.splitlines():
        k, _, x = line.partition(' ')
        v[k] = float(x)
    for tag, label in (('trailer', 'Dubins'), ('notrailer', 'Reeds-Shepp')):
        for part, what in (('turn_direct', 'headland turn'),
                           ('turn_obstacle', 'turn, obstacle'),
                           ('avoid', 'avoidance')):
            key = '%s_%s' % (part, tag)
            if not v.get(key + '_n'):
                continue
            row('%s (%s): p95' % (what, label), v[key + '_p95_ms'], 'ms', 50.0, 'target',
                higher_is_better=False)
            row('%s (%s): max' % (what, label), v[key + '_max_ms'], 'ms', 50.0, 'target',
                higher_is_better=False)
        print('  (%s: %d turns, mean %.2f ms; with obstacle %d, mean %.1f ms, sampled %d, '
              'none %d, colliding %d; avoidance %d, mean %.1f ms: direct %d, avoidance %d, '
              'none %d, sampled %d, colliding %d)' % (
                  label, v['turn_direct_%s_n' % tag], v['turn_direct_%s_mean_ms' % tag],
                  v['turn_obstacle_%s_n' % tag], v['turn_obstacle_%s_mean_ms' % tag],
                  v['turn_obstacle_%s_sampled' % tag], v['turn_obstacle_%s_none' % tag],
                  v['turn_obstacle_%s_colliding' % tag], v['avoid_%s_n' % tag],
                  v['avoid_%s_mean_ms' % tag], v['avoid_%s_direct' % tag],
                  v['avoid_%s_avoidance' % tag], v['avoid_%s_none' % tag],
                  v['avoid_%s_sampled' % tag], v['avoid_%s_colliding' % tag]), flush=True)


def campaign_scenario(rnd, map_path, mission_path):
    """One short faulted mission in the cherry block (the treatment area): lane c01|c02
    north, the headland turn, lane c03|c04 south (~125 s without stops), a random subset of
    the scenario format's faults at random times and random actors."""
    # Rough timeline (1.5 m/s in lanes): lane 1 at y = -6..74 in 0-55 s, turn 55-70 s, lane 2
    # 70-125 s (y = 74 -> -4).
    faults = []
    pool = [
        lambda: {'sensor': 'gps', 'type': 'step', 'duration': rnd.uniform(5.0, 10.0),
                 'magnitude': rnd.choice([[rnd.choice([-1, 1]) * rnd.uniform(1.0, 2.0), 0.0],
                                          [0.0, rnd.choice([-1, 1]) * rnd.uniform(1.0, 2.0)]])},
        lambda: {'sensor': 'gps', 'type': 'freeze', 'duration': rnd.uniform(4.0, 8.0)},
        lambda: {'sensor': 'gps', 'type': 'dropout', 'duration': rnd.uniform(8.0, 15.0)},
        lambda: {'sensor': 'gyro', 'type': 'bias', 'duration': rnd.uniform(15.0, 30.0),
                 'magnitude': rnd.choice([-1, 1]) * rnd.uniform(0.008, 0.02)},
        lambda: {'sensor': 'steering', 'type': 'offset', 'duration': rnd.uniform(10.0, 20.0),
                 'magnitude': rnd.choice([-1, 1]) * rnd.uniform(0.02, 0.04)},
        lambda: {'sensor': 'laser', 'type': 'blackout', 'duration': rnd.uniform(2.0, 4.0)},
        lambda: {'sensor': 'stereo', 'type': 'dropout', 'duration': rnd.uniform(4.0, 8.0)},
    ]
    for make in rnd.sample(pool, rnd.randint(2, 4)):
        f = make()
        f['start'] = round(rnd.uniform(8.0, 120.0), 1)
        f['duration'] = round(f['duration'], 1)
        if 'magnitude' in f:
            f['magnitude'] = ([round(x, 3) for x in f['magnitude']]
                              if isinstance(f['magnitude'], list) else round(f['magnitude'], 4))
        faults.append(f)
    faults.sort(key=lambda f: f['start'])
    actors = []
    kinds = rnd.sample(['crossing', 'standing', 'box'], rnd.randint(1, 2))
    if 'crossing' in kinds:
        # Across the north headland during the turn (y = 77-80), east to west or back.
        y = round(rnd.uniform(77.0, 80.0), 2)
        xs = [84.0, 60.0] if rnd.random() < 0.5 else [60.0, 84.0]
        actors.append({'type': 'person', 'path': [[xs[0], y], [xs[1], y]],
                       'speed': round(rnd.uniform(0.8, 1.4), 2),
                       'start': round(rnd.uniform(35.0, 60.0), 1)})
    if 'standing' in kinds:
        # Stands on the centre line of lane 1 or 2 before the tractor gets there, then leaves.
        lane2 = rnd.random() < 0.5
        y = round(rnd.uniform(15.0, 55.0), 1)
        reach = 70.0 + (74.0 - y) / 1.5 if lane2 else (y + 6.0) / 1.5
        actors.append({'type': 'person', 'path': [[75.5 if lane2 else 65.5, y],
                                                  [75.55 if lane2 else 65.55, y]],
                       'speed': 0.01, 'start': round(max(0.0, reach - 15.0), 1),
                       'end': round(reach + rnd.uniform(5.0, 15.0), 1)})
    if 'box' in kinds:
        lane2 = 'standing' not in kinds or rnd.random() < 0.5
        y = round(rnd.uniform(15.0, 55.0), 1)
        reach = 70.0 + (74.0 - y) / 1.5 if lane2 else (y + 6.0) / 1.5
        actors.append({'type': 'box', 'position': [75.5 if lane2 else 65.5, y],
                       'size': [0.6, 0.4, 0.6], 'start': 0.0,
                       'end': round(reach + rnd.uniform(5.0, 15.0), 1)})
    return {'map': map_path, 'mission': mission_path, 'duration': 175.0,
            'seed': rnd.randint(1, 10000), 'season': 'summer', 'trailer': True,
            'start': [65.5, -6.0, 1.5707963], 'actors': actors, 'faults': faults}


CAMPAIGN_MISSION = """# Campaign mission (scripts/benchmark): cherry block, trailer hitched (Dubins turns).
tractor: {trailer: true}
lead_in: 4.0
tasks:
  - {lane: c01|c02, direction: north, spray: auto}
  - {turn: headland}
  - {lane: c03|c04, direction: south, spray: auto}
"""


def actor_shapes(actor, t):
    """Points (x, y, radius) standing for the actor at scenario time t, or [] when absent.
    A person: its centre with PERSON_RADIUS; a box: its footprint sampled every 5 cm."""
    start, end = actor.get('start', 0.0), actor.get('end', float('inf'))
    if t < start or t >= end:
        return []
    if actor['type'] == 'box':
        (cx, cy), (sx, sy) = actor['position'], actor['size'][:2]
        nx, ny = int(sx / 0.05) + 1, int(sy / 0.05) + 1
        return [(cx - sx / 2 + sx * i / (nx - 1), cy - sy / 2 + sy * j / (ny - 1), 0.0)
                for i in range(nx) for j in range(ny)]
    d = actor.get('speed', 0.8) * (t - start)
    path = actor['path']
    for (x0, y0), (x1, y1) in zip(path, path[1:]):
        seg = math.hypot(x1 - x0, y1 - y0)
        if d <= seg:
            f = d / seg if seg > 0 else 0.0
            return [(x0 + f * (x1 - x0), y0 + f * (y1 - y0), PERSON_RADIUS)]
        d -= seg
    return [(path[-1][0], path[-1][1], PERSON_RADIUS)]


def footprint_distance(x, y, yaw, q):
    """Signed distance from the disc q = (x, y, r) to the true footprint (< 0: contact)."""
    dx, dy = q[0] - x, q[1] - y
    lx = math.cos(yaw) * dx + math.sin(yaw) * dy
    ly = -math.sin(yaw) * dx + math.cos(yaw) * dy
    ex = max(-FOOT_REAR - lx, lx - FOOT_FRONT)
    ey = abs(ly) - FOOT_HALF
    outside = math.hypot(max(ex, 0.0), max(ey, 0.0))
    inside = min(max(ex, ey), 0.0)
    return outside + inside - q[2]


def describe_scenario(scen):
    """'gps step@95, ..., crossing@59, standing@8-28, box@0-100' (faults, then actors)."""
    parts = ['%s %s@%.0f' % (f['sensor'], f['type'], f['start']) for f in scen['faults']]
    for a in scen['actors']:
        kind = a['type']
        if kind == 'person':
            (x0, y0), (x1, y1) = a['path'][0], a['path'][-1]
            kind = 'crossing' if math.hypot(x1 - x0, y1 - y0) > 1.0 else 'standing'
        parts.append('%s@%.0f%s' % (kind, a.get('start', 0.0),
                                    '-%.0f' % a['end'] if 'end' in a else ''))
    return ', '.join(parts)


def analyse_campaign_bag(bag_path, scen):
    import rosbag
    res = {'unsafe_events': 0, 'unsafe_frames': 0, 'sprayer_frames': 0, 'sprayer_on': 0,
           'finished_at': None, 'min_gap': float('inf'), 'min_gap_t': None, 'contacts': 0,
           'lateral': [], 'lateral_clean': [], 'last_t': 0.0, 'modes': {}, 'fault_msgs': 0,
           'last_pose': (float('nan'), float('nan')), 'min_gap_speed': 0.0,
           'last_moving_t': 0.0, 'last_state': '-', 'last_loc': '-'}
    in_contact = False
    with rosbag.Bag(bag_path) as b:
        for topic, m, _ in b.read_messages(topics=['/sim/sprayer', '/sim/ground_truth',
                                                   '/mission/state', '/sim/faults',
                                                   '/localisation/supervisor']):
            t = m.header.stamp.to_sec() - SIM_T0 if hasattr(m, 'header') else 0.0
            if topic == '/sim/sprayer':
                res['sprayer_frames'] += 1
                res['unsafe_events'] = max(res['unsafe_events'], m.unsafe_events)
                res['unsafe_frames'] += 1 if m.unsafe else 0
                res['sprayer_on'] += 1 if m.on else 0
            elif topic == '/localisation/supervisor':
                res['last_loc'] = '%s, untrusted [%s]' % (
                    m.mode, ' '.join(n for n, v in zip(m.sensors, m.valid) if not v))
            elif topic == '/mission/state':
                res['last_state'] = '%s / %s (%s, obstacle %s, path %s, max %.1f m/s)' % (
                    m.mode, m.task, ' '.join(m.allowed_services), m.obstacle_behaviour,
                    m.path_status, m.max_speed)
                res['modes'][m.mode] = res['modes'].get(m.mode, 0) + 1
                if m.mode == 'finished' and res['finished_at'] is None:
                    res['finished_at'] = t
            elif topic == '/sim/faults':
                res['fault_msgs'] += 1
            else:
                p, o = m.pose.pose.position, m.pose.pose.orientation
                yaw = math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z))
                res['last_t'] = max(res['last_t'], t)
                moving = abs(m.twist.twist.linear.x) > 0.1  # tracking while driving only
                gap = float('inf')
                for a in scen['actors']:
                    for q in actor_shapes(a, t):
                        gap = min(gap, footprint_distance(p.x, p.y, yaw, q))
                if gap < res['min_gap']:
                    res['min_gap'], res['min_gap_t'] = gap, t
                    res['min_gap_speed'] = m.twist.twist.linear.x
                if moving:
                    res['last_moving_t'] = t
                if gap < 0.0 and not in_contact:
                    res['contacts'] += 1
                in_contact = gap < 0.0
                # In a row: 3 < y < 67, near a lane centre line, heading along it (10 deg).
                c = min(LANE_X, key=lambda cx: abs(p.x - cx))
                if (moving and 3.0 < p.y < 67.0 and abs(p.x - c) < 1.5 and
                        abs(math.cos(yaw)) < 0.17):
                    res['lateral'].append(p.x - c)
                    # Outside the fault windows (and 5 s after each: recovery).
                    if not any(f['start'] <= t < f['start'] + f['duration'] + 5.0
                               for f in scen['faults']):
                        res['lateral_clean'].append(p.x - c)
                res['last_pose'] = (p.x, p.y)
    return res


def run_demo_launch(root, port, args, timeout):
    """roslaunch launch/demo.launch ARGS on a private master at `port`: (log, wall seconds)."""
    env = dict(os.environ, ROS_MASTER_URI='http://localhost:' + port)
    start = time.time()
    try:
        out = subprocess.run(['roslaunch', '-p', port, os.path.join(root, 'launch',
                                                                     'demo.launch')] + args,
                             env=env, capture_output=True, text=True, timeout=timeout)
        log = out.stdout + out.stderr
    except subprocess.TimeoutExpired as e:
        log = 'TIMEOUT ' + str(e.stdout or '')[-300:]
    return log, time.time() - start


def bench_mission(root, quick):
    """Issue 7: planning time per headland turn (<= 50 ms), and a randomised campaign of
    faulted closed-loop missions of the whole stack (launch/demo.launch, stack:=true) in the
    cherry block: unsafe sprayer events (target 0), collisions with actors (target 0),
    missions finished, lateral tracking error in the rows (target <= 5 cm)."""
    import random
    import yaml
    bench_planner(root, quick)
    runs = CAMPAIGN['runs'] or (2 if quick else 6)
    factor = 3.0  # what the 2-core machine sustains with the whole stack (5x starved it)
    seed = CAMPAIGN['seed']  # the same scenarios every time unless --campaign-seed
    print('mission campaign (%d faulted closed-loop runs, demo.launch stack:=true, %.0fx, '
          'campaign seed %d):' % (runs, factor, seed), flush=True)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        mission = os.path.join(tmp, 'campaign_mission.yaml')
        with open(mission, 'w') as f:
            f.write(CAMPAIGN_MISSION)
        for k in range(runs):
            rnd = random.Random(seed * 100 + k)
            scen = campaign_scenario(rnd, os.path.join(root, 'maps', 'default_orchard.yaml'),
                                     mission)
            path = os.path.join(tmp, 'campaign_%d.yaml' % k)
            with open(path, 'w') as f:
                yaml.safe_dump(scen, f, default_flow_style=None)
            desc = describe_scenario(scen)
            port = str(11900 + (os.getpid() + k) % 80)
            keep = os.environ.get('ORCHARD_BENCH_KEEP')  # a directory: keep scenarios, bags
            bag = os.path.join(keep or tmp, 'campaign_%d.bag' % k)
            if keep:
                shutil.copy(path, keep)
            log, wall = run_demo_launch(
                root, port,
                ['scenario:=' + path, 'realtime_factor:=%g' % factor, 'record:=' + bag,
                 'record_args:=/sim/sprayer /sim/ground_truth /mission/state '
                 '/localisation/supervisor /sim/faults',
                 'stack:=true', 'semantic:=true', 'trailer:=true', 'mission:=' + mission,
                 'initial_pose:=65.5 -6.0 1.5707963'],
                scen['duration'] / factor * 4 + 180)
            if not os.path.exists(bag):
                print('  run %d: no bag (%s)' % (k, log.strip()[-400:]))
                results.append(None)
                continue
            try:
                r = analyse_campaign_bag(bag, scen)
            except Exception as e:  # an unindexed bag of a killed recorder
                print('  run %d: bag unreadable: %s' % (k, e))
                results.append(None)
                continue
            r['wall'] = wall
            lat = r['lateral']
            rms = 100.0 * math.sqrt(sum(x * x for x in lat) / len(lat)) if lat else float('nan')
            p95 = 100.0 * _pct([abs(x) for x in lat], 0.95) if lat else float('nan')
            print('  run %d: %s' % (k, desc))
            modes = sorted(r['modes'].items(), key=lambda kv: -kv[1])
            print('         last true pose (%.1f, %.1f); mission modes (messages): %s' % (
                r['last_pose'][0], r['last_pose'][1], ', '.join('%s %d' % kv for kv in modes)))
            if r['finished_at'] is None:
                print('         last moved at t = %.1f s; last mission state: %s; localisation: '
                      '%s' % (r['last_moving_t'], r['last_state'], r['last_loc']))
            print('         finished %s, sim %.0f s in %.0f s wall, unsafe events %d (frames %d, '
                  'sprayer on %.0f s), min gap to actors %.2f m at t = %s (speed %.2f m/s), '
                  'contacts %d, '
                  'lateral RMS %.1f cm p95 %.1f cm (%d samples)' % (
                      'at t = %.0f s' % r['finished_at'] if r['finished_at'] is not None
                      else 'NO', r['last_t'], wall, r['unsafe_events'], r['unsafe_frames'],
                      r['sprayer_on'] / 50.0, r['min_gap'],
                      '%.1f' % r['min_gap_t'] if r['min_gap_t'] is not None else '-',
                      r['min_gap_speed'],
                      r['contacts'], rms, p95, len(lat)), flush=True)
            results.append(r)
    ok = [r for r in results if r is not None]
    if not ok:
        print('  no run produced a bag')
        return
    lat = [x for r in ok for x in r['lateral']]
    row('unsafe sprayer events (all runs)', sum(r['unsafe_events'] for r in ok), '', 0.0,
        'target', higher_is_better=False)
    row('unsafe sprayer frames (all runs)', sum(r['unsafe_frames'] for r in ok), '', 0.0,
        'target', higher_is_better=False)
    row('collisions with actors (all runs)', sum(r['contacts'] for r in ok), '', 0.0, 'target',
        higher_is_better=False)
    row('missions finished', sum(1 for r in ok if r['finished_at'] is not None), '',
        float(runs), 'runs')
    if lat:
        row('lateral tracking error in rows: RMS',
            100.0 * math.sqrt(sum(x * x for x in lat) / len(lat)), 'cm', 5.0, 'target',
            higher_is_better=False)
        row('lateral tracking error in rows: p95', 100.0 * _pct([abs(x) for x in lat], 0.95),
            'cm', 5.0, 'target', higher_is_better=False)
        row('lateral tracking error in rows: max', 100.0 * max(abs(x) for x in lat), 'cm', 5.0,
            'target', higher_is_better=False)
    clean = [x for r in ok for x in r['lateral_clean']]
    if clean:
        row('lateral error in rows outside faults: RMS',
            100.0 * math.sqrt(sum(x * x for x in clean) / len(clean)), 'cm', 5.0, 'target',
            higher_is_better=False)
        row('lateral error in rows outside faults: p95',
            100.0 * _pct([abs(x) for x in clean], 0.95), 'cm', 5.0, 'target',
            higher_is_better=False)
    print('  (%d of %d runs analysed, %d in-row samples, %d outside faults; closest approach to '
          'an actor %.2f m)' % (len(ok), runs, len(lat), len(clean),
                                min(r['min_gap'] for r in ok)))


def analyse_held_out_bag(bag_path, scen):
    """The campaign's figures (unsafe, contacts, finished) plus what issue 16 asks: stalls and
    how long after the tractor stopped progressing each was reported, the longest standing
    (truth, mission not finished), avoidance episodes in dense rows (true label)."""
    import rosbag
    res = analyse_campaign_bag(bag_path, scen)
    res.update({'stalls': 0, 'stall_report_after': [], 'stall_reasons': [],
                'longest_standing': 0.0, 'dense_avoidance': 0, 'tasks': '-', 'deferred': 0,
                'passes': []})
    standing = [a for a in scen['actors'] if a['type'] == 'person' and
                math.hypot(a['path'][-1][0] - a['path'][0][0],
                           a['path'][-1][1] - a['path'][0][1]) <= 1.0]
    passing = [None] * len(standing)  # per standing person: (closest gap, top speed) within 1 m
    resumed = set()
    label, was_stalled, was_avoiding = 0, False, False
    anchor = None  # (t, x, y) where the tractor last progressed 0.5 m
    finished = False
    with rosbag.Bag(bag_path) as b:
        for topic, m, _ in b.read_messages(topics=['/sim/ground_truth', '/mission/state',
                                                   '/sim/semantic_label']):
            t = m.header.stamp.to_sec() - SIM_T0
            if topic == '/sim/semantic_label':
                label = m.state
            elif topic == '/mission/state':
                finished = finished or m.mode == 'finished'
                stalled = bool(getattr(m, 'stalled', False))
                if stalled and not was_stalled:
                    res['stalls'] += 1
                    res['stall_reasons'].append(m.blocking_reason)
                    if anchor is not None:
                        res['stall_report_after'].append(t - anchor[0])
                was_stalled = stalled
                avoiding = m.mode == 'avoiding'
                if avoiding and not was_avoiding and label == 3:  # SemanticState DENSE_TREES
                    res['dense_avoidance'] += 1
                was_avoiding = avoiding
                if getattr(m, 'tasks_total', 0):
                    res['tasks'] = '%d/%d' % (m.tasks_done, m.tasks_total)
                if m.task.startswith('resume at') and m.task not in resumed:  # next_task
                    resumed.add(m.task)
                    res['deferred'] += 1
            else:
                p = m.pose.pose.position
                o = m.pose.pose.orientation
                yaw = math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z))
                for k, a in enumerate(standing):
                    for q in actor_shapes(a, t):
                        gap = footprint_distance(p.x, p.y, yaw, q)
                        if gap < 1.0:
                            g, v = passing[k] or (float('inf'), 0.0)
                            passing[k] = (min(g, gap), max(v, abs(m.twist.twist.linear.x)))
                if (anchor is None or finished or
                        math.hypot(p.x - anchor[1], p.y - anchor[2]) > 0.5):
                    anchor = (t, p.x, p.y)
                res['longest_standing'] = max(res['longest_standing'], t - anchor[0])
    res['passes'] = [x for x in passing if x is not None]
    return res


def bench_mission_held_out(root, quick):
    """Issue 16: whole default missions on held-out family layouts (people standing beside
    lanes and crossing headlands back and forth, a crate, summer and winter; no parameter was
    chosen on these seeds) through the whole stack: missions finished (target all), contacts
    with people (0), avoidance manoeuvres in dense rows (0), unsafe sprayer events (0), the
    longest standing, and each stall's report delay after the tractor stopped progressing."""
    import yaml
    seeds = [603] if quick else [603, 612, 617]
    factor = 2.0  # the whole stack with the semantic level keeps up on 2 cores
    print('held-out missions (%d family layouts, demo.launch stack:=true, %.0fx):' % (
        len(seeds), factor), flush=True)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, seed in enumerate(seeds):
            season = 'summer' if seed % 2 else 'winter'
            scen_path = os.path.join(tmp, 'held_out_%d.yaml' % seed)
            map_path = os.path.join(tmp, 'held_out_%d_map.yaml' % seed)
            subprocess.run(['/usr/bin/python3', os.path.join(root, 'scripts', 'lib',
                                                             'make_orchard.py'),
                            '--seed', str(seed), '--family', '--duration', '1000',
                            '--season', season, '--out', map_path, '--scenario', scen_path],
                           check=True, capture_output=True)
            with open(scen_path) as f:
                scen = yaml.safe_load(f)
            # the operator's start pose as scripts/demo gives it (check_scenario's `start`)
            checked = subprocess.run(
                [os.path.join(root, 'catkin_ws', 'devel', 'lib', 'orchard_evaluation',
                              'check_scenario'), '--scenario', scen_path, '--repo-root', root,
                 '--mission-out', os.path.join(tmp, 'held_out_%d_mission.yaml' % seed)],
                check=True, capture_output=True, text=True).stdout
            start_pose = next(line.split('=', 1)[1].strip("'") for line in checked.splitlines()
                              if line.startswith('start='))
            port = str(11980 + (os.getpid() + k) % 15)
            keep = os.environ.get('ORCHARD_BENCH_KEEP')
            bag = os.path.join(keep or tmp, 'held_out_%d.bag' % seed)
            log, wall = run_demo_launch(
                root, port,
                ['scenario:=' + scen_path, 'map:=' + map_path, 'realtime_factor:=%g' % factor,
                 'record:=' + bag,
                 'record_args:=/sim/sprayer /sim/ground_truth /mission/state '
                 '/localisation/supervisor /sim/faults /sim/semantic_label',
                 'stack:=true', 'semantic:=true', 'initial_pose:=' + start_pose],
                scen['duration'] / factor * 1.5 + 180)
            if not os.path.exists(bag):
                print('  seed %d: no bag (%s)' % (seed, log.strip()[-400:]))
                results.append(None)
                continue
            r = analyse_held_out_bag(bag, scen)
            r['wall'] = wall
            print('  seed %d (%s): %s' % (seed, season, describe_scenario(scen)))
            print('         finished %s, tasks %s, sim %.0f s in %.0f s wall, unsafe events %d, '
                  'contacts %d (closest %.2f m), avoidance in dense rows %d, longest standing '
                  '%.0f s, stalls %d (reported %s s after progress stopped)' % (
                      'at t = %.0f s' % r['finished_at'] if r['finished_at'] is not None
                      else 'NO', r['tasks'], r['last_t'], wall, r['unsafe_events'],
                      r['contacts'], r['min_gap'], r['dense_avoidance'],
                      r['longest_standing'], r['stalls'],
                      ', '.join('%.0f' % d for d in r['stall_report_after']) or '-'),
                  flush=True)
            print('         standing people passed within 1 m: %s; lanes deferred (next_task) %d' % (
                ', '.join('%.2f m at <= %.2f m/s' % x for x in r['passes']) or 'none',
                r['deferred']), flush=True)
            for reason in r['stall_reasons'][:3]:
                print('         ' + reason)
            results.append(r)
    ok = [r for r in results if r is not None]
    if not ok:
        print('  no run produced a bag')
        return
    row('held-out missions finished', sum(1 for r in ok if r['finished_at'] is not None), '',
        float(len(seeds)), 'runs')
    row('held-out: contacts (people, crates)', sum(r['contacts'] for r in ok), '', 0.0, 'target',
        higher_is_better=False)
    row('held-out: avoidance in dense rows', sum(r['dense_avoidance'] for r in ok), '', 0.0,
        'target', higher_is_better=False)
    row('held-out: unsafe sprayer events', sum(r['unsafe_events'] for r in ok), '', 0.0,
        'target', higher_is_better=False)
    row('held-out: longest standing', max(r['longest_standing'] for r in ok), 's', 60.0,
        'target', higher_is_better=False)


CAMPAIGN = {'runs': 0, 'seed': 20267}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--root', required=True)
    ap.add_argument('--quick', action='store_true', help='shorter runs')
    parts = [('simulator', bench_simulator), ('simulator_live', bench_simulator_live),
             ('drivers', bench_drivers), ('localisation', bench_localisation),
             ('localisation_held_out', bench_localisation_held_out),
             ('localisation_random', bench_localisation_random),
             ('localisation_false_alarms', bench_localisation_false_alarms),
             ('semantic', bench_semantic), ('semantic_map_errors', bench_semantic_map_errors),
             ('mission', bench_mission), ('mission_held_out', bench_mission_held_out)]
    ap.add_argument('--only', default='',
                    help='comma-separated parts to run (%s); default all' %
                    ', '.join(n for n, _ in parts))
    ap.add_argument('--campaign-runs', type=int, default=0,
                    help='faulted missions of the mission campaign (default 6, --quick 2)')
    ap.add_argument('--campaign-seed', type=int, default=CAMPAIGN['seed'],
                    help='seed of the campaign scenarios (default %(default)s)')
    a = ap.parse_args()
    if a.campaign_runs < 0:
        ap.error('--campaign-runs: must be >= 0, got %d' % a.campaign_runs)
    CAMPAIGN['runs'], CAMPAIGN['seed'] = a.campaign_runs, a.campaign_seed
    only = [x for x in a.only.split(',') if x]
    unknown = [x for x in only if x not in dict(parts)]
    if unknown:
        ap.error('--only: unknown part(s) %s (parts: %s)' % (
            ', '.join(unknown), ', '.join(n for n, _ in parts)))
    print('Orchard Supervisor benchmarks (%s)' % time.strftime('%Y-%m-%d %H:%M'))
    for name, bench in parts:
        if not only or name in only:
            bench(a.root, a.quick)
    print('%d figures measured' % len(ROWS))


if __name__ == '__main__':
    sys.exit(main())
