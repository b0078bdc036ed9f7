"""Repository-level checks run by scripts/test (pytest, JUnit into the catkin results).

- the one Debian package list is what scripts/setup and docker/Dockerfile install from, and
  it covers every dependency of every package.xml (resolved through Debian's rosdep rules
  for ROS keys and docker/rosdep.yaml for system keys);
- catkin_lint finds nothing, clang-format finds nothing;
- the JUnit summariser behind scripts/test's last line counts correctly.
"""
import glob
import os
import subprocess
import sys
import time

import pytest
import yaml
from catkin_pkg.package import parse_package

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
LIST = os.path.join(ROOT, 'scripts', 'debian-packages.txt')
DEBIAN_ROSDEP = '/usr/share/python3-rosdep2/debian.yaml'


def package_list():
    with open(LIST) as f:
        return [line.split('#')[0].strip() for line in f if line.split('#')[0].strip()]


def workspace_packages():
    return {os.path.basename(os.path.dirname(p)): parse_package(os.path.dirname(p))
            for p in glob.glob(os.path.join(ROOT, 'src', '*', 'package.xml'))}


def rosdep_rules():
    rules = {}
    for path in (DEBIAN_ROSDEP, os.path.join(ROOT, 'docker', 'rosdep.yaml')):
        with open(path) as f:
            rules.update(yaml.safe_load(f))
    return rules


def debian_packages_for(key, rules):
    rule = rules.get(key)
    if rule is None:
        return None
    deb = rule.get('debian')
    if isinstance(deb, dict):  # per-codename rules
        deb = deb.get('bookworm', deb.get('*'))
    if isinstance(deb, dict):  # {packages: [...]}
        deb = deb.get('packages')
    return list(deb or [])


def test_list_has_no_duplicates():
    pkgs = package_list()
    assert len(pkgs) == len(set(pkgs)), sorted(p for p in pkgs if pkgs.count(p) > 1)


def test_setup_and_dockerfile_install_from_the_list():
    with open(os.path.join(ROOT, 'scripts', 'setup')) as f:
        setup = f.read()
    assert 'debian-packages.txt' in setup
    with open(os.path.join(ROOT, 'docker', 'Dockerfile')) as f:
        docker = f.read()
    assert 'FROM debian:bookworm' in docker
    assert 'COPY scripts/debian-packages.txt' in docker
    assert 'xargs apt-get install' in docker
    assert 'scripts/build' in docker


def test_list_covers_every_package_xml_dependency():
    ours = workspace_packages()
    assert ours, 'no packages under src/'
    rules = rosdep_rules()
    wanted = set(package_list())
    problems = []
    for name, pkg in sorted(ours.items()):
        deps = (pkg.buildtool_depends + pkg.build_depends + pkg.build_export_depends +
                pkg.exec_depends + pkg.test_depends)
        for dep in deps:
            if dep.name in ours:
                continue
            debs = debian_packages_for(dep.name, rules)
            if debs is None:
                problems.append('%s: no rosdep rule for key %r' % (name, dep.name))
                continue
            for deb in debs:
                if deb not in wanted:
                    problems.append('%s: %s -> Debian package %s is not in %s' %
                                    (name, dep.name, deb, os.path.relpath(LIST, ROOT)))
    assert not problems, '\n'.join(sorted(set(problems)))


def test_every_listed_package_is_installed():
    # The list names real Debian packages (a typo would make scripts/setup fail on a new box).
    out = subprocess.run(['dpkg-query', '-W', '-f=${Package} ${db:Status-Abbrev}\n'] +
                         package_list(), capture_output=True, text=True).stdout
    installed = {line.split()[0] for line in out.splitlines() if line.split()[1:2] == ['ii']}
    assert set(package_list()) <= installed, sorted(set(package_list()) - installed)


