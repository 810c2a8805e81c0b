#!/usr/bin/python3
"""robot_table3.launch writes table3.csv (experiment, fixed, variable) and the angle search, and prints Table III."""
import csv
import os
import subprocess
import unittest

import rospy
import rostest

import gh_test_util as util


class RobotTable3(unittest.TestCase):
    def test_launch_writes_table3_and_the_search(self):
        out = util.temp_path("table3")
        p = subprocess.run(["roslaunch", "granular_hopper", "robot_table3.launch", "out:=" + out, "plots:=false"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=100)
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertIn("Table III", p.stdout)
        with open(os.path.join(out, "table3.csv")) as f:
            rows = {r["condition"]: r for r in csv.DictReader(f)}
        self.assertEqual(sorted(rows), ["experiment", "fixed", "variable"])
        self.assertEqual(float(rows["experiment"]["efficiency"]), 0.35)
        fixed, variable = float(rows["fixed"]["efficiency"]), float(rows["variable"]["efficiency"])
        self.assertTrue(0.0 < variable < fixed < 1.0, (fixed, variable))  # the paper's ordering
        self.assertGreater(abs(float(rows["variable"]["slip_m"])), abs(float(rows["fixed"]["slip_m"])))
        self.assertTrue(os.path.getsize(os.path.join(out, "search.csv")) > 0)


if __name__ == "__main__":
    rospy.init_node("check_robot_table3")
    rostest.rosrun("granular_hopper", "check_robot_table3", RobotTable3)
