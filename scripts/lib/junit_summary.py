#!/usr/bin/python3
"""Counts test cases in every JUnit XML file under a directory and prints the failures and,
as the last line, "N passed, M failed[, K skipped]". Exits 1 if any failed or none ran.

Test cases are counted one by one (<testcase> elements), so gtest files, whose suites repeat
the totals, are not counted twice as catkin_test_results' summary does.
"""
import os
import sys
import xml.etree.ElementTree as ET


def main(top, extra_failures=0):
    passed = failed = skipped = 0
    failures = ['%d package(s) whose tests did not build or run' % extra_failures] \
        if extra_failures else []
    failed += extra_failures
    for dirpath, _, files in os.walk(top):
        for name in sorted(files):
            if not name.endswith('.xml') or 'test_results' not in dirpath:
                continue
            path = os.path.join(dirpath, name)
            try:
                root = ET.parse(path).getroot()
            except ET.ParseError as e:
                failed += 1
                failures.append('%s: unreadable JUnit file (%s)' % (path, e))
                continue
            cases = list(root.iter('testcase'))
            if not cases and root.tag in ('testsuite', 'testsuites'):
                # A suite with errors but no cases (e.g. a test that never ran) is a failure.
                if int(root.get('errors', 0) or 0) + int(root.get('failures', 0) or 0) > 0:
                    failed += 1
                    failures.append('%s: suite reports errors without test cases' % path)
                continue
            for c in cases:
                label = '%s.%s' % (c.get('classname', ''), c.get('name', ''))
                if c.find('failure') is not None or c.find('error') is not None:
                    failed += 1
                    failures.append('%s (%s)' % (label, os.path.relpath(path, top)))
                elif c.find('skipped') is not None or c.get('status') == 'notrun':
                    skipped += 1
                else:
                    passed += 1
    for f in failures:
        print('FAILED: ' + f)
    line = '%d passed, %d failed' % (passed, failed)
    if skipped:
        line += ', %d skipped' % skipped
    print(line)
    return 1 if failed or passed == 0 else 0


if __name__ == '__main__':
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('top', nargs='?', default='.')
    ap.add_argument('--extra-failures', type=int, default=0,
                    help='failures that left no JUnit file (e.g. a test that did not build)')
    a = ap.parse_args()
    sys.exit(main(a.top, a.extra_failures))
