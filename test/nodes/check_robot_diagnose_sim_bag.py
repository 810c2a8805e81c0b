#!/usr/bin/python3
"""Two of hop.launch's robot bags (45 and 70 deg), diagnosed without --model (the robot model comes from the first
bag's /granular_hopper/config), are consistent: the model explains its own hops; and the augmented.yaml it writes is a
robot config hop.launch runs."""
import json
import os
import subprocess
import unittest

import rospy
import rostest

import gh_test_util as util


class RobotDiagnoseSimBag(unittest.TestCase):
    def test_the_simulators_hops_against_their_own_model_are_consistent(self):
        bags = []
        for angle in ("45", "70"):
            bag = util.temp_path("hop" + angle) + ".bag"
            p = subprocess.run(["roslaunch", "granular_hopper", "hop.launch", "robot:=true", "bag:=" + bag,
                                "angle_deg:=" + angle],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=90)
            self.assertEqual(p.returncode, 0, p.stdout)
            self.assertTrue(os.path.exists(bag), p.stdout)
            bags.append(bag)
        out = util.temp_path("hop_diagnosis")
        p = subprocess.run(["rosrun", "granular_hopper", "hop_diagnose", "--no-plots", "--bootstrap", "0", "--out", out]
                           + bags, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                           timeout=150)
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertIn("2 hop(s) against", p.stdout)
        self.assertIn("(/granular_hopper/config)", p.stdout)
        with open(os.path.join(out, "diagnosis.json")) as f:
            d = json.load(f)
        self.assertEqual(d["verdict"], "consistent", p.stdout)
        self.assertEqual(d["missing_physics"], [])
        self.assertEqual([t["kind"] for t in d["trials"]], ["hop", "hop"])
        self.assertAlmostEqual(d["trials"][0]["angle_deg"], 45.0, places=6)
        self.assertAlmostEqual(d["trials"][1]["angle_deg"], 70.0, places=6)
        # The simulator's bag records the foot's pose and wrench, the body's IMU and the joints: every robot channel
        # is diagnosed.
        self.assertIn("foot_moment", d["trials"][0]["channels"])
        self.assertIn("imu_accel_z", d["trials"][0]["channels"])
        self.assertIn("imu_pitch_rate", d["trials"][0]["channels"])
        self.assertIn("leg_joint", d["trials"][0]["channels"])
        self.assertIn("robot.spring.stiffness", d["recalibrated"])
        # The model the tool writes is a robot config the simulator runs.
        p = subprocess.run(["roslaunch", "granular_hopper", "hop.launch", "robot:=true", "record:=false",
                            "config:=" + os.path.join(out, "augmented.yaml"), "angle_deg:=60"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=90)
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertIn("hopping efficiency", p.stdout)


if __name__ == "__main__":
    rospy.init_node("check_robot_diagnose_sim_bag")
    rostest.rosrun("granular_hopper", "check_robot_diagnose_sim_bag", RobotDiagnoseSimBag)
