#!/usr/bin/python3
"""hop_conceal writes a concealed case as bags; diagnose.launch diagnoses them and writes json, report and PNGs."""
import json
import os
import subprocess
import unittest

import rospy
import rostest
import yaml

import gh_test_util as util


class DiagnoseLaunch(unittest.TestCase):
    def test_generated_case_is_diagnosed_through_the_launch_file(self):
        cases = util.temp_path("cases")
        p = subprocess.run(["rosrun", "granular_hopper", "hop_conceal", "--case", "plastic_deformation", "--out", cases],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stdout)
        case = os.path.join(cases, "plastic_deformation")
        bags = sorted(os.path.join(case, f) for f in os.listdir(case) if f.endswith(".bag"))
        self.assertEqual(len(bags), 6)
        out = util.temp_path("diagnosis")
        p = subprocess.run(["roslaunch", "granular_hopper", "diagnose.launch", "bags:=" + " ".join(bags),
                            "model:=" + os.path.join(case, "model.yaml"), "out:=" + out, "bootstrap:=5"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=220)
        self.assertEqual(p.returncode, 0, p.stdout)
        with open(os.path.join(case, "truth.yaml")) as f:
            truth = yaml.safe_load(f)
        with open(os.path.join(out, "diagnosis.json")) as f:
            d = json.load(f)
        self.assertEqual(d["verdict"], truth["expected_verdict"], p.stdout)
        self.assertEqual([t["term"] for t in d["missing_physics"]], [truth["hidden_term"]])
        self.assertLess(d["fit"]["augmented"]["heldout_nrmse"], d["fit"]["recalibrated"]["heldout_nrmse"])
        for key in ("channel", "phase", "t_start", "t_end", "trials"):
            self.assertIn(key, d["mismatch"])
        self.assertLess(d["mismatch"]["t_start"], d["mismatch"]["t_end"])
        for name in ("report.md", "residuals.png", "term.png", "heldout.png", "series_0.csv"):
            self.assertGreater(os.path.getsize(os.path.join(out, name)), 0, name)


if __name__ == "__main__":
    rospy.init_node("check_diagnose_launch")
    rostest.rosrun("granular_hopper", "check_diagnose_launch", DiagnoseLaunch)
