"""World maps that differ from the a-priori map maps/default_orchard.yaml, for the semantic
supervisor's map-error scenarios (scenarios/map_errors/). Each world is the default orchard
with one change, its zones (the ground truth) redrawn to match:

  grubbed_rows     rows d03 and d04 grubbed out: open ground where the map says dense trees
                   (lanes d02|d03, d03|d04 and d04|d05 of the map are driven over it)
  row_end_cleared  the far 15 m of rows d05 and d06 cleared (their last trees now at y = 75):
                   a headland where the map says dense trees and end of row, and the end of
                   row 15 m early in lane d05|d06
  dense_now_sparse the dense block thinned to a sparse one (a tree every 3 m, smaller
                   canopies): tolerated by the supervisor's table (sparse seen where the map
                   says dense), the observer should follow the world
  block_shifted    the dense block planted one lane (4.5 m) further west than the map says:
                   inside the block the lanes look alike (rows are periodic: neither the
                   semantic level nor the laser row lines can see the shift there), at its
                   west edge a planted strip the map calls open ground, at its east edge the
                   map's lanes d05|d06 and d06|s01 are a 12 m strip with a row on one side
  cherry_cleared   the north half of cherry rows c01 and c02 cleared (last trees at y = 35),
                   in the treatment area: the map says dense trees and spraying where the
                   ground is open (the mission's map-error rostest drives lane c01|c02);
                   the world's treatment area ends with the trees

A row planted that the map lacks needs no world of its own: it is the grubbed_rows world
read the other way round (scenarios/map_errors/row_planted.yaml: the world is the default
orchard, the stack is given maps/map_errors/grubbed_rows.yaml).

    make_map_errors.py [--out-dir maps/map_errors]

The output is committed; regenerate it after changing the default orchard.
"""
import argparse
import copy
import os
import sys

import yaml

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))


