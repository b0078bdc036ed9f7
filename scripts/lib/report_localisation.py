"""The localisation part of the mission report (report.py): estimate vs truth, residuals
with their thresholds and the fault windows, the sensor-validity timeline of the
localisation supervisor. Reads /localisation/odometry, /localisation/residuals and
/localisation/supervisor; silent when the bag has none of them."""
import math
import os

import numpy as np

TOPICS = ('/localisation/odometry', '/localisation/residuals', '/localisation/supervisor')
ROW_LABELS = (3, 4, 5)  # dense_trees, sparse_trees, end_of_row: the laser sees rows


def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def collect(topic, msg, data):
    """Called by report.read_bag for every message."""
    if topic == '/localisation/odometry':
        c = msg.pose.covariance
        data.setdefault('est', []).append((msg.header.stamp.to_sec(), msg.pose.pose.position.x,
                                           msg.pose.pose.position.y,
                                           yaw_of(msg.pose.pose.orientation), c[0], c[7], c[35]))
    elif topic == '/localisation/residuals':
        data.setdefault('residuals', []).append(
            (msg.header.stamp.to_sec(), list(msg.names), list(msg.values),
             list(msg.thresholds), list(msg.alarm)))
    elif topic == '/localisation/supervisor':
        data.setdefault('supervisor', []).append(
            (msg.header.stamp.to_sec(), list(msg.sensors), list(msg.valid), msg.mode))


def errors(est, truth):
    """Errors of the estimate at its stamps: lateral/along in the true heading frame, heading."""
    tt = truth[:, 0]
    ok = (est[:, 0] >= tt[0]) & (est[:, 0] <= tt[-1])
    e = est[ok]
    tx = np.interp(e[:, 0], tt, truth[:, 1])
    ty = np.interp(e[:, 0], tt, truth[:, 2])
    tyaw = np.interp(e[:, 0], tt, np.unwrap(truth[:, 3]))
    ex, ey = e[:, 1] - tx, e[:, 2] - ty
    c, s = np.cos(tyaw), np.sin(tyaw)
    lat = -s * ex + c * ey
    along = c * ex + s * ey
    head = np.arctan2(np.sin(e[:, 3] - tyaw), np.cos(e[:, 3] - tyaw))
    return e, lat, along, head


