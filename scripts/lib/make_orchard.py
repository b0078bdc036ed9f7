"""Orchard maps of other layouts than the default one: rows at any angle to the UTM grid,
other spacings, canopies, lengths and gaps, a headland at both row ends, a road in open field,
the last block a treatment area. The layouts are drawn from a seed, so that a held-out orchard
(one no parameter of the stack was chosen on) is a seed nobody tuned for.

    make_orchard.py --seed N --out MAP.yaml [--scenario OUT.yaml] [--season summer|winter]
                    [--duration S] [--angle DEG] [--family]

--family draws what the semantic observer is trained and tested on (scripts/train_semantic,
scripts/benchmark): the headland depth (14-20 m), a hedge or a fence or nothing on either
side of the orchard, people standing in lanes, walking across a headland and along the road,
a crate, and an `approach:` that starts the open-loop route on the farm road in open field.
These draws use their own random stream, so a seed's rows are the same with and without it.

The map follows ../shared/INTERFACES.md "Map file"; the scenario (optional) drives the
default mission over it (no `mission:`, no `start:`: the tractor stands at the start of the
default route). Rows are drawn 40 deg or less off grid north (the default route orders the
lanes west to east: at larger angles its transits between blocks would cross rows).
"""
import argparse
import math
import os
import random
import sys

import yaml

HEADLAND = 14.0   # m between the row ends and the headland's outer edge
ROAD = (-30.0, -22.0)  # m along the rows: the road south of the south headland
BAND_IN, BAND_OUT = 3.0, 2.0  # end_of_row band: inside the planted rows, beyond the last tree


def draw_layout(rnd, angle=None):
    """Two or three blocks, each dense or sparse, rows at one angle."""
    blocks = []
    n_blocks = rnd.choice([2, 3])
    kinds = ['dense', 'sparse', 'dense'][:n_blocks]
    rnd.shuffle(kinds)
    for k, kind in enumerate(kinds):
        dense = kind == 'dense'
        blocks.append({
            'kind': kind,
            'prefix': 'abc'[k],
            'rows': rnd.randint(3, 5),
            'row_spacing': round(rnd.uniform(4.3, 5.0) if dense else rnd.uniform(4.8, 5.6), 2),
            'length': round(rnd.uniform(50.0, 90.0), 1),
            'tree_spacing': round(rnd.uniform(1.0, 1.6) if dense else rnd.uniform(2.5, 3.5), 2),
            'trunk_radius': round(rnd.uniform(0.07, 0.12), 3),
            'canopy_radius': round(rnd.uniform(0.9, 1.3) if dense else rnd.uniform(0.6, 0.9), 2),
            'canopy_height': [round(rnd.uniform(0.4, 0.8), 2), round(rnd.uniform(2.6, 4.5), 2)],
            'gap_rate': rnd.uniform(0.0, 0.04) if dense else rnd.uniform(0.05, 0.15),
        })
    if angle is None:  # to the grid x axis: 50..80 or 100..130 deg (10-40 deg off north)
        angle = rnd.choice([rnd.uniform(50.0, 80.0), rnd.uniform(100.0, 130.0)])
    return {'angle': angle, 'blocks': blocks}