def test_setup_is_fast_when_nothing_is_missing():
    start = time.time()
    out = subprocess.run([os.path.join(ROOT, 'scripts', 'setup')], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert 'all %d Debian packages present' % len(package_list()) in out.stdout
    assert time.time() - start < 5.0


def test_catkin_lint_is_clean():
    out = subprocess.run(['catkin_lint', '-W2', os.path.join(ROOT, 'src')], capture_output=True,
                         text=True)
    lines = [l for l in (out.stdout + out.stderr).splitlines()
             if ': error:' in l or ': warning:' in l or ': notice:' in l]
    assert out.returncode == 0 and not lines, '\n'.join(lines)


def test_clang_format_is_clean():
    files = [p for ext in ('cpp', 'hpp', 'h')
             for p in glob.glob(os.path.join(ROOT, 'src', '**', '*.' + ext), recursive=True)]
    assert files
    out = subprocess.run(['clang-format', '--dry-run', '-Werror',
                          '--style=file:' + os.path.join(ROOT, '.clang-format')] + files,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[:4000]


def test_workspace_links_to_src():
    link = os.path.join(ROOT, 'catkin_ws', 'src')
    assert os.path.islink(link) and os.readlink(link) == '../src'


def test_launch_files_reach_siblings_with_dirname():
    for path in glob.glob(os.path.join(ROOT, 'launch', '*.launch')):
        with open(path) as f:
            text = f.read()
        for sibling in ('maps/', 'rviz/'):
            for line in text.splitlines():
                if sibling in line and '.yaml' in line or sibling in line and '.rviz' in line:
                    assert '$(dirname)' in line, '%s: %s' % (path, line.strip())


JUNIT_GTEST = """<?xml version="1.0"?>
<testsuites tests="3" failures="1" errors="0">
  <testsuite name="A" tests="3" failures="1">
    <testcase name="one" classname="A"/>
    <testcase name="two" classname="A"><failure message="x"/></testcase>
    <testcase name="three" classname="A"><skipped/></testcase>
  </testsuite>
</testsuites>"""
JUNIT_ROSTEST_NO_CASES = """<?xml version="1.0"?>
<testsuite tests="1" errors="1" failures="0" name="broken"></testsuite>"""


def run_summary(tmp_path, files):
    d = tmp_path / 'build' / 'pkg' / 'test_results' / 'pkg'
    d.mkdir(parents=True)
    for i, text in enumerate(files):
        (d / ('t%d.xml' % i)).write_text(text)
    out = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'lib', 'junit_summary.py'),
                          str(tmp_path / 'build')], capture_output=True, text=True)
    return out.returncode, out.stdout.strip().splitlines()[-1]


def test_junit_summary_counts_cases_not_suite_totals(tmp_path):
    rc, last = run_summary(tmp_path, [JUNIT_GTEST])
    assert last == '1 passed, 1 failed, 1 skipped'
    assert rc == 1


def test_junit_summary_counts_a_suite_that_never_ran(tmp_path):
    rc, last = run_summary(tmp_path, [JUNIT_ROSTEST_NO_CASES])
    assert last == '0 passed, 1 failed'
    assert rc == 1


def test_junit_summary_passes_clean_results(tmp_path):
    ok = JUNIT_GTEST.replace('<failure message="x"/>', '').replace('<skipped/>', '')
    rc, last = run_summary(tmp_path, [ok])
    assert (rc, last) == (0, '3 passed, 0 failed')


def test_junit_summary_counts_tests_that_never_built(tmp_path):
    ok = JUNIT_GTEST.replace('<failure message="x"/>', '').replace('<skipped/>', '')
    d = tmp_path / 'build' / 'pkg' / 'test_results' / 'pkg'
    d.mkdir(parents=True)
    (d / 't.xml').write_text(ok)
    out = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'lib', 'junit_summary.py'),
                          str(tmp_path / 'build'), '--extra-failures', '2'],
                         capture_output=True, text=True)
    assert out.returncode == 1
    assert out.stdout.strip().splitlines()[-1] == '3 passed, 2 failed'
