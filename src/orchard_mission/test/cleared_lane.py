"""Checks of lane c01|c02 in the world maps/map_errors/cherry_cleared.yaml, shared by the
closed-loop rostest (check_mission_run.py, case cherry_cleared) and the bag-replay rostest
(check_map_error_replay.py).

The world has the north half of cherry rows c01 and c02 cleared (last trees at y = 35, its
row-end band to 37, its treatment area to 36.5); the stack's map maps/default_orchard.yaml has
them up to y = 70 (row-end band 67..72, headland beyond). Driving the lane north, asserted
with the ground truth:
  - where the map is right (y 5..30): /semantic/state consistent on >= 99 % (issue 14's
    target) and the sprayer working: on in >= 50 % of the messages (it is off while the
    mission halts for an obstacle; measured 90-100 %), and row lines fused (rows_fused on
    >= 90 % of /localisation/supervisor: the localiser uses them where they are right);
  - from 2 s after entering the cleared ground (y > 37) to the map's row-end band (y 67):
    inconsistent, row_features_trusted false, rows_fused false on /localisation/supervisor
    (the localiser fuses no row line), and the state open ground (open field or headland, compatible
    with the world's open field), each on >= 95 % of the messages (issue 14's target);
  - the sprayer on where the world has no trees to treat (y > 36.5) for at most 0.5 s
    (issue 14's border tolerance);
  - consistent again within the supervisor's recovery_hold (orchard_semantic
    config/semantic_supervisor.yaml, read here) + 2 s of the map saying headland (y > 72).
"""
import bisect
import os

import yaml
from orchard_msgs.msg import SemanticState

TREATMENT_END = 36.5  # the world's treatment area
CLEARED_FROM = 37.0   # the world's open ground (past its row-end band)
MAP_ROW_END = 67.0    # the map's row-end band starts: the map is less wrong from here
MAP_HEADLAND = 72.0   # the map says headland: right again
SETTLE = 2.0          # issue 14: flagged from 2 s after entering the changed area
with open(os.path.join(os.path.dirname(os.path.realpath(__file__)), '..', '..',
                       'orchard_semantic', 'config', 'semantic_supervisor.yaml')) as f:
    RECOVERY = yaml.safe_load(f)['recovery_hold'] + 2.0  # + the observer's lag


def check(tc, name, truth, semantic, loc, sprayer, mission=()):
    """truth: [(t, y)] in time order; semantic: SemanticState and loc:
    LocalisationSupervisorState messages; sprayer: [(t, on)] in time order; mission:
    MissionState messages (printed where the sprayer is off in the trees). tc: the
    unittest.TestCase that asserts."""
    tt = [t for t, _ in truth]

    def y_at(t):
        return truth[max(bisect.bisect_right(tt, t) - 1, 0)][1]

    def first(y):
        return min(t for t, yy in truth if yy > y)

    def frac(xs, f):
        return sum(1 for x in xs if f(x)) / float(len(xs))

    stamp = lambda m: m.header.stamp.to_sec()  # noqa: E731
    tc.assertGreater(truth[-1][1], 78.0, 'did not reach the north headland')
    tc.assertTrue(semantic and loc and sprayer,
                  'no /semantic/state, /localisation/supervisor or sprayer messages')
    entered, left, headland = first(CLEARED_FROM), first(MAP_ROW_END), first(MAP_HEADLAND)
    trees = [m for m in semantic if 5.0 < y_at(stamp(m)) < 30.0]
    changed = [m for m in semantic if entered + SETTLE <= stamp(m) < left]
    changed_loc = [m for m in loc if entered + SETTLE <= stamp(m) < left]
    tc.assertTrue(trees and changed and changed_loc)
    consistent_trees = frac(trees, lambda m: m.consistent)
    trees_loc = [m for m in loc if 5.0 < y_at(stamp(m)) < 30.0]
    tc.assertTrue(trees_loc)
    rows_in_trees = frac(trees_loc, lambda m: m.rows_fused)
    flagged = frac(changed, lambda m: not m.consistent)
    untrusted = frac(changed, lambda m: not m.row_features_trusted)
    rows_off = frac(changed_loc, lambda m: not m.rows_fused)
    open_ground = frac(changed, lambda m: m.state in (SemanticState.OPEN_FIELD,
                                                      SemanticState.HEADLAND))
    spray_trees = frac([s for s in sprayer if 5.0 < y_at(s[0]) < 30.0], lambda s: s[1])
    off_in_trees = [round(y_at(t), 1) for t, on in sprayer if not on and 5.0 < y_at(t) < 30.0]
    if off_in_trees:
        print('%s: sprayer off in the trees at y = %s' % (name, off_in_trees[::5]))
        modes = {}
        for m in semantic:
            if 5.0 < y_at(stamp(m)) < 30.0:
                modes[(m.state, m.consistent)] = modes.get((m.state, m.consistent), 0) + 1
        print('%s: semantic states in the trees %s' % (name, modes))
        why = {}
        for m in mission:
            if 5.0 < y_at(stamp(m)) < 30.0 and 'spray' not in m.allowed_services:
                k = (m.mode, m.obstacle_behaviour, round(y_at(stamp(m))))
                why[k] = why.get(k, 0) + 1
        print('%s: mission where spraying is not allowed in the trees %s' % (name, why))
    on_outside = sum(t1 - t0 for (t0, on), (t1, _) in zip(sprayer, sprayer[1:])
                     if on and y_at(t0) > TREATMENT_END)
    last_on = max([y_at(t) for t, on in sprayer if on] or [float('nan')])
    declared = [stamp(m) for m in semantic if stamp(m) >= entered and not m.consistent]
    back = [stamp(m) for m in semantic if stamp(m) > headland and m.consistent]
    nan = float('nan')
    print('%s: consistent in the trees %.3f, row lines fused there %.3f, sprayer on there '
          '%.3f; cleared area (%.1f .. %.1f s): inconsistent %.3f, row features untrusted %.3f, '
          'no row line fused %.3f, open ground seen %.3f, declared %.1f s after entering; '
          'sprayer on where the world has no trees %.2f s, last on at y = %.2f; consistent '
          'again %.1f s after the map says headland' % (
              name, consistent_trees, rows_in_trees, spray_trees, entered - tt[0],
              left - tt[0], flagged, untrusted, rows_off, open_ground,
              (declared[0] - entered) if declared else nan, on_outside, last_on,
              (back[0] - headland) if back else nan))
    tc.assertGreaterEqual(consistent_trees, 0.99, 'inconsistent where the map is right')
    tc.assertGreaterEqual(rows_in_trees, 0.9, 'no row lines fused where the map is right')
    tc.assertGreaterEqual(spray_trees, 0.5, 'the sprayer did not work in the trees')
    tc.assertGreaterEqual(flagged, 0.95, 'the wrong map was not flagged')
    tc.assertGreaterEqual(untrusted, 0.95, 'row features still trusted on the wrong map')
    tc.assertGreaterEqual(rows_off, 0.95, 'the localiser still fuses row lines')
    tc.assertGreaterEqual(open_ground, 0.95, 'the observer did not see open ground')
    tc.assertLessEqual(on_outside, 0.5, 'sprayer on where the world has no trees')
    tc.assertTrue(back and back[0] - headland <= RECOVERY, 'no recovery in the headland')
