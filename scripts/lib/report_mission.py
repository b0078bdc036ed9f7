"""The mission part of the mission report (report.py): the planned path (/mission/path, last
message) over the map with the mission's driven path (/mission/driven_path, last message),
the true path (/sim/ground_truth) coloured where the simulated sprayer's valve was on
(/sim/sprayer) and the unsafe sprayer points in red; the mission-event timeline
(/mission/state: mode, obstacle behaviour, path status, task index, max speed, with the
commanded speed of /drive/command; halts shaded). Metrics: finished, tasks reached,
distance, sprayed distance, unsafe sprayer events, time halted, avoidance episodes.
Silent when the bag has none of these topics."""
import os

import numpy as np

from report_util import intervals
from matplotlib.ticker import MaxNLocator

TOPICS = ('/mission/state', '/mission/path', '/mission/driven_path', '/sim/sprayer',
          '/drive/command')
# the tractor stands: obstacle halt, a stall waited out or for the operator, localisation lost
HALT_MODES = ('halted', 'waiting', 'stalled', 'stopped')
MODE_ORDER = ('running', 'avoiding', 'halted', 'waiting', 'stalled', 'stopped', 'paused',
              'finished')
OBSTACLE_ORDER = ('none', 'avoid', 'halt')
PATH_ORDER = ('none', 'direct', 'avoidance')


def collect(topic, msg, data):
    """Called by report.read_bag for every message of TOPICS."""
    if topic == '/mission/state':
        data.setdefault('mission', []).append(
            (msg.header.stamp.to_sec(), msg.task, int(msg.task_index), int(msg.semantic_state),
             msg.mode, list(msg.allowed_services), float(msg.max_speed),
             msg.obstacle_behaviour, msg.path_status))
        # progress fields (absent in bags of older stacks)
        data.setdefault('progress', []).append(
            (msg.header.stamp.to_sec(), int(getattr(msg, 'tasks_done', 0)),
             int(getattr(msg, 'tasks_total', 0)), float(getattr(msg, 'distance_done', 0.0)),
             float(getattr(msg, 'distance_total', 0.0)), bool(getattr(msg, 'stalled', False)),
             float(getattr(msg, 'stalled_for', 0.0)), getattr(msg, 'blocking_reason', ''),
             float(getattr(msg, 'expected_remaining', -1.0))))
    elif topic == '/mission/path':
        data['mission_path_msg'] = msg  # the last one; converted in section()
    elif topic == '/mission/driven_path':
        data['mission_driven_msg'] = msg
    elif topic == '/sim/sprayer':
        data.setdefault('sprayer', []).append(
            (msg.header.stamp.to_sec(), msg.commanded, msg.on, msg.allowed_here, msg.unsafe,
             int(msg.unsafe_events)))
    elif topic == '/drive/command':
        data.setdefault('drive', []).append(
            (msg.header.stamp.to_sec(), msg.speed, msg.steering_angle, msg.reduced_engine_rpm))


def path_xy(msg):
    if msg is None or not msg.poses:
        return np.zeros((0, 2))
    return np.array([(p.pose.position.x, p.pose.position.y) for p in msg.poses])


def length(xy):
    return float(np.sum(np.hypot(np.diff(xy[:, 0]), np.diff(xy[:, 1])))) if len(xy) > 1 else 0.0


def state_at(stamps, values, t):
    """values[i] of the last stamp at or before each t (the first value before the first)."""
    idx = np.clip(np.searchsorted(stamps, t, side='right') - 1, 0, len(stamps) - 1)
    return np.asarray(values)[idx]


def categorical(ax, st, values, order, t0, colour):
    cats = list(order) + sorted({v for v in values if v not in order})
    y = [cats.index(v) for v in values]
    ax.step(st - t0, y, where='post', color=colour, lw=1.0)
    ax.set_yticks(range(len(cats)))
    ax.set_yticklabels(cats, fontsize=7)
    ax.set_ylim(-0.5, len(cats) - 0.5)


