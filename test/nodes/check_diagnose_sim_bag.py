#!/usr/bin/python3
"""hop.launch's bag, diagnosed without --model (the model comes from the bag's /granular_hopper/config), is
consistent: the model explains its own recording."""
import json
import os
import subprocess
import unittest

import rospy
import rostest

import gh_test_util as util


class DiagnoseSimBag(unittest.TestCase):
    def test_the_simulators_bag_against_its_own_model_is_consistent(self):
        bag = util.temp_path("sim") + ".bag"
        p = subprocess.run(["roslaunch", "granular_hopper", "hop.launch", "bag:=" + bag, "angle_deg:=45"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=90)
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertTrue(os.path.exists(bag), p.stdout)
        out = util.temp_path("sim_diagnosis")
        p = subprocess.run(["rosrun", "granular_hopper", "hop_diagnose", "--no-plots", "--out", out, bag],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=90)
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertIn("(/granular_hopper/config)", p.stdout)
        with open(os.path.join(out, "diagnosis.json")) as f:
            d = json.load(f)
        self.assertEqual(d["verdict"], "consistent", p.stdout)
        self.assertEqual(d["missing_physics"], [])
        self.assertTrue(d["trials"][0]["terrain_wrench"])
        self.assertAlmostEqual(d["trials"][0]["angle_deg"], 45.0, places=6)


if __name__ == "__main__":
    rospy.init_node("check_diagnose_sim_bag")
    rostest.rosrun("granular_hopper", "check_diagnose_sim_bag", DiagnoseSimBag)
