"""train_semantic and evaluate_semantic on small CSVs: a model is written, loads and classifies;
bad input is reported with the file and the line (run by catkin_run_tests_target)."""
import json
import os
import random
import subprocess

import pytest

TRAIN = os.environ.get('TRAIN_SEMANTIC', 'train_semantic')
EVALUATE = os.environ.get('EVALUATE_SEMANTIC', 'evaluate_semantic')
NAMES = ['open_field', 'headland', 'dense_trees', 'sparse_trees', 'end_of_row']


def write_run(path, seed, bad_line=None):
    """A tour at 37.5 Hz through headland -> dense -> end of row -> headland -> sparse, 8 s
    each; two features whose state means are 4 noise sigmas apart (well separable), plus
    motion."""
    rng = random.Random(seed)
    means = {2: (0.0, 10.0), 3: (4.0, 2.0), 5: (8.0, 6.0), 4: (12.0, 14.0)}
    lines = ['t,label,y_a,y_b,speed,yaw_rate']
    t = 0.0
    for z in (2, 3, 5, 2, 4):
        for _ in range(300):
            a = means[z][0] + rng.gauss(0.0, 1.0)
            b = means[z][1] + rng.gauss(0.0, 1.0)
            lines.append('%.6f,%s,%.6f,%.6f,1.5,%.3f' % (t, NAMES[z - 1], a, b,
                                                          0.3 if z == 2 else 0.0))
            t += 1.0 / 37.5
    if bad_line is not None:
        lines[bad_line] = lines[bad_line].replace('1.5', 'fast', 1)
    with open(path, 'w') as f:
        f.write('\n'.join(lines) + '\n')


def test_trains_a_model_that_loads_and_beats_chance(tmp_path):
    train = [str(tmp_path / 'a.csv'), str(tmp_path / 'b.csv')]
    write_run(train[0], 1)
    write_run(train[1], 2)
    held = str(tmp_path / 'held.csv')
    write_run(held, 3)
    model = str(tmp_path / 'model.yaml')
    r = subprocess.run([TRAIN, '--samples', train[0], '--samples', train[1], '--out', model,
                        '--quiet'], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert 'y_a' in r.stdout and 'levels' in r.stdout  # the quantiser design is printed
    with open(model) as f:
        text = f.read()
    assert text.startswith('#')  # provenance header
    # Same input -> the same file (reproducible training).
    model2 = str(tmp_path / 'model2.yaml')
    subprocess.run([TRAIN, '--samples', train[0], '--samples', train[1], '--out', model2,
                    '--quiet'], check=True, capture_output=True, timeout=60)
    with open(model2) as f:
        assert f.read() == text
    js = str(tmp_path / 'eval.json')
    r = subprocess.run([EVALUATE, '--model', model, '--train', train[0], '--train', train[1],
                        '--samples', held, '--json', js], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    with open(js) as f:
        ev = json.load(f)
    for k in ('automaton', 'frame_classifier', 'kde_naive_bayes'):
        assert ev[k]['frames'] == 1500
        assert ev[k]['changes'] == 4
    # Features 4 sigma apart: a per-frame Bayes error of about 2 Phi(-2) = 4.6 % per feature,
    # far less with two; the automaton must be at least near-perfect on 8 s segments.
    assert ev['automaton']['accuracy'] > 0.97
    assert ev['kde_naive_bayes']['accuracy'] > 0.9
    assert ev['automaton']['detected'] == 4
    assert ev['automaton']['delay_max'] < 1.0


def test_bad_csv_line_is_named(tmp_path):
    bad = str(tmp_path / 'bad.csv')
    write_run(bad, 1, bad_line=17)
    r = subprocess.run([TRAIN, '--samples', bad, '--out', str(tmp_path / 'm.yaml')],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert 'bad.csv' in r.stderr and '18' in r.stderr and 'fast' in r.stderr, r.stderr
    assert not os.path.exists(str(tmp_path / 'm.yaml'))


def test_model_that_does_not_load_is_named(tmp_path):
    csv = str(tmp_path / 'a.csv')
    write_run(csv, 1)
    model = str(tmp_path / 'broken.yaml')
    with open(model, 'w') as f:
        f.write('features: 3\n')
    r = subprocess.run([EVALUATE, '--model', model, '--train', csv, '--samples', csv],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert 'broken.yaml' in r.stderr, r.stderr


def test_unknown_feature_is_named(tmp_path):
    csv = str(tmp_path / 'a.csv')
    write_run(csv, 1)
    r = subprocess.run([TRAIN, '--samples', csv, '--out', str(tmp_path / 'm.yaml'),
                        '--features', 'y_a,y_nope'], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert 'y_nope' in r.stderr, r.stderr


if __name__ == '__main__':
    pytest.main([__file__])
