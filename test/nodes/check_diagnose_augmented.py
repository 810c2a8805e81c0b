#!/usr/bin/python3
"""A concealed case whose truth has a term the ROM has no law for: hop_diagnose discovers it and writes
augmented.yaml, and hop.launch runs that model with the term in it."""
import json
import os
import subprocess
import unittest

import rosbag
import rospy
import rostest
import yaml

import gh_test_util as util


class DiagnoseAugmented(unittest.TestCase):
    def test_the_augmented_model_runs_in_the_simulator(self):
        cases = util.temp_path("cases")
        case_name = "drag_growing_with_depth"
        p = subprocess.run(["rosrun", "granular_hopper", "hop_conceal", "--case", case_name, "--out", cases],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stdout)
        case = os.path.join(cases, case_name)
        bags = sorted(os.path.join(case, f) for f in os.listdir(case) if f.endswith(".bag"))
        out = util.temp_path("diagnosis")
        p = subprocess.run(["rosrun", "granular_hopper", "hop_diagnose", "--model", os.path.join(case, "model.yaml"),
                            "--out", out, "--bootstrap", "3", "--no-plots", "--quiet"] + bags,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=200)
        self.assertEqual(p.returncode, 0, p.stdout)
        with open(os.path.join(out, "diagnosis.json")) as f:
            d = json.load(f)
        self.assertEqual(d["verdict"], "missing_physics", p.stdout)
        discovered = [t for t in d["missing_physics"] if t["source"] == "discovered"]
        self.assertTrue(discovered, p.stdout)
        with open(os.path.join(out, "augmented.yaml")) as f:
            augmented = yaml.safe_load(f)
        terms = augmented["terrain"]["extra_terms"]
        self.assertGreaterEqual(len(terms), 1)
        self.assertIn("depth", terms[0]["features"])
        with open(os.path.join(out, "recalibrated.yaml")) as f:
            self.assertNotIn("extra_terms", yaml.safe_load(f)["terrain"])

        bag = util.temp_path("augmented.bag")
        p = subprocess.run(["roslaunch", "granular_hopper", "hop.launch", "config:=" + os.path.join(out, "augmented.yaml"),
                            "bag:=" + bag, "angle_deg:=60"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=120)
        self.assertEqual(p.returncode, 0, p.stdout)
        with rosbag.Bag(bag) as b:
            configs = [m.data for _, m, _ in b.read_messages(topics=["/granular_hopper/config"])]
            finals = [m for _, m, _ in b.read_messages(topics=["/hop/metrics"]) if m.final]
        self.assertEqual(len(configs), 1)
        simulated = yaml.safe_load(configs[0])
        self.assertEqual([t["name"] for t in simulated["terrain"]["extra_terms"]], [t["name"] for t in terms])
        self.assertEqual(len(finals), 1)
        self.assertGreater(finals[0].depth, 0.01)


if __name__ == "__main__":
    rospy.init_node("check_diagnose_augmented")
    rostest.rosrun("granular_hopper", "check_diagnose_augmented", DiagnoseAugmented)
