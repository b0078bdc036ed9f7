"""The semantic part of the mission report (report.py): the estimated semantic state of the
observer/supervisor (/semantic/state) against the simulator's truth (/sim/semantic_label,
collected by report.py as data['labels']): the timeline (inconsistency with the map shaded),
the five state probabilities over time, the confusion matrix (truth rows x estimate columns,
counts and row-normalised), frame accuracy and per-class recall. Silent when the bag has no
/semantic/state."""
import os

import numpy as np

from report_util import intervals

TOPICS = ('/semantic/state',)
LABELS = {1: 'open_field', 2: 'headland', 3: 'dense_trees', 4: 'sparse_trees', 5: 'end_of_row'}
LABEL_COLOURS = {1: '#9e9e94', 2: '#d9b86b', 3: '#0d661f', 4: '#73cc4d', 5: '#e65a26'}
N = len(LABELS)


def collect(topic, msg, data):
    """Called by report.read_bag for every message of TOPICS."""
    if topic == '/semantic/state':
        p = list(msg.probabilities)[:N]
        p += [float('nan')] * (N - len(p))
        data.setdefault('semantic', []).append(
            (msg.header.stamp.to_sec(), int(msg.state), int(msg.map_state), bool(msg.consistent),
             bool(msg.input_consistent), bool(msg.row_features_trusted), p))


def truth_at(labels, stamps):
    """The true label in force at each stamp (the last /sim/semantic_label at or before it);
    0 where the stamp precedes the first label."""
    lab = np.asarray(labels, dtype=float)
    idx = np.searchsorted(lab[:, 0], stamps, side='right') - 1
    out = lab[np.clip(idx, 0, len(lab) - 1), 1].astype(int)
    out[idx < 0] = 0
    return out


def confusion(truth, est):
    """counts[i, j]: frames with true state i+1 estimated as j+1 (states outside 1..5 ignored)."""
    c = np.zeros((N, N), dtype=int)
    for t, e in zip(truth, est):
        if 1 <= t <= N and 1 <= e <= N:
            c[t - 1, e - 1] += 1
    return c


