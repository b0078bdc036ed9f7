"""The semantic supervisor against a wrong a-priori map (semantic_map_check, in-process).

The world of scenarios/map_errors/grubbed_rows.yaml has rows d03 and d04 grubbed out; the
stack believes maps/default_orchard.yaml. The map-free observer must see open ground there
and the supervisor flag the map: inconsistent on > 80 % of the changed frames from 2 s after
entering (the benchmark measures 86.7 %: the 2 s inconsistency hold plus the observer's lag
at each of the three lane entries), the observer's state compatible with the world's
(headland or open field on open ground) on > 85 % (measured 89.3 %), and well ahead of the
"map says" baseline, which is wrong on every changed frame. Where the map is right (the default
scenario with its own map) the supervisor stays consistent on >= 99 % of the frames (measured
100 %). The other way round (scenarios/map_errors/row_planted.yaml: the world is the default
orchard, the map the grubbed-rows world; winter, a seed no parameter was chosen on) the rows
the map lacks must be flagged and seen as dense trees on >= 95 % of the changed frames, the
issue's targets (measured 100 % and 97.9 %). That the observer's input reads no map is a gtest of orchard_semantic
(RowLines.TheFrameDoesNotDependOnAnythingButTheSensors).
"""
import json
import os
import subprocess

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..'))
TOOL = os.environ.get('SEMANTIC_MAP_CHECK', 'semantic_map_check')
DEFAULT_MAP = os.path.join(ROOT, 'maps', 'default_orchard.yaml')


def run(tmp_path, scenario, apriori=None, duration=470.0, route='map'):
    js = tmp_path / (os.path.basename(scenario) + '.json')
    cmd = [TOOL, '--scenario', os.path.join(ROOT, scenario), '--json', str(js), '--quiet',
           '--duration', str(duration), '--route', route]
    if apriori:
        cmd += ['--map', apriori]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    print(proc.stdout)
    with open(js) as f:
        return json.load(f)


def test_grubbed_rows_are_flagged_and_seen_as_open_ground(tmp_path):
    ev = run(tmp_path, 'scenarios/map_errors/grubbed_rows.yaml', DEFAULT_MAP)
    assert ev['changed_areas'] >= 3  # lanes d02|d03, d03|d04 and d04|d05 of the map
    assert ev['flagged']['value'] > 0.80
    assert ev['follows_world_compatible']['value'] > 0.85
    # "map says" is wrong on every changed frame; the observer is not
    assert ev['follows_world_compatible']['frames'] > 3000


def test_rows_the_map_lacks_are_flagged_and_seen_as_trees(tmp_path):
    grubbed = os.path.join(ROOT, 'maps', 'map_errors', 'grubbed_rows.yaml')
    ev = run(tmp_path, 'scenarios/map_errors/row_planted.yaml', grubbed, route='world')
    assert ev['changed_areas'] >= 3  # the world's lanes d02|d03, d03|d04 and d04|d05
    assert ev['flagged']['value'] >= 0.95
    assert ev['follows_world']['value'] >= 0.95
    assert ev['consistent_where_right']['value'] >= 0.99
    # the map says open field over a third of the run: "map says" is wrong there
    assert ev['accuracy_map_says']['value'] < 0.7 < ev['accuracy_observer']['value']


def test_a_right_map_stays_consistent(tmp_path):
    ev = run(tmp_path, 'scenarios/default.yaml', None, duration=300.0)
    assert ev['flagged']['frames'] == 0
    assert ev['consistent_where_right']['value'] >= 0.99
    assert ev['accuracy_map_says']['value'] == 1.0
    assert ev['accuracy_observer']['value'] > 0.94  # held-out benchmark: 97.4 %


def test_bad_input_names_the_file(tmp_path):
    proc = subprocess.run([TOOL, '--scenario', os.path.join(ROOT, 'scenarios', 'default.yaml'),
                           '--map', str(tmp_path / 'missing.yaml'), '--quiet'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert 'missing.yaml' in proc.stderr
    proc = subprocess.run([TOOL, '--scenario', os.path.join(ROOT, 'scenarios', 'default.yaml'),
                           '--route', 'nowhere', '--quiet'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
