#!/usr/bin/python3
"""Counts the JUnit results catkin's run_tests left behind and prints "N passed, M failed" as its last line.

gtest-*.xml hold the C++ cases; each rostest leaves rostest-*.xml (one case per <test> node: did it run and
report?) and rosunit-<test-name>.xml (the test node's own cases). A rostest whose test node reported no case
counts as a failure, so a test that dies before asserting anything cannot pass silently.
A run cut short (--incomplete WHY, e.g. by the timeout, which kills a gtest binary before it writes its XML and
starts no test after it) is a failure too, so it cannot pass on the results it did leave.
Exit status: 0 only if at least one case ran and none failed.
"""
import argparse
import glob
import os
import sys
import xml.etree.ElementTree as ET


def cases(path):
    """[(name, failure text or None)] of one JUnit file; an unreadable file is one failure."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        return [(os.path.basename(path), "unreadable result file: %s" % e)]
    out = []
    for tc in root.iter("testcase"):
        bad = tc.find("failure") if tc.find("failure") is not None else tc.find("error")
        name = "%s.%s" % (tc.get("classname", ""), tc.get("name", ""))
        out.append((name, None if bad is None else (bad.get("message") or bad.text or "failed").strip()))
    return out


def main(results_dir, incomplete=None):
    files = sorted(glob.glob(os.path.join(results_dir, "**", "*.xml"), recursive=True))
    passed, failed = [], []
    if incomplete:
        failed.append(("run_tests", "incomplete", incomplete))
    for f in files:
        base = os.path.basename(f)
        if base.startswith("rostest-"):
            continue  # judged below, through the test nodes' own files
        for name, failure in cases(f):
            (failed if failure else passed).append((base, name, failure))
    for f in files:
        base = os.path.basename(f)
        if not base.startswith("rostest-"):
            continue
        for name, failure in cases(f):
            test_name = name.split(".")[-1][len("test"):]
            unit = os.path.join(os.path.dirname(f), "rosunit-%s.xml" % test_name)
            unit_cases = cases(unit) if os.path.exists(unit) else []
            if not unit_cases:
                failed.append((base, name, failure or "the test node reported no test case"))
            elif failure and not any(c[1] for c in unit_cases):
                failed.append((base, name, failure))
    for base, name, failure in failed:
        print("FAILED %s: %s\n    %s" % (base, name, failure.splitlines()[0] if failure else ""))
    print("%d passed, %d failed" % (len(passed), len(failed)))
    return 0 if passed and not failed else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results_dir", nargs="?", default="build/test_results")
    parser.add_argument("--incomplete", help="why the run did not finish (counted as a failure)")
    args = parser.parse_args()
    sys.exit(main(args.results_dir, args.incomplete))
