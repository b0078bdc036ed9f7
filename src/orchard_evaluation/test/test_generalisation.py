"""The localiser on orchards other than the default one, and the scenario check of
scripts/demo (check_scenario).

Orchards from scripts/lib/make_orchard.py (rows at other angles, spacings, canopies and gaps):
the development seeds 101-103, on which the localiser's generalisation was worked on (the
benchmark reports the held-out seeds 201-206 besides). Fault-free, in-process
(evaluate_localisation): no false alarm, lateral error within the 3 cm of the chapter's
figures. A GPS ramp of the randomised suite isolated to the GPS. The scenario check: a scenario's own map and mission are what the stack gets, --map
replaces the map, and bad input names file, field and value.
"""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..'))
EVALUATE = os.environ.get('EVALUATE_LOCALISATION', 'evaluate_localisation')
CHECK = os.environ.get('CHECK_SCENARIO', 'check_scenario')
MAKE = os.path.join(ROOT, 'scripts', 'lib', 'make_orchard.py')


def make(tmp_path, seed, season='summer', duration=200.0):
    m = tmp_path / ('orchard_%d.yaml' % seed)
    s = tmp_path / ('orchard_%d_%s.yaml' % (seed, season))
    subprocess.run([sys.executable, MAKE, '--seed', str(seed), '--out', str(m), '--scenario',
                    str(s), '--season', season, '--duration', str(duration)], check=True,
                   capture_output=True)
    return m, s


def check(*args):
    proc = subprocess.run([CHECK, '--repo-root', ROOT, *args], capture_output=True, text=True,
                          timeout=60)
    values = {}
    for line in proc.stdout.splitlines():
        k, _, v = line.partition('=')
        values[k] = v.strip("'")
    return proc, values


@pytest.mark.parametrize('seed', [101, 102, 103])
def test_no_false_alarm_and_centimetre_lateral_error_on_other_orchards(tmp_path, seed):
    _, scenario = make(tmp_path, seed)
    out = tmp_path / 'loc.json'
    proc = subprocess.run([EVALUATE, '--scenario', str(scenario), '--json', str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = json.loads(out.read_text())['runs'][0]['variants']['supervised']
    assert run['outside_fault_time'] > 150.0
    assert run['false_alarms'] == 0, proc.stdout[-3000:]
    assert run['lateral_rmse'] < 0.03
    assert run['heading_rmse_deg'] < 0.5


def test_a_gps_ramp_across_a_dense_lane_excludes_the_gps_and_keeps_the_laser(tmp_path):
    """Run r09 of the randomised suite (seed 1000, winter): a GPS ramp across a dense lane
    alarms only the lateral GPS-laser comparison. The GPS's ramp mode explains that with
    fewer silent residuals than the laser's, so the GPS is excluded, the rows keep the
    estimate, and the error stays below that of the EKFs that follow the ramp."""
    out = tmp_path / 'ramp.json'
    proc = subprocess.run([EVALUATE, '--suite', 'random', '--only', 'r09_gps_ramp_w', '--json',
                           str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    runs = json.loads(out.read_text())['runs']
    assert len(runs) == 1
    variants = runs[0]['variants']
    fault = variants['supervised']['faults'][0]
    assert fault['type'] == 'ramp' and fault['detected'], proc.stdout[-3000:]
    assert fault['excluded'] == ['gps'], proc.stdout[-3000:]
    assert variants['supervised']['false_exclusions'] == 0
    for other in ('unsupervised', 'gated'):
        assert fault['worst_lateral'] < variants[other]['faults'][0]['worst_lateral'], other


def test_the_stack_gets_the_scenarios_own_map_and_mission(tmp_path):
    m, s = make(tmp_path, 101)
    proc, v = check('--scenario', str(s), '--mission-out', str(tmp_path / 'm.yaml'))
    assert proc.returncode == 0, proc.stderr
    assert v['world_map'] == str(m) and v['stack_map'] == str(m)
    assert v['mission'] == ''  # the default serpentine of that map
    assert int(v['tasks']) >= 2 * 8 - 1 - 2  # lanes and the turns between them
    assert len(v['start'].split()) == 3
    # another a-priori map (a staged map error): the world stays the scenario's
    other = os.path.join(ROOT, 'maps', 'default_orchard.yaml')
    proc, v = check('--scenario', str(s), '--map', other)
    assert proc.returncode == 0, proc.stderr
    assert v['world_map'] == str(m) and v['stack_map'] == other
    # an inline mission is written out for the mission node
    text = s.read_text() + 'mission: {tasks: [{lane: "a01|a02"}]}\n'
    inline = tmp_path / 'inline.yaml'
    inline.write_text(text)
    proc, v = check('--scenario', str(inline), '--mission-out', str(tmp_path / 'm.yaml'))
    assert proc.returncode == 0, proc.stderr
    assert v['mission'] == str(tmp_path / 'm.yaml') and v['tasks'] == '1'
    assert 'a01|a02' in (tmp_path / 'm.yaml').read_text()


def test_a_bad_scenario_names_file_field_and_value(tmp_path):
    _, s = make(tmp_path, 101)
    bad = tmp_path / 'bad.yaml'
    bad.write_text(s.read_text() + 'mission: {tasks: [{lane: "a01|z99"}]}\n')
    proc, _ = check('--scenario', str(bad), '--mission-out', str(tmp_path / 'm.yaml'))
    assert proc.returncode == 2
    assert 'bad.yaml' in proc.stderr and 'z99' in proc.stderr and 'lane' in proc.stderr
    bad.write_text(s.read_text().replace('season: summer', 'season: autumn'))
    proc, _ = check('--scenario', str(bad))
    assert proc.returncode == 2
    assert 'season' in proc.stderr and 'autumn' in proc.stderr
    proc, _ = check('--scenario', str(s), '--map', str(tmp_path / 'missing.yaml'))
    assert proc.returncode == 2 and 'missing.yaml' in proc.stderr