def section(plt, d, truth, t0, windows, outdir, metrics, figs, traj_ax=None):
    if not d.get('est'):
        return []
    summary = []
    est = np.array(d['est'])
    if traj_ax is not None:
        traj_ax.plot(est[:, 1], est[:, 2], color='#ff6f00', lw=0.8, label='localiser estimate')
    if len(truth):
        e, lat, along, head = errors(est, truth)
        lab = np.array(d['labels']) if d.get('labels') else None
        in_rows = np.zeros(len(e), bool)
        if lab is not None:
            idx = np.clip(np.searchsorted(lab[:, 0], e[:, 0], side='right') - 1, 0, len(lab) - 1)
            in_rows = np.isin(lab[idx, 1], ROW_LABELS)
        faulty = np.zeros(len(e), bool)
        for s, ty, b, en in windows:
            faulty |= (e[:, 0] >= b) & (e[:, 0] <= en + 2.0)
        m = {'estimates': int(len(e)),
             'lateral_rmse_m': float(np.sqrt(np.mean(lat ** 2))),
             'heading_rmse_deg': float(np.degrees(np.sqrt(np.mean(head ** 2)))),
             'worst_position_error_m': float(np.max(np.hypot(lat, along)))}
        sel = in_rows & ~faulty
        if sel.any():
            m['lateral_rmse_in_rows_fault_free_m'] = float(np.sqrt(np.mean(lat[sel] ** 2)))
            m['heading_rmse_in_rows_fault_free_deg'] = float(
                np.degrees(np.sqrt(np.mean(head[sel] ** 2))))
        if faulty.any():
            m['worst_lateral_error_during_faults_m'] = float(np.max(np.abs(lat[faulty])))
        # The first estimate: at once with an operator pose, after the self-start otherwise.
        first = e[:, 0] <= e[0, 0] + 1.0
        m['first_estimate_s'] = float(e[0, 0] - t0)
        m['first_second_worst_position_error_m'] = float(
            np.max(np.hypot(lat[first], along[first])))
        metrics['localisation'] = m
        summary.append('  localisation: first estimate at t = %.1f s (%.2f m off at most in its '
                       'first second)' % (m['first_estimate_s'],
                                          m['first_second_worst_position_error_m']))
        summary.append('  localisation: lateral RMSE %.3f m (in rows, fault-free %s), heading '
                       'RMSE %.2f deg, worst position error %.2f m' % (
                           m['lateral_rmse_m'],
                           '%.3f m' % m['lateral_rmse_in_rows_fault_free_m']
                           if 'lateral_rmse_in_rows_fault_free_m' in m else 'n/a',
                           m['heading_rmse_deg'], m['worst_position_error_m']))
        fig, axs = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
        sig_x = np.sqrt(np.maximum(e[:, 4], 0) + np.maximum(e[:, 5], 0))
        for ax, y, name, band in ((axs[0], lat, 'lateral error (m)', sig_x),
                                  (axs[1], along, 'along-track error (m)', sig_x),
                                  (axs[2], np.degrees(head), 'heading error (deg)',
                                   np.degrees(np.sqrt(np.maximum(e[:, 6], 0))))):
            ax.plot(e[:, 0] - t0, y, lw=0.7, color='#ff6f00')
            ax.fill_between(e[:, 0] - t0, -3 * band, 3 * band, color='#999', alpha=0.25,
                            lw=0, label='3 sigma (filter)')
            ax.set_ylabel(name, fontsize=8)
            for s, ty, b, en in windows:
                ax.axvspan(b - t0, en - t0, color='#c62828', alpha=0.12)
            lim = max(0.05, float(np.percentile(np.abs(y), 99.5)) * 1.3)
            ax.set_ylim(-lim, lim)
        axs[0].legend(loc='upper right', fontsize=7)
        axs[0].set_title('Localiser estimate against ground truth (faults shaded)')
        axs[2].set_xlabel('time (s)')
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, 'localisation_error.png'), dpi=110)
        plt.close(fig)
        figs.append(('localisation_error.png', 'Localisation: estimate against ground truth'))

    if d.get('residuals'):
        names = []
        for _, ns, _, _, _ in d['residuals']:
            for n in ns:
                if n not in names:
                    names.append(n)
        fig, axs = plt.subplots(len(names), 1, figsize=(11, 1.6 * len(names) + 1), sharex=True,
                                squeeze=False)
        alarms = {}
        for i, n in enumerate(names):
            pts = [(t, v[ns.index(n)], th[ns.index(n)], al[ns.index(n)])
                   for t, ns, v, th, al in d['residuals'] if n in ns]
            a = np.array(pts, dtype=float)
            ax = axs[i, 0]
            ax.plot(a[:, 0] - t0, a[:, 1], lw=0.7, label='statistic')
            ax.plot(a[:, 0] - t0, a[:, 2], lw=0.8, color='#c62828', ls='--', label='threshold')
            ax.set_ylabel(n, fontsize=8)
            ax.set_yscale('symlog', linthresh=1.0)
            for s, ty, b, en in windows:
                ax.axvspan(b - t0, en - t0, color='#c62828', alpha=0.12)
            alarms[n] = float(np.mean(a[:, 3]))
        axs[0, 0].legend(loc='upper right', fontsize=7)
        axs[0, 0].set_title('Residual tests: statistic and threshold (faults shaded)')
        axs[-1, 0].set_xlabel('time (s)')
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, 'residuals.png'), dpi=110)
        plt.close(fig)
        figs.append(('residuals.png', 'Residuals of the fault diagnosis with thresholds'))
        metrics.setdefault('localisation', {})['alarm_share_by_residual'] = alarms

    if d.get('supervisor'):
        sup = d['supervisor']
        sensors = sup[-1][1]
        fig, ax = plt.subplots(figsize=(11, 0.45 * len(sensors) + 1.8))
        events = []
        for j, s in enumerate(sensors):
            start = None
            for t, ss, v, mode in sup:
                ok = v[ss.index(s)] if s in ss else True
                if not ok and start is None:
                    start = t
                elif ok and start is not None:
                    ax.barh(j, t - start, left=start - t0, height=0.6, color='#c62828')
                    events.append({'sensor': s, 'excluded_s': start - t0, 'included_s': t - t0})
                    start = None
            if start is not None:
                ax.barh(j, sup[-1][0] - start, left=start - t0, height=0.6, color='#c62828')
                events.append({'sensor': s, 'excluded_s': start - t0, 'included_s': None})
        for s, ty, b, en in windows:
            if s in sensors or (s == 'laser' and 'laser_rows' in sensors):
                j = sensors.index(s if s in sensors else 'laser_rows')
                ax.barh(j + 0.38, en - b, left=b - t0, height=0.15, color='#1565c0')
        modes = [(t, mode) for t, _, _, mode in sup]
        last = None
        for t, mode in modes:
            if mode != last:
                ax.text(t - t0, len(sensors) - 0.3, mode, fontsize=6, rotation=45)
                last = mode
        ax.set_yticks(range(len(sensors)))
        ax.set_yticklabels(sensors, fontsize=8)
        ax.set_ylim(-0.6, len(sensors) + 0.8)
        ax.set_xlabel('time (s)')
        ax.set_title('Sensor validity: excluded (red), injected faults (blue), supervisor mode')
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, 'validity.png'), dpi=110)
        plt.close(fig)
        figs.append(('validity.png', 'Localisation supervisor: sensor validity timeline'))
        metrics.setdefault('localisation', {})['exclusions'] = events
        mode_share = {}
        for _, _, _, mode in sup:
            mode_share[mode] = mode_share.get(mode, 0) + 1
        metrics['localisation']['mode_share'] = {k: v / len(sup) for k, v in mode_share.items()}
        for ev in events:
            summary.append('  excluded %-10s at %6.1f s, re-included %s' % (
                ev['sensor'], ev['excluded_s'],
                '%.1f s' % ev['included_s'] if ev['included_s'] is not None else 'never'))
    return summary