def section(plt, d, t0, outdir, metrics, figs):
    if not d.get('semantic'):
        return []
    sem = d['semantic']
    st = np.array([s[0] for s in sem])
    est = np.array([s[1] for s in sem], dtype=int)
    map_state = np.array([s[2] for s in sem], dtype=int)
    consistent = np.array([s[3] for s in sem], dtype=bool)
    input_ok = np.array([s[4] for s in sem], dtype=bool)
    trusted = np.array([s[5] for s in sem], dtype=bool)
    prob = np.array([s[6] for s in sem], dtype=float)
    if t0 == 0.0:
        t0 = float(st[0])
    posed = map_state > 0  # 0: no localisation pose yet, the map unchecked (self-start)
    m = {'frames': int(len(sem)),
         'frames_without_pose': int(np.sum(~posed)),
         'inconsistent_share': float(np.mean(~consistent[posed])) if posed.any() else None,
         'input_inconsistent_frames': int(np.sum(~input_ok)),
         'row_features_trusted_share': float(np.mean(trusted)),
         'estimated_share_by_label': {LABELS[k]: float(np.mean(est == k)) for k in LABELS}}
    summary = []
    truth = None
    if d.get('labels'):
        truth = truth_at(d['labels'], st)
        known = truth > 0
        c = confusion(truth[known], est[known])
        n = int(c.sum())
        m['frames_with_truth'] = n
        m['frame_accuracy'] = float(np.trace(c) / n) if n else None
        m['recall_by_class'] = {LABELS[i + 1]: (float(c[i, i] / c[i].sum()) if c[i].sum()
                                                else None) for i in range(N)}
        m['precision_by_class'] = {LABELS[j + 1]: (float(c[j, j] / c[:, j].sum())
                                                   if c[:, j].sum() else None) for j in range(N)}
        m['confusion'] = {'labels': [LABELS[k] for k in LABELS], 'rows': 'truth',
                          'columns': 'estimate', 'counts': c.tolist()}
        mc = confusion(truth[known], map_state[known])
        m['map_state_accuracy'] = float(np.trace(mc) / mc.sum()) if mc.sum() else None
        if n:
            mapacc = m['map_state_accuracy']
            summary.append('  semantic: %d frames, accuracy %.3f, map at estimated pose %s, '
                           'inconsistent %.1f %%' % (n, m['frame_accuracy'],
                                                     '%.3f' % mapacc if mapacc is not None
                                                     else 'n/a (no pose)',
                                                     100 * (m['inconsistent_share'] or 0.0)))
            summary.append('  semantic recall: ' + ', '.join(
                '%s %s' % (k, '%.3f' % v if v is not None else 'n/a')
                for k, v in m['recall_by_class'].items()))
        # Confusion matrix: counts and row-normalised, numbers in the cells.
        fig, axs = plt.subplots(1, 2, figsize=(12, 5))
        rows = c.sum(axis=1, keepdims=True)
        norm = np.divide(c, rows, out=np.zeros_like(c, dtype=float), where=rows > 0)
        names = [LABELS[k] for k in LABELS]
        for ax, mat, title, fmt in ((axs[0], c, 'counts (frames)', '%d'),
                                    (axs[1], norm, 'row-normalised (recall on the diagonal)',
                                     '%.2f')):
            im = ax.imshow(mat, cmap='Blues', vmin=0, vmax=max(float(mat.max()), 1e-9))
            for i in range(N):
                for j in range(N):
                    v = mat[i, j]
                    dark = v > 0.6 * mat.max() if mat.max() > 0 else False
                    txt = fmt % v if rows[i, 0] > 0 or fmt == '%d' else '-'  # no such true frame
                    ax.text(j, i, txt, ha='center', va='center', fontsize=8,
                            color='w' if dark else 'k')
            ax.set_xticks(range(N))
            ax.set_xticklabels(names, rotation=30, ha='right', fontsize=8)
            ax.set_yticks(range(N))
            ax.set_yticklabels(names, fontsize=8)
            ax.set_xlabel('estimated state')
            ax.set_ylabel('true state (map at the true pose)')
            ax.set_title(title, fontsize=10)
            fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
        fig.suptitle('Semantic confusion matrix: %d frames, accuracy %s' % (
            n, '%.3f' % m['frame_accuracy'] if n else 'n/a'))
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, 'semantic_confusion.png'), dpi=110)
        plt.close(fig)
        figs.append(('semantic_confusion.png', 'Semantic state: confusion matrix (truth rows, '
                     'estimate columns)'))
    else:
        summary.append('  semantic: %d frames (no /sim/semantic_label: no accuracy), '
                       'inconsistent %.1f %%' % (len(sem), 100 * (m['inconsistent_share'] or 0.0)))
    metrics['semantic'] = m

    # Timeline against truth and the probabilities.
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(12.5, 6), sharex=True,
                                   gridspec_kw={'height_ratios': [1.2, 1]})
    end = float(st[-1])
    for k, (b, e) in enumerate(intervals(st, ~consistent, end)):
        for ax in (ax1, ax2):
            ax.axvspan(b - t0, e - t0, color='#c62828', alpha=0.15, lw=0,
                       label='inconsistent with the map' if (k == 0 and ax is ax1) else None)
    if d.get('labels'):
        lab = np.array(d['labels'], dtype=float)
        # Truth as a wide translucent band underneath, so that the estimate stays readable.
        ax1.step(lab[:, 0] - t0, lab[:, 1], where='post', color='k', lw=5, alpha=0.3,
                 zorder=1, label='truth')
    ax1.step(st - t0, map_state, where='post', color='#ff6f00', lw=1.0, ls='--', zorder=2,
             label='map at estimated pose')
    ax1.step(st - t0, est, where='post', color='#1565c0', lw=0.8, zorder=3, label='estimate')
    restarts = st[~input_ok]
    if len(restarts):
        ax1.plot(restarts - t0, np.full(len(restarts), 5.35), 'v', color='#6a1b9a', ms=4,
                 label='observer restarted')
    ax1.set_yticks(list(LABELS))
    ax1.set_yticklabels([LABELS[k] for k in LABELS], fontsize=8)
    ax1.set_ylim(0.5, 5.7)
    ax1.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=7)
    ax1.set_title('Semantic state: estimate against truth (inconsistency shaded)')
    ok = np.all(np.isfinite(prob), axis=1)
    if ok.any():
        ax2.stackplot(st[ok] - t0, prob[ok].T, colors=[LABEL_COLOURS[k] for k in LABELS],
                      labels=[LABELS[k] for k in LABELS], step='post', alpha=0.9)
    ax2.set_ylim(0, 1)
    ax2.set_ylabel('P(state)')
    ax2.set_xlabel('time (s)')
    ax2.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=7)
    ax2.set_title('State probabilities (stacked)')
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, 'semantic_timeline.png'), dpi=110)
    plt.close(fig)
    figs.append(('semantic_timeline.png', 'Semantic state over time: estimate, truth, map, '
                 'probabilities'))
    return summary
