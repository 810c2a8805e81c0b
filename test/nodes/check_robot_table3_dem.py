#!/usr/bin/python3
"""robot_table3.launch dem:=... friction_table:=...: Table III gains the DEM row (the mean of the repeats, each
repeat's own row), stance.csv traces every row's foot, and the variable row uses the given mu(theta) table."""
import csv
import os
import subprocess
import unittest

import rospy
import rostest

import gh_test_util as util


class RobotTable3Dem(unittest.TestCase):
    def test_the_dem_row_joins_table3(self):
        out = util.temp_path("table3_dem")
        args = ["roslaunch", "granular_hopper", "robot_table3.launch", "out:=" + out, "plots:=false", "search:=false",
                "dem:=" + util.package_path("test", "config", "robot_dem_tiny.yaml"),
                "friction_table:=" + util.package_path("test", "config", "friction_table.yaml")]
        p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, timeout=140)
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertIn("sim. (DEM bed)", p.stdout)
        self.assertIn("closer to the DEM:", p.stdout)
        self.assertIn("0.346 at 30 deg", p.stdout)  # the file's table, not the config's
        with open(os.path.join(out, "table3.csv")) as f:
            rows = {r["condition"]: r for r in csv.DictReader(f)}
        self.assertEqual(sorted(rows), ["dem", "experiment", "fixed", "variable"])
        dem = rows["dem"]
        self.assertTrue(0.0 < float(dem["efficiency"]) < 1.0, dem)
        self.assertGreater(float(dem["sinkage_m"]), 0.0)
        self.assertGreater(float(dem["peak_foot_force_N"]), 13.0)  # more than the robot's weight
        self.assertLessEqual(float(dem["foot_pitch_min_deg"]), float(dem["foot_pitch_max_deg"]))
        with open(os.path.join(out, "stance.csv")) as f:
            stance = list(csv.DictReader(f))
        self.assertEqual({r["condition"] for r in stance}, {"fixed", "variable", "dem"})
        on_grains = [r for r in stance if r["condition"] == "dem"]
        self.assertGreater(len(on_grains), 100)
        self.assertTrue(any(float(r["foot_normal_N"]) > 13.0 for r in on_grains))


if __name__ == "__main__":
    rospy.init_node("check_robot_table3_dem")
    rostest.rosrun("granular_hopper", "check_robot_table3_dem", RobotTable3Dem)