def build_map(layout, rnd, name, family=None):
    th = math.radians(layout['angle'])
    c, s = math.cos(th), math.sin(th)

    def to_map(u, w):  # u along the rows, w across (left of the row direction)
        return [round(c * u - s * w, 3), round(s * u + c * w, 3)]

    def poly(u0, u1, w0, w1):
        return [to_map(u0, w0), to_map(u1, w0), to_map(u1, w1), to_map(u0, w1)]

    rows, zones, extents = [], [], []
    w = 0.0
    for b in layout['blocks']:
        first = w
        for i in range(b['rows']):
            n_trees = int(math.floor(b['length'] / b['tree_spacing'] + 1e-9)) + 1
            missing = sorted(k for k in range(n_trees) if rnd.random() < b['gap_rate'])
            rows.append({'id': '%s%02d' % (b['prefix'], i + 1), 'start': to_map(0.0, w),
                         'end': to_map(b['length'], w), 'tree_spacing': b['tree_spacing'],
                         'trunk_radius': b['trunk_radius'], 'canopy_radius': b['canopy_radius'],
                         'canopy_height': b['canopy_height'], 'missing_trees': missing})
            if i + 1 < b['rows']:
                w += b['row_spacing']
        last = w
        last_tree = (int(math.floor(b['length'] / b['tree_spacing'] + 1e-9))) * b['tree_spacing']
        extents.append((first, last, b, last_tree))
        w += max(b['row_spacing'], layout['blocks'][-1]['row_spacing'])  # lane between blocks
    w_min, w_max = extents[0][0] - 8.0, extents[-1][1] + 8.0
    u_max = max(b['length'] for b in layout['blocks'])
    headland = family['headland'] if family else HEADLAND
    # --family: the farm road and its verges reach the headland (open field up to it)
    road = (-headland - 16.0, -headland) if family else ROAD
    zones.append({'label': 'open_field', 'polygon': poly(road[0], road[1], w_min - 10, w_max + 10)})
    zones.append({'label': 'headland', 'polygon': poly(-headland, 0.0, w_min, w_max)})
    zones.append({'label': 'headland', 'polygon': poly(u_max, u_max + headland, w_min, w_max)})
    for k, (first, last, b, last_tree) in enumerate(extents):
        # a block owns half the lane to its neighbours; the outer lanes to the margin
        lo = first - (b['row_spacing'] / 2 if k == 0 else (first - extents[k - 1][1]) / 2)
        hi = last + (b['row_spacing'] / 2 if k == len(extents) - 1
                     else (extents[k + 1][0] - last) / 2)
        zones.append({'label': 'headland', 'polygon': poly(b['length'], u_max + headland, lo, hi)})
        zones.append({'label': b['kind'] + '_trees', 'polygon': poly(0.0, b['length'], lo, hi)})
        zones.append({'label': 'end_of_row', 'polygon': poly(-BAND_OUT, BAND_IN, lo, hi)})
        zones.append({'label': 'end_of_row',
                      'polygon': poly(last_tree - BAND_IN, last_tree + BAND_OUT, lo, hi)})
    structures = [{'type': 'fence', 'points': [to_map(-18.0, w_min - 2.0),
                                                to_map(u_max + 18.0, w_min - 2.0)],
                   'height': 1.2}]
    if family:
        structures = []
        for side, w_side in (('right', w_min - 2.0), ('left', w_max + 2.0)):
            kind = family['sides'][side]
            if kind == 'hedge':
                structures.append({'type': 'hedge', 'points': [to_map(-headland + 1.0, w_side),
                                                               to_map(u_max + headland - 1.0,
                                                                      w_side)],
                                   'height': family['hedge_height']})
            elif kind == 'fence':
                structures.append({'type': 'fence', 'points': [to_map(-headland - 4.0, w_side),
                                                               to_map(u_max + headland + 4.0,
                                                                      w_side)],
                                   'height': 1.2})
    first, last, b, _ = extents[-1]
    treat = poly(-1.5, b['length'] + 1.5, first - b['row_spacing'] / 2 + 0.5,
                 last + b['row_spacing'] / 2)
    return {
        'name': name,
        'datum': {'utm_zone': 32, 'hemisphere': 'N', 'easting': 706300.0 + rnd.uniform(-500, 500),
                  'northing': 6172500.0 + rnd.uniform(-500, 500)},
        'rows': rows,
        'zones': zones,
        'treatment_areas': [{'name': 'block_' + b['prefix'], 'polygon': treat,
                             'tools': ['sprayer']}],
        'structures': structures,
    }, extents


def draw_family(seed):
    """The --family draws, from their own stream (the rows do not change with them)."""
    rnd = random.Random(seed * 7919 + 17)
    # at least the default route's headland turn (4 m lead-in + two 4.5 m turning radii) plus
    # a margin: a turn never leaves the headland
    return {'headland': round(rnd.uniform(14.0, 20.0), 1),
            'sides': {s: rnd.choice(['hedge', 'fence', 'none']) for s in ('right', 'left')},
            'hedge_height': round(rnd.uniform(1.5, 2.5), 2),
            'rnd': rnd}