def rect(x0, x1, y0, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def box_of(poly):
    xs = [p[0] for p in poly]
    ys = [p[1] for p in poly]
    return min(xs), max(xs), min(ys), max(ys)


def is_rect(poly):
    x0, x1, y0, y1 = box_of(poly)
    return len(poly) == 4 and all(p[0] in (x0, x1) and p[1] in (y0, y1) for p in poly)


def cut_x(zones, label, x0, x1, y0=None, y1=None):
    """Removes the strip x0 < x < x1 (and y0 < y < y1 when given) from every rectangular zone
    of `label`, keeping the rest as rectangles."""
    out = []
    for z in zones:
        if z['label'] != label or not is_rect(z['polygon']):
            out.append(z)
            continue
        a, b, c, d = box_of(z['polygon'])
        lo, hi = (c if y0 is None else max(c, y0)), (d if y1 is None else min(d, y1))
        if x1 <= a or x0 >= b or hi <= lo:
            out.append(z)
            continue
        if a < x0:
            out.append({'label': label, 'polygon': rect(a, x0, c, d)})
        if x1 < b:
            out.append({'label': label, 'polygon': rect(x1, b, c, d)})
        xa, xb = max(a, x0), min(b, x1)
        if c < lo:
            out.append({'label': label, 'polygon': rect(xa, xb, c, lo)})
        if hi < d:
            out.append({'label': label, 'polygon': rect(xa, xb, hi, d)})
    return out


def grubbed_rows(m):
    m['rows'] = [r for r in m['rows'] if r['id'] not in ('d03', 'd04')]
    # open ground from the middle of lane d02|d03 to the middle of lane d04|d05 (the lanes
    # beside it keep a row on one side: they are open ground on the grubbed side)
    x0, x1 = 5.625, 16.875
    m['zones'] = cut_x(cut_x(m['zones'], 'dense_trees', x0, x1), 'end_of_row', x0, x1)
    return 'rows d03 and d04 grubbed out (x %.3f .. %.3f is open ground)' % (x0, x1)


def clear_beyond(m, ids, last):
    """Removes the trees of rows `ids` beyond y = last (rows running north from y = 0)."""
    for r in m['rows']:
        if r['id'] in ids:
            n = int(round((r['end'][1] - r['start'][1]) / r['tree_spacing'])) + 1
            keep = int(last / r['tree_spacing'] + 1e-9)
            r['missing_trees'] = sorted(set(k for k in r.get('missing_trees', []) if k <= keep) |
                                        set(range(keep + 1, n)))


def clear_rows_beyond(m, ids, last, x0, x1, old_band_from):
    """Clears rows `ids` beyond y = last; over x0 < x < x1 the dense zone ends 3 m before the
    new last trees, the old north row-end band (from y = old_band_from) goes, and a new band
    covers the last 3 m of trees and 2 m beyond."""
    clear_beyond(m, ids, last)
    m['zones'] = cut_x(m['zones'], 'dense_trees', x0, x1, last - 3.0, None)
    m['zones'] = cut_x(m['zones'], 'end_of_row', x0, x1, old_band_from, None)
    m['zones'].append({'label': 'end_of_row', 'polygon': rect(x0, x1, last - 3.0, last + 2.0)})


def row_end_cleared(m):
    last = 75.0
    # lane d05|d06 (x 18 .. 22.5): its end of row band moves to the new last trees, a headland
    # beyond them
    x0, x1 = 18.0, 22.5
    clear_rows_beyond(m, ('d05', 'd06'), last, x0, x1, 80.0)
    m['zones'].append({'label': 'headland', 'polygon': rect(x0, x1, last + 2.0, 104.0)})
    return 'the far 15 m of rows d05 and d06 cleared (last trees at y = %.0f)' % last


def dense_now_sparse(m):
    for r in m['rows']:
        if r['id'].startswith('d'):
            n_old = int(round((r['end'][1] - r['start'][1]) / r['tree_spacing']))
            r['tree_spacing'] = 3.0
            r['canopy_radius'] = 0.8
            r['canopy_height'] = [0.7, 2.8]
            n = int((r['end'][1] - r['start'][1]) / 3.0 + 1e-9) + 1
            r['missing_trees'] = [k for k in (5, 17) if k < n and n_old > 0]
    for z in m['zones']:
        if z['label'] == 'dense_trees' and box_of(z['polygon'])[0] < 0.0:
            z['label'] = 'sparse_trees'
    return 'the dense block d01-d06 thinned to a sparse one (a tree every 3 m)'


def shift_poly(poly, dx):
    return [[p[0] + dx, p[1]] for p in poly]


def block_shifted(m):
    dx = -4.5
    for r in m['rows']:
        if r['id'].startswith('d'):
            r['start'] = [r['start'][0] + dx, r['start'][1]]
            r['end'] = [r['end'][0] + dx, r['end'][1]]
    # the dense block's own zones move with it (its dense zone and north row-end band); the
    # south row-end band, shared by all blocks, loses the strip the block left
    x0, x1 = -2.25, 27.5
    zones = []
    for z in m['zones']:
        bx0, bx1, by0, by1 = box_of(z['polygon'])
        if z['label'] in ('dense_trees', 'end_of_row') and (bx0, bx1) == (x0, x1):
            z = {'label': z['label'], 'polygon': shift_poly(z['polygon'], dx)}
        zones.append(z)
    zones = cut_x(zones, 'end_of_row', x1 + dx, x1, None, 3.0)
    zones.append({'label': 'end_of_row', 'polygon': rect(x0 + dx, x0, -2.0, 3.0)})
    m['zones'] = zones
    return 'the dense block d01-d06 planted 4.5 m further west (x -4.5 .. 18)'


def cherry_cleared(m):
    last = 35.0
    # from the block's west edge to the middle of lane c02|c03: the row-end band moves to the
    # new last trees, open ground beyond them up to the north headland
    x0, x1 = 57.5, 70.5
    clear_rows_beyond(m, ('c01', 'c02'), last, x0, x1, 60.0)
    for a in m['treatment_areas']:
        if a['name'] == 'cherry_block':
            b = box_of(a['polygon'])
            a['polygon'] = [[b[0], b[2]], [x1, b[2]], [x1, last + 1.5], [b[0], last + 1.5]]
            m['treatment_areas'].append({'name': 'cherry_block_east', 'tools': a['tools'],
                                         'polygon': rect(x1, b[1], b[2], b[3])})
            break
    return 'the north half of rows c01 and c02 cleared (last trees at y = %.0f)' % last


VARIANTS = {'grubbed_rows': grubbed_rows, 'row_end_cleared': row_end_cleared,
            'dense_now_sparse': dense_now_sparse, 'block_shifted': block_shifted,
            'cherry_cleared': cherry_cleared}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--out-dir', default=os.path.join(ROOT, 'maps', 'map_errors'))
    args = ap.parse_args(argv)
    with open(os.path.join(ROOT, 'maps', 'default_orchard.yaml')) as f:
        base = yaml.safe_load(f)
    os.makedirs(args.out_dir, exist_ok=True)
    for name, fn in VARIANTS.items():
        m = copy.deepcopy(base)
        what = fn(m)
        m['name'] = base['name'] + '_' + name
        path = os.path.join(args.out_dir, name + '.yaml')
        with open(path, 'w') as f:
            f.write('# WORLD map of a map-error scenario (scenarios/map_errors/%s.yaml): the default\n'
                    '# orchard with %s.\n# Generated by scripts/lib/make_map_errors.py from '
                    'maps/default_orchard.yaml; do not edit.\n' % (name, what))
            yaml.safe_dump(m, f, default_flow_style=None, sort_keys=False, width=100)
        print('make_map_errors: %s' % os.path.relpath(path, ROOT))
    return 0


if __name__ == '__main__':
    sys.exit(main())
