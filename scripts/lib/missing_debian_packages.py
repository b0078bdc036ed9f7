#!/usr/bin/python3
"""Prints the Debian packages that package.xml dependencies resolve to but that are missing
from scripts/debian-packages.txt (the rule scripts/tests/test_repository.py enforces).
With --add, appends them to the list's rosdep section, sorted."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.realpath(__file__)), '..', 'tests'))
import test_repository as t  # noqa: E402

MARK = '#     scripts/tests/test_repository.py keeps this section complete\n'


def missing():
    ours, rules, wanted = t.workspace_packages(), t.rosdep_rules(), set(t.package_list())
    need = set()
    for pkg in ours.values():
        for d in (pkg.buildtool_depends + pkg.build_depends + pkg.build_export_depends +
                  pkg.exec_depends + pkg.test_depends):
            if d.name not in ours:
                need.update(x for x in (t.debian_packages_for(d.name, rules) or [])
                            if x not in wanted)
    return sorted(need)


def main():
    need = missing()
    print('\n'.join(need) if need else 'nothing missing')
    if need and '--add' in sys.argv:
        text = open(t.LIST).read()
        head, rest = text.split(MARK, 1)
        section, tail = rest.split('\n\n', 1)
        lines = sorted(set(section.split('\n')) | set(need))
        open(t.LIST, 'w').write(head + MARK + '\n'.join(lines) + '\n\n' + tail)


if __name__ == '__main__':
    main()
