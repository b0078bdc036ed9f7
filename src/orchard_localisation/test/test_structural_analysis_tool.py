"""The structural analysis command-line tool (INTERFACES.md "Structural analysis tool").

Runs the built tool (STRUCTURAL_ANALYSIS) with --json and checks keys and values for the
chapter's tractor model (SPEC.md section 3), its variants and its error exits.
"""
import json
import os
import subprocess

import pytest

TOOL = os.environ.get('STRUCTURAL_ANALYSIS', 'structural_analysis')
KEYS = {'redundancy', 'mso_sets', 'isolability_classes', 'detectable', 'residuals'}


def run(tmp_path, *args):
    out = tmp_path / 'sa.json'
    proc = subprocess.run([TOOL, *args, '--json', str(out)], capture_output=True, text=True,
                          timeout=30)
    return proc, (json.loads(out.read_text()) if proc.returncode == 0 else None)


def test_default_model_between_rows(tmp_path):
    proc, data = run(tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert set(data) == KEYS
    assert data['redundancy'] == 5
    assert len(data['mso_sets']) == 104
    assert ['c3', 'm1', 'm2', 'm4'] in data['mso_sets']
    assert sorted(data['detectable']) == sorted(
        ['c%d' % i for i in range(1, 7)] + ['m%d' % i for i in range(1, 8)])
    for fault in ('c3', 'c6', 'm4', 'm5', 'm6', 'm7'):
        assert [fault] in data['isolability_classes']
    # a partition of the detectable faults
    flat = [f for c in data['isolability_classes'] for f in c]
    assert sorted(flat) == sorted(data['detectable'])
    assert list(data['residuals']) == ['r%d' % (i + 1) for i in range(len(data['residuals']))]
    for constraints in data['residuals'].values():
        assert constraints in data['mso_sets']
    assert 'structural redundancy: 5' in proc.stdout


def test_headland_and_sensor_sets(tmp_path):
    _, data = run(tmp_path, '--semantic', 'headland')
    assert data['redundancy'] == 2
    assert all(not {'m5', 'm6', 'm7'} & set(s) for s in data['mso_sets'])
    assert 'c6' not in data['detectable']
    _, data = run(tmp_path, '--available', 'encoder,steering,gyro,laser')
    assert data['redundancy'] == 4
    _, data = run(tmp_path, '--available', 'encoder,steering')
    assert data == {'redundancy': 0, 'mso_sets': [], 'isolability_classes': [],
                    'detectable': [], 'residuals': {}}


def test_errors_exit_2(tmp_path):
    proc, _ = run(tmp_path, '--available', 'encoder,lidar')
    assert proc.returncode == 2
    assert "unknown sensor 'lidar'" in proc.stderr
    proc, _ = run(tmp_path, '--semantic', 'orchard')
    assert proc.returncode == 2 and "'orchard'" in proc.stderr
    proc, _ = run(tmp_path, '--bogus')
    assert proc.returncode == 2
    bad = tmp_path / 'bad.yaml'
    bad.write_text('unknowns: [x]\nconstraints:\n  - {name: e1, variables: [y]}\n')
    proc, _ = run(tmp_path, '--model', str(bad))
    assert proc.returncode == 2
    assert str(bad) in proc.stderr and 'constraints[0].variables[0]' in proc.stderr
    assert "= 'y'" in proc.stderr


def test_residual_report(tmp_path):
    """--residuals: the shipped generators with their plans and derived signatures, and
    the share of sensor sets x semantic states whose residuals reach the structure's
    isolability (the JSON is unchanged)."""
    config = os.path.join(os.path.dirname(__file__), '..', 'config')
    proc, data = run(tmp_path, '--residuals', os.path.join(config, 'residuals.yaml'))
    assert proc.returncode == 0, proc.stderr
    assert set(data) == KEYS and data['redundancy'] == 5  # still the chapter's model
    out = proc.stdout
    assert 'turn_gyro_wheels [m1, m4, c7] sequential: dL <- m1, rho_b <- c7; residual m4' in out
    assert 'signature {gps}; design fault responses' in out  # gps_innovation, derived
    assert 'of 155' in out
    proc, _ = run(tmp_path, '--residuals', '/nonexistent/residuals.yaml')
    assert proc.returncode == 2 and '/nonexistent' in proc.stderr
