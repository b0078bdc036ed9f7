#!/usr/bin/python3
"""Mission report from a bag of the stack (simulated runs carry ground truth).

report.py BAG DIR [--map FILE] [--scenario FILE]
writes DIR/index.html (plots), DIR/metrics.json and prints a summary on the terminal.
Plots: trajectory over the map, semantic labels over time, injected faults, sensor health
(message rates per topic and the GNSS fix quality), GNSS error against ground truth, and
(report_localisation.py) the localiser's estimate against truth, the residual tests and the
sensor-validity timeline, (report_semantic.py) the semantic estimate against truth with the
confusion matrix, and (report_mission.py) the planned and driven paths with the sprayer map
and the mission-event timeline.
"""
import argparse
import html
import json
import math
import os
import sys

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import rosbag  # noqa: E402
import yaml  # noqa: E402
from pyproj import Transformer  # noqa: E402
from tqdm import tqdm  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
import report_localisation  # noqa: E402
import report_mission  # noqa: E402
import report_semantic  # noqa: E402

LABELS = {1: 'open_field', 2: 'headland', 3: 'dense_trees', 4: 'sparse_trees', 5: 'end_of_row'}
LABEL_COLOURS = {1: '#9e9e94', 2: '#d9b86b', 3: '#0d661f', 4: '#73cc4d', 5: '#e65a26'}
QUALITY = {0: 'none', 1: 'single', 2: 'DGPS', 4: 'RTK fixed', 5: 'RTK float'}
SENSOR_TOPICS = ['/scan', '/stereo/points', '/gps/fix', '/wheel/ticks', '/steering/angle',
                 '/imu/data']


def load_map(path):
    with open(path) as f:
        m = yaml.safe_load(f)
    d = m['datum']
    epsg = (32600 if d['hemisphere'] == 'N' else 32700) + int(d['utm_zone'])
    to_utm = Transformer.from_crs('EPSG:4326', 'EPSG:%d' % epsg, always_xy=True)
    return m, to_utm


WATCHDOG_CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'src',
                               'orchard_mission', 'config', 'watchdog.yaml')


