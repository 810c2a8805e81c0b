#!/usr/bin/python3
"""hop_diagnose exits with status 1 and names the problem for bad input, and writes no diagnosis."""
import os
import subprocess
import unittest

import rosbag
import rospy
import rostest
from geometry_msgs.msg import WrenchStamped

import gh_test_util as util


def diagnose(*args):
    return subprocess.run(["rosrun", "granular_hopper", "hop_diagnose", "--no-plots", "--quiet"] + list(args),
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=60)


class DiagnoseBadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = util.package_path("config", "plate_rom.yaml")

    def assertRefused(self, p, *words):
        self.assertEqual(p.returncode, 1, p.stdout)
        for w in words:
            self.assertIn(w, p.stdout)

    def test_a_bag_without_the_pose_topic_is_named(self):
        path = util.temp_path("no_pose") + ".bag"
        with rosbag.Bag(path, "w") as bag:
            for i in range(20):
                w = WrenchStamped()
                w.header.stamp = rospy.Time.from_sec(1.0 + 1e-3 * i)
                bag.write("/plate/command", w, w.header.stamp)
        out = util.temp_path("no_pose_out")
        self.assertRefused(diagnose("--model", self.model, "--out", out, path), path, "/plate/pose")
        self.assertFalse(os.path.exists(os.path.join(out, "diagnosis.json")))

    def test_a_missing_bag_is_named(self):
        self.assertRefused(diagnose("--model", self.model, "--out", util.temp_path("x"), "/nonexistent/trial.bag"),
                           "/nonexistent/trial.bag")

    def test_an_unwritable_output_directory_is_named_before_the_analysis(self):
        # Under a regular file no directory can be made, even by root; the bags are never read.
        blocker = util.temp_path("a_file")
        with open(blocker, "w") as f:
            f.write("x")
        out = os.path.join(blocker, "out")
        p = diagnose("--model", self.model, "--out", out, "/nonexistent/trial.bag")
        self.assertRefused(p, "cannot create output directory", out)
        self.assertNotIn("/nonexistent/trial.bag", p.stdout)

    def test_a_dem_model_is_refused(self):
        cases = util.temp_path("cases")
        subprocess.run(["rosrun", "granular_hopper", "hop_conceal", "--case", "consistent", "--out", cases],
                       check=True, stdout=subprocess.PIPE, timeout=60)
        bag = os.path.join(cases, "consistent", "trial_0.bag")
        self.assertRefused(diagnose("--model", util.package_path("config", "dem_quick.yaml"), "--out",
                                    util.temp_path("y"), bag), "backend: dem", "expected backend: rom")

    def test_bad_options_are_named(self):
        self.assertRefused(diagnose("--model", self.model, "--out", util.temp_path("z"), "--bootstrap", "-3", "a.bag"),
                           "bootstrap")
        self.assertRefused(diagnose("--model", self.model, "--out", util.temp_path("z"), "--frobnicate", "a.bag"),
                           "--frobnicate")
        self.assertRefused(diagnose("--model", self.model, "a.bag"), "--out is required")


if __name__ == "__main__":
    rospy.init_node("check_diagnose_bad_input")
    rostest.rosrun("granular_hopper", "check_diagnose_bad_input", DiagnoseBadInput)