def family_scenario(layout, extents, family):
    """Actors and the open-field approach of a --family scenario (map frame)."""
    rnd = family['rnd']
    th = math.radians(layout['angle'])
    c, s = math.cos(th), math.sin(th)

    def to_map(u, w):
        return [round(c * u - s * w, 3), round(s * u + c * w, 3)]

    headland = family['headland']
    road_u = -headland - 8.0  # the road's centre line
    # lane centres (between the rows of a block and between blocks), in w
    ws = []
    for first, last, b, _ in extents:
        ws += [first + k * b['row_spacing'] for k in range(b['rows'])]
    lanes = [(ws[i] + ws[i + 1]) / 2.0 for i in range(len(ws) - 1)]
    w_lo, w_hi = extents[0][0], extents[-1][1]
    # the route starts at the westernmost lane's near end (orchard_map coverageOrder); the
    # simulator joins the approach to wherever it starts, this only shortens the join
    w_first = min(lanes, key=lambda w: to_map(0.0, w)[0])
    far = w_hi if (w_first - w_lo) < (w_hi - w_first) else w_lo
    side = 1.0 if far > w_first else -1.0
    approach = [to_map(road_u, w_first + side * max(30.0, abs(far - w_first))),
                to_map(road_u, w_first + side * 6.0),
                to_map(road_u + 6.0, w_first)]
    u_max = max(b['length'] for _, _, b, _ in extents)
    actors = []
    # people standing in lanes beside the tractor's path (pickers at the tree line): 0.6-1.0 m
    # between their body and the footprint's edge on the lane centre line (the stack's own
    # footprint is not read: 1.8 m is the simulated tractor's width, 0.25 m a person's radius),
    # their centre 0.35 m from the trunk line at most (>= 0.6 m: lanes are >= 4.3 m wide)
    for _ in range(3):
        w = rnd.choice(lanes)
        b = next(b for first, last, b, _ in extents if first - 6 <= w <= last + 6)
        u = rnd.uniform(5.0, b['length'] - 5.0)
        off = rnd.choice([-1.0, 1.0]) * min(0.9 + 0.25 + rnd.uniform(0.6, 1.0),
                                            b['row_spacing'] / 2.0 - 0.35)
        actors.append({'type': 'person', 'path': [to_map(u, w + off), to_map(u + 0.5, w + off)],
                       'speed': 0.3, 'start': 0.0})
    u_h = rnd.choice([-headland / 2.0, u_max + headland / 2.0])  # across a headland, repeatedly
    for k in range(4):
        a, b = (w_lo - 4.0, w_hi + 4.0) if k % 2 == 0 else (w_hi + 4.0, w_lo - 4.0)
        actors.append({'type': 'person', 'path': [to_map(u_h, a), to_map(u_h, b)],
                       'speed': round(rnd.uniform(0.7, 1.2), 2),
                       'start': round(rnd.uniform(0.0, 900.0), 1)})
    actors.append({'type': 'person', 'path': [to_map(road_u + 2.0, w_first + side * 25.0),
                                              to_map(road_u + 2.0, w_first + side * 5.0)],
                   'speed': 0.8, 'start': 0.0})
    actors.append({'type': 'box', 'position': to_map(-headland / 3.0, rnd.uniform(w_lo, w_hi)),
                   'size': [0.6, 0.4, 0.6], 'start': 0.0})
    return approach, actors


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seed', type=int, required=True)
    ap.add_argument('--out', required=True, help='map YAML to write')
    ap.add_argument('--scenario', help='also write a scenario over the map')
    ap.add_argument('--season', choices=['summer', 'winter'], default='summer')
    ap.add_argument('--duration', type=float, default=1800.0)
    ap.add_argument('--angle', type=float, help='row angle to the grid x axis, deg (drawn)')
    ap.add_argument('--family', action='store_true',
                    help='the semantic family: headland depth, hedges, people, approach')
    args = ap.parse_args(argv)
    rnd = random.Random(args.seed)
    layout = draw_layout(rnd, args.angle)
    name = 'generated_orchard_seed_%d' % args.seed
    family = draw_family(args.seed) if args.family else None
    m, extents = build_map(layout, rnd, name, family)
    with open(args.out, 'w') as f:
        f.write('# %s: drawn by scripts/lib/make_orchard.py --seed %d (rows at %.1f deg)\n'
                % (name, args.seed, layout['angle']))
        yaml.safe_dump(m, f, default_flow_style=None, sort_keys=False, width=100)
    if args.scenario:
        # No `start:`: the tractor stands at the start of the simulator's default route.
        # the map path relative to the scenario file (INTERFACES.md resolves it from there)
        rel = os.path.relpath(os.path.abspath(args.out),
                              os.path.dirname(os.path.abspath(args.scenario)))
        scen = {'map': rel, 'duration': args.duration, 'seed': args.seed,
                'season': args.season, 'actors': [], 'faults': []}
        if family:
            scen['approach'], scen['actors'] = family_scenario(layout, extents, family)
            scen['faults'] = [{'sensor': 'stereo', 'type': 'dropout',
                               'start': round(family['rnd'].uniform(100.0, 500.0), 1),
                               'duration': 5.0}]
        with open(args.scenario, 'w') as f:
            yaml.safe_dump(scen, f, default_flow_style=None, sort_keys=False)
    print('make_orchard: %s: %d rows in %d blocks at %.1f deg' % (
        args.out, len(m['rows']), len(layout['blocks']), layout['angle']))
    return 0


if __name__ == '__main__':
    sys.exit(main())