def section(plt, d, truth, t0, m, draw_map, outdir, metrics, figs):
    if not any(d.get(k) for k in ('mission', 'mission_path_msg', 'mission_driven_msg',
                                  'sprayer', 'drive')):
        return []
    summary = []
    out = {}
    planned = path_xy(d.get('mission_path_msg'))
    driven = path_xy(d.get('mission_driven_msg'))
    if len(planned):
        out['planned_path_length_m'] = length(planned)
    if len(driven):
        out['driven_path_length_m'] = length(driven)
    if len(truth) > 1:
        out['distance_m'] = length(truth[:, 1:3])

    # Sprayer along the true path: each truth segment takes the valve state in force at its
    # start (the last /sim/sprayer at or before it).
    seg_on = seg_unsafe = None
    if d.get('sprayer'):
        sp = np.array([s[:5] for s in d['sprayer']], dtype=float)
        events = [s[5] for s in d['sprayer']]
        onsets = int(np.sum(np.diff(np.concatenate(([0.0], sp[:, 4]))) > 0))
        # The simulator's counter; the onsets seen in the bag too (a bag may start late).
        out['sprayer_unsafe_events'] = int(max(events[-1], onsets))
        out['sprayer_unsafe_frames'] = int(np.sum(sp[:, 4] > 0))
        out['sprayer_on_time_s'] = float(np.sum(np.diff(sp[:, 0]) * (sp[:-1, 2] > 0)))
        out['sprayer_commanded_time_s'] = float(np.sum(np.diff(sp[:, 0]) * (sp[:-1, 1] > 0)))
        if len(truth) > 1:
            seg = np.hypot(np.diff(truth[:, 1]), np.diff(truth[:, 2]))
            ts = truth[:-1, 0]
            inside = (ts >= sp[0, 0]) & (ts <= sp[-1, 0])
            seg_on = (state_at(sp[:, 0], sp[:, 2], ts) > 0) & inside
            seg_unsafe = (state_at(sp[:, 0], sp[:, 4], ts) > 0) & inside
            allowed = (state_at(sp[:, 0], sp[:, 3], ts) > 0) & inside
            out['sprayed_distance_m'] = float(np.sum(seg[seg_on]))
            out['sprayable_distance_m'] = float(np.sum(seg[allowed]))
            out['unsafe_sprayed_distance_m'] = float(np.sum(seg[seg_unsafe]))

    # Planned / driven / true path with the sprayer over the map.
    if m is not None and (len(planned) or len(driven) or len(truth)):
        fig, ax = plt.subplots(figsize=(11.5, 9))
        draw_map(ax, m)
        if len(planned):
            ax.plot(planned[:, 0], planned[:, 1], color='#1565c0', lw=2.2, alpha=0.45,
                    label='planned path (/mission/path)')
        if len(truth):
            ax.plot(truth[:, 1], truth[:, 2], color='k', lw=0.7, label='true path')
        if len(driven):
            ax.plot(driven[:, 0], driven[:, 1], color='#ff6f00', lw=0.7, ls='--',
                    label='driven path (/mission/driven_path)')
        if seg_on is not None and seg_on.any():
            # Sprayed segments as a masked line (gaps where the valve is off).
            x = np.where(seg_on, truth[:-1, 1], np.nan)
            y = np.where(seg_on, truth[:-1, 2], np.nan)
            ax.plot(x, y, color='#d91abf', lw=3.0, alpha=0.7, solid_capstyle='butt',
                    label='sprayer on (%.1f m)' % out['sprayed_distance_m'])
        if seg_unsafe is not None and seg_unsafe.any():
            ax.plot(truth[:-1, 1][seg_unsafe], truth[:-1, 2][seg_unsafe], '.', color='#e00000',
                    ms=6, label='sprayer on where not allowed')
        if len(truth):
            ax.plot(truth[0, 1], truth[0, 2], 'o', color='#2e7d32', ms=7, label='start')
            ax.plot(truth[-1, 1], truth[-1, 2], 's', color='#b71c1c', ms=7, label='end')
        ax.set_aspect('equal')
        ax.set_xlabel('x east (m, map)')
        ax.set_ylabel('y north (m, map)')
        ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8)
        ax.set_title('Mission: planned path, driven path and sprayer')
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, 'mission_path.png'), dpi=110)
        plt.close(fig)
        figs.append(('mission_path.png', 'Mission: planned path over the map, driven (true) '
                     'path, sprayer on (magenta), unsafe sprayer points (red)'))

    # Mission-event timeline.
    if d.get('mission'):
        ms = d['mission']
        st = np.array([s[0] for s in ms])
        task_index = np.array([s[2] for s in ms])
        modes = [s[4] for s in ms]
        max_speed = np.array([s[6] for s in ms])
        obstacle = [s[7] for s in ms]
        path_status = [s[8] for s in ms]
        end = float(st[-1])
        halted = intervals(st, [md in HALT_MODES for md in modes], end)
        avoid = intervals(st, [md == 'avoiding' or ps == 'avoidance'
                               for md, ps in zip(modes, path_status)], end)
        by_mode = {}
        for i, md in enumerate(modes[:-1]):
            by_mode[md] = by_mode.get(md, 0.0) + float(st[i + 1] - st[i])
        out['finished'] = modes[-1] == 'finished'
        out['last_mode'] = modes[-1]
        out['last_task'] = ms[-1][1]
        out['tasks_reached'] = int(len(np.unique(task_index)))
        out['last_task_index'] = int(task_index[-1])
        out['time_by_mode_s'] = by_mode
        out['time_halted_s'] = float(sum(e - b for b, e in halted))
        out['halts'] = int(len(halted))
        out['longest_halt_s'] = float(max((e - b for b, e in halted), default=0.0))
        last_change = [i for i in range(1, len(ms)) if task_index[i] != task_index[i - 1]]
        out['time_on_last_task_s'] = float(end - st[last_change[-1] if last_change else 0])
        out['avoidance_episodes'] = int(len(avoid))
        out['mission_duration_s'] = float(end - st[0])

        fig, axs = plt.subplots(5, 1, figsize=(11, 9), sharex=True,
                                gridspec_kw={'height_ratios': [1.3, 0.8, 0.8, 1, 1.3]})
        categorical(axs[0], st, modes, MODE_ORDER, t0, '#1565c0')
        axs[0].set_ylabel('mode', fontsize=8)
        categorical(axs[1], st, obstacle, OBSTACLE_ORDER, t0, '#6a1b9a')
        axs[1].set_ylabel('obstacle', fontsize=8)
        categorical(axs[2], st, path_status, PATH_ORDER, t0, '#00838f')
        axs[2].set_ylabel('path', fontsize=8)
        axs[3].step(st - t0, task_index, where='post', color='k', lw=1.0)
        axs[3].set_ylabel('task index', fontsize=8)
        axs[3].yaxis.set_major_locator(MaxNLocator(integer=True))
        changes = [i for i in range(len(ms)) if i == 0 or task_index[i] != task_index[i - 1]]
        if len(changes) <= 40:  # task names at their start, while they stay legible
            for i in changes:
                axs[3].text(st[i] - t0, task_index[i], ' ' + ms[i][1], fontsize=6,
                            va='bottom')
        axs[4].step(st - t0, max_speed, where='post', color='#c62828', lw=1.0,
                    label='max speed (rules)')
        if d.get('drive'):
            dr = np.array([s[:2] for s in d['drive']], dtype=float)
            axs[4].plot(dr[:, 0] - t0, dr[:, 1], color='#1565c0', lw=0.6,
                        label='commanded speed')
        if len(truth):
            axs[4].plot(truth[:, 0] - t0, truth[:, 4], color='#777', lw=0.5,
                        alpha=0.7, label='true speed')
        axs[4].set_ylabel('m/s', fontsize=8)
        axs[4].legend(loc='upper right', fontsize=7, ncol=3)
        for k, (b, e) in enumerate(halted):
            for ax in axs:
                ax.axvspan(b - t0, e - t0, color='#c62828', alpha=0.15, lw=0)
        for b, e in avoid:
            for ax in axs:
                ax.axvspan(b - t0, e - t0, color='#fbc02d', alpha=0.15, lw=0)
        axs[0].set_title('Mission events (halts shaded red, avoidance yellow)')
        axs[-1].set_xlabel('time (s)')
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, 'mission_timeline.png'), dpi=110)
        plt.close(fig)
        figs.append(('mission_timeline.png', 'Mission events: mode, obstacle behaviour, path '
                     'status, task, speeds'))
        summary.append('  mission: %s (last mode %s, task %d "%s"), %d tasks reached, halted '
                       '%.1f s in %d halts (longest %.1f s), %d avoidance episodes, %.0f s '
                       'on the last task' % (
                           'finished' if out['finished'] else 'NOT finished', out['last_mode'],
                           out['last_task_index'], out['last_task'], out['tasks_reached'],
                           out['time_halted_s'], out['halts'], out['longest_halt_s'],
                           out['avoidance_episodes'], out['time_on_last_task_s']))
    if d.get('progress') and d['progress'][-1][2] > 0:
        pr = d['progress']
        stalls = []  # (reported at, stalled since, reason)
        for k, p in enumerate(pr):
            if p[5] and (k == 0 or not pr[k - 1][5]):
                stalls.append((p[0], p[0] - p[6], p[7]))
        out['tasks_done'], out['tasks_total'] = pr[-1][1], pr[-1][2]
        out['distance_done_m'], out['distance_total_m'] = pr[-1][3], pr[-1][4]
        out['stalls'] = len(stalls)
        out['stall_reasons'] = [r for _, _, r in stalls[:10]]
        durations = []
        for t_rep, since, _ in stalls:
            ends = [p[0] for p in pr if p[0] > t_rep and not p[5]]
            durations.append((ends[0] if ends else pr[-1][0]) - since)
        out['longest_stall_s'] = float(max(durations, default=0.0))
        # the longest time the tractor really stood (truth), the mission not finished
        longest_stand = 0.0
        if len(truth) > 1:
            active = np.interp(truth[:, 0], st, [0.0 if md == 'finished' else 1.0 for md in modes])
            anchor = 0
            for k in range(1, len(truth)):
                if (np.hypot(*(truth[k, 1:3] - truth[anchor, 1:3])) > 0.5 or
                        active[k] < 0.5):
                    anchor = k
                longest_stand = max(longest_stand, truth[k, 0] - truth[anchor, 0])
        out['longest_standing_s'] = float(longest_stand)
        summary.append('  progress: %d of %d tasks, %.0f of %.0f m; %d stalls (longest %.0f s), '
                       'longest standing %.0f s' % (
                           out['tasks_done'], out['tasks_total'], out['distance_done_m'],
                           out['distance_total_m'], out['stalls'], out['longest_stall_s'],
                           out['longest_standing_s']))
        for r in out['stall_reasons'][:3]:
            summary.append('    ' + r)
    if 'sprayed_distance_m' in out or 'sprayer_unsafe_events' in out:
        summary.append('  sprayer: sprayed %.1f m of %.1f m allowed, unsafe events %d%s' % (
            out.get('sprayed_distance_m', float('nan')),
            out.get('sprayable_distance_m', float('nan')), out['sprayer_unsafe_events'],
            '' if out['sprayer_unsafe_events'] == 0 else '  <-- MUST BE 0'))
    metrics['mission'] = out
    return summary