def outside_geofence(m, xy, margin):
    """Metres beyond the working area (the map's zones grown by margin) of each point: the
    watchdog's geofence (orchard_map::Geofence), for the report's own check."""
    from matplotlib.path import Path
    best = np.full(len(xy), np.inf)
    for z in m.get('zones') or []:
        poly = np.asarray(z['polygon'], dtype=float)
        inside = Path(poly).contains_points(xy, radius=1e-9) | Path(poly[::-1]).contains_points(
            xy, radius=1e-9)
        a, b = poly, np.roll(poly, -1, axis=0)
        ab = b - a
        t = np.clip(((xy[:, None, :] - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12),
                    0.0, 1.0)
        d = np.linalg.norm(xy[:, None, :] - (a + t[..., None] * ab), axis=-1).min(axis=1)
        best = np.minimum(best, np.where(inside, 0.0, d))
    return np.maximum(best - margin, 0.0)


def read_bag(path):
    data = {'truth': [], 'fix': [], 'status': [], 'labels': [], 'faults': [], 'counts': {},
            'stamps': {}, 'antenna': (0.0, 0.0)}
    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info().topics
        total = sum(t.message_count for t in info.values())
        for topic, msg, t in tqdm(bag.read_messages(), total=total, desc='report: reading bag',
                                  unit='msg', file=sys.stderr, mininterval=1.0):
            data['counts'][topic] = data['counts'].get(topic, 0) + 1
            if topic in SENSOR_TOPICS:
                data['stamps'].setdefault(topic, []).append(msg.header.stamp.to_sec())
            if topic == '/tf_static':
                for tr in msg.transforms:
                    if tr.child_frame_id == 'gps_antenna':
                        data['antenna'] = (tr.transform.translation.x, tr.transform.translation.y)
            elif topic == '/sim/ground_truth':
                q = msg.pose.pose.orientation
                yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
                data['truth'].append((msg.header.stamp.to_sec(), msg.pose.pose.position.x,
                                      msg.pose.pose.position.y, yaw, msg.twist.twist.linear.x))
            elif topic == '/gps/fix':
                data['fix'].append((msg.header.stamp.to_sec(), msg.latitude, msg.longitude))
            elif topic == '/gps/status':
                data['status'].append((msg.header.stamp.to_sec(), msg.quality, msg.satellites))
            elif topic == '/sim/semantic_label':
                data['labels'].append((msg.header.stamp.to_sec(), msg.state))
            elif topic == '/sim/faults':
                data['faults'].append((msg.header.stamp.to_sec(),
                                       tuple(zip(msg.sensors, msg.types))))
            elif topic in report_localisation.TOPICS:
                report_localisation.collect(topic, msg, data)
            if topic in report_semantic.TOPICS:
                report_semantic.collect(topic, msg, data)
            elif topic in report_mission.TOPICS:
                report_mission.collect(topic, msg, data)
    return data


def fault_windows(faults):
    """[(sensor, type, start, end)] from the per-step active fault lists."""
    open_, out = {}, []
    for t, active in faults:
        now = set(active)
        for k in list(open_):
            if k not in now:
                out.append((k[0], k[1], open_.pop(k), t))
        for k in now:
            open_.setdefault(k, t)
    end = faults[-1][0] if faults else 0.0
    out += [(k[0], k[1], s, end) for k, s in open_.items()]
    return sorted(out, key=lambda w: w[2])


def row_trunks(r):
    """Trunk positions of a map row (N x 2): start + k * tree_spacing, the loader's rule."""
    s, e = np.array(r['start']), np.array(r['end'])
    n = int(math.floor(np.linalg.norm(e - s) / r['tree_spacing'] + 1e-9)) + 1
    u = (e - s) / np.linalg.norm(e - s)
    missing = set(r.get('missing_trees', []))
    k = np.array([i for i in range(n) if i not in missing], dtype=float)
    return s + np.outer(k * r['tree_spacing'], u)


def draw_map(ax, m):
    for z in m.get('zones', []):
        lab = {v: k for k, v in LABELS.items()}[z['label']]
        p = np.array(z['polygon'] + [z['polygon'][0]])
        ax.fill(p[:, 0], p[:, 1], color=LABEL_COLOURS[lab], alpha=0.25, lw=0)
    for a in m.get('treatment_areas', []):
        p = np.array(a['polygon'] + [a['polygon'][0]])
        ax.plot(p[:, 0], p[:, 1], color='#d91abf', lw=1.2)
    for r in m['rows']:
        pts = row_trunks(r)
        ax.plot(pts[:, 0], pts[:, 1], '.', color='#1b5e20', ms=2)
    for s in m.get('structures', []):
        p = np.array(s['points'])
        ax.plot(p[:, 0], p[:, 1], color='#555', lw=2)


def tree_points(m):
    """Trunk positions of a map (rounded to 1 cm)."""
    return {(round(float(x), 2), round(float(y), 2)) for r in m['rows'] for x, y in row_trunks(r)}


def draw_map_difference(ax, world, stack):
    """Where the stack's a-priori map differs from the world (map errors staged with
    scripts/demo --map): trees only the map has (red x), trees only the world has (blue +).
    Returns the number of each."""
    w, s = tree_points(world), tree_points(stack)
    only_map, only_world = sorted(s - w), sorted(w - s)
    if only_map:
        p = np.array(only_map)
        ax.plot(p[:, 0], p[:, 1], 'x', color='#d62728', ms=4, label='tree in the map only')
    if only_world:
        p = np.array(only_world)
        ax.plot(p[:, 0], p[:, 1], '+', color='#1f3fd6', ms=5, label='tree in the world only')
    return len(only_map), len(only_world)


def main():
    ap = argparse.ArgumentParser(description='Orchard Supervisor mission report')
    ap.add_argument('bag')
    ap.add_argument('dir')
    ap.add_argument('--map', required=True, help='the world map (the scenario\'s)')
    ap.add_argument('--stack-map', help='the a-priori map the stack was given, if another')
    ap.add_argument('--title', default='Orchard Supervisor mission report')
    a = ap.parse_args()
    os.makedirs(a.dir, exist_ok=True)
    m, to_utm = load_map(a.map)
    d = read_bag(a.bag)
    if not d['truth']:
        print('report: %s has no /sim/ground_truth; only message counts are reported' % a.bag)
    truth = np.array(d['truth']) if d['truth'] else np.zeros((0, 5))
    t0 = truth[0, 0] if len(truth) else 0.0
    metrics = {'bag': os.path.abspath(a.bag), 'messages': d['counts']}
    figs = []

    # Trajectory over the map.
    fig, ax = plt.subplots(figsize=(9, 9))
    draw_map(ax, m)
    if a.stack_map and os.path.realpath(a.stack_map) != os.path.realpath(a.map):
        stack, _ = load_map(a.stack_map)
        n_map, n_world = draw_map_difference(ax, m, stack)
        metrics['map_difference'] = {'stack_map': os.path.abspath(a.stack_map),
                                     'trees_in_map_only': n_map, 'trees_in_world_only': n_world}
    if len(truth):
        ax.plot(truth[:, 1], truth[:, 2], color='k', lw=1.0, label='ground truth')
        dist = float(np.sum(np.hypot(np.diff(truth[:, 1]), np.diff(truth[:, 2]))))
        metrics['duration_s'] = float(truth[-1, 0] - truth[0, 0])
        metrics['distance_m'] = dist
        with open(WATCHDOG_CONFIG) as f:
            fence = yaml.safe_load(f)['geofence']
        fence_map, _ = load_map(a.stack_map) if a.stack_map else (m, None)
        out = outside_geofence(fence_map, truth[::10, 1:3], float(fence['margin']))
        metrics['geofence'] = {'margin_m': float(fence['margin']),
                               'max_outside_m': float(out.max()),
                               'time_outside_s': float(np.sum(out > 0) * np.median(
                                   np.diff(truth[::10, 0])) if len(out) > 1 else 0.0)}
    gps_err = None
    if d['fix']:
        fix = np.array(d['fix'])
        e, n = to_utm.transform(fix[:, 2], fix[:, 1])
        gx, gy = np.asarray(e) - m['datum']['easting'], np.asarray(n) - m['datum']['northing']
        ax.plot(gx, gy, '.', color='#1565c0', ms=1.5, alpha=0.5, label='GNSS fixes')
        if len(truth):
            tx = np.interp(fix[:, 0], truth[:, 0], truth[:, 1])
            ty = np.interp(fix[:, 0], truth[:, 0], truth[:, 2])
            tyaw = np.interp(fix[:, 0], truth[:, 0], np.unwrap(truth[:, 3]))
            # The fixes are of the antenna: add its lever arm (from /tf_static) to the truth.
            lx, ly = d['antenna']
            ax_ = tx + lx * np.cos(tyaw) - ly * np.sin(tyaw)
            ay_ = ty + lx * np.sin(tyaw) + ly * np.cos(tyaw)
            gps_err = np.hypot(gx - ax_, gy - ay_)
    if d.get('est'):
        est = np.array(d['est'])
        ax.plot(est[:, 1], est[:, 2], color='#ff6f00', lw=0.8, label='localiser estimate')
    ax.set_aspect('equal')
    ax.set_xlabel('x east (m, map)')
    ax.set_ylabel('y north (m, map)')
    ax.legend(loc='upper right', fontsize=8)
    ax.set_title('Trajectory over the map')
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, 'trajectory.png'), dpi=110)
    plt.close(fig)
    figs.append(('trajectory.png', 'Trajectory over the map (zones coloured by label, treatment '
                 'area magenta)'))

    # Labels over time and faults.
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 5), sharex=True,
                                   gridspec_kw={'height_ratios': [1, 1.4]})
    if d['labels']:
        lab = np.array(d['labels'])
        ax1.step(lab[:, 0] - t0, lab[:, 1], where='post', color='k', lw=1, label='truth (map)')
        counts = {LABELS[k]: float(np.mean(lab[:, 1] == k)) for k in LABELS}
        metrics['time_share_by_label'] = counts
    ax1.set_yticks(list(LABELS))
    ax1.set_yticklabels([LABELS[k] for k in LABELS], fontsize=8)
    ax1.set_title('Semantic state over time')
    ax1.legend(loc='upper right', fontsize=8)
    windows = fault_windows(d['faults'])
    metrics['faults'] = [{'sensor': s, 'type': ty, 'start_s': b - t0, 'end_s': e - t0}
                         for s, ty, b, e in windows]
    sensors = sorted({w[0] for w in windows}) or ['none']
    for s, ty, b, e in windows:
        y = sensors.index(s)
        ax2.barh(y, e - b, left=b - t0, height=0.6, color='#c62828', alpha=0.8)
        ax2.text(b - t0, y + 0.35, ty, fontsize=7)
    ax2.set_yticks(range(len(sensors)))
    ax2.set_yticklabels(sensors, fontsize=8)
    ax2.set_xlabel('time (s)')
    ax2.set_title('Injected faults')
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, 'timeline.png'), dpi=110)
    plt.close(fig)
    figs.append(('timeline.png', 'Semantic labels and injected faults over time'))

    # Sensor health: rates per topic (1 s bins) and GNSS quality.
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    rates = {}
    for topic in SENSOR_TOPICS:
        if topic not in d['counts']:
            continue  # not recorded
        st = np.array(d['stamps'].get(topic, []))
        if len(st) < 2:
            rates[topic] = 0.0
            continue
        rates[topic] = float((len(st) - 1) / (st[-1] - st[0]))
        bins = np.arange(t0, st[-1] + 1.0, 1.0)
        h, _ = np.histogram(st, bins=bins)
        ax1.plot(bins[:-1] - t0, h, lw=0.8, label='%s (%.1f Hz)' % (topic, rates[topic]))
    metrics['rates_hz'] = rates
    ax1.set_ylabel('messages / s')
    ax1.set_yscale('symlog')
    ax1.legend(fontsize=7, ncol=3)
    ax1.set_title('Sensor health: message rates')
    if d['status']:
        stt = np.array(d['status'])
        ax2.step(stt[:, 0] - t0, stt[:, 1], where='post', lw=0.8, label='fix quality')
        ax2.set_yticks(sorted(QUALITY))
        ax2.set_yticklabels([QUALITY[k] for k in sorted(QUALITY)], fontsize=8)
        metrics['gnss_quality_share'] = {QUALITY.get(int(k), str(int(k))):
                                         float(np.mean(stt[:, 1] == k))
                                         for k in np.unique(stt[:, 1])}
        if gps_err is not None and len(gps_err) == len(stt):
            per_q = {}
            for k in np.unique(stt[:, 1]):
                e = gps_err[stt[:, 1] == k]
                per_q[QUALITY.get(int(k), str(int(k)))] = {
                    'n': int(len(e)), 'rms_m': float(np.sqrt(np.mean(e ** 2))),
                    'p95_m': float(np.percentile(e, 95))}
            metrics['gnss_error_by_quality'] = per_q
    ax2.set_xlabel('time (s)')
    ax2.set_title('GNSS fix quality')
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, 'sensor_health.png'), dpi=110)
    plt.close(fig)
    figs.append(('sensor_health.png', 'Sensor health: message rates and GNSS fix quality'))

    if gps_err is not None:
        fig, ax = plt.subplots(figsize=(11, 3))
        fix = np.array(d['fix'])
        ax.plot(fix[:, 0] - t0, gps_err, lw=0.6)
        for s, ty, b, e in windows:
            if s == 'gps':
                ax.axvspan(b - t0, e - t0, color='#c62828', alpha=0.15)
        ax.set_yscale('log')
        ax.set_xlabel('time (s)')
        ax.set_ylabel('horizontal error (m)')
        ax.set_title('GNSS error against ground truth (gps faults shaded)')
        fig.tight_layout()
        fig.savefig(os.path.join(a.dir, 'gnss_error.png'), dpi=110)
        plt.close(fig)
        figs.append(('gnss_error.png', 'GNSS horizontal error against ground truth'))
        metrics['gnss_error_rms_m'] = float(np.sqrt(np.mean(gps_err ** 2)))

    windows_all = fault_windows(d['faults'])
    loc_summary = report_localisation.section(plt, d, truth, t0, windows_all, a.dir, metrics,
                                              figs)
    sem_summary = report_semantic.section(plt, d, t0, a.dir, metrics, figs)
    mission_summary = report_mission.section(plt, d, truth, t0, m, draw_map, a.dir, metrics,
                                             figs)

    with open(os.path.join(a.dir, 'metrics.json'), 'w') as f:
        json.dump(metrics, f, indent=2, sort_keys=True)
    with open(os.path.join(a.dir, 'index.html'), 'w') as f:
        f.write('<!doctype html><html><head><meta charset="utf-8"><title>%s</title>'
                '<style>body{font-family:sans-serif;max-width:1100px;margin:auto}'
                'img{max-width:100%%}pre{background:#f4f4f4;padding:8px}</style></head><body>'
                % html.escape(a.title))
        f.write('<h1>%s</h1><p>bag: <code>%s</code></p>' % (html.escape(a.title),
                                                           html.escape(a.bag)))
        for img, caption in figs:
            f.write('<h2>%s</h2><img src="%s">' % (html.escape(caption), img))
        f.write('<h2>metrics.json</h2><pre>%s</pre></body></html>' %
                html.escape(json.dumps(metrics, indent=2, sort_keys=True)))

    print('report: %s' % os.path.join(a.dir, 'index.html'))
    if 'duration_s' in metrics:
        print('  duration %.0f s, distance %.0f m' % (metrics['duration_s'],
                                                      metrics['distance_m']))
        g = metrics['geofence']
        print('  geofence (map zones + %.1f m): %.2f m outside at most, %.1f s outside' % (
            g['margin_m'], g['max_outside_m'], g['time_outside_s']))
    for topic, r in rates.items():
        print('  %-16s %6.1f Hz' % (topic, r))
    if 'gnss_error_by_quality' in metrics:
        for q, v in metrics['gnss_error_by_quality'].items():
            print('  GNSS %-9s n=%5d rms %.3f m p95 %.3f m' % (q, v['n'], v['rms_m'], v['p95_m']))
    for w in metrics['faults']:
        print('  fault %-8s %-8s %6.1f .. %6.1f s' % (w['sensor'], w['type'], w['start_s'],
                                                     w['end_s']))
    for line in loc_summary + sem_summary + mission_summary:
        print(line)


if __name__ == '__main__':
    main()
