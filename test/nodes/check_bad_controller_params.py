#!/usr/bin/python3
"""kickoff_controller exits non-zero on parameters outside their range, naming them."""
import subprocess
import unittest

import rospy
import rostest


def run_controller(name, params):
    for k, v in params.items():
        rospy.set_param("/%s/%s" % (name, k), v)
    p = subprocess.run(["rosrun", "granular_hopper", "kickoff_controller_node", "__name:=" + name],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=30)
    return p.returncode, p.stdout


class BadControllerParams(unittest.TestCase):
    def check(self, name, params, text):
        code, out = run_controller(name, params)
        self.assertNotEqual(code, 0, out)
        self.assertIn(text, out)

    def test_angle_outside_zero_to_ninety(self):
        self.check("c_angle", {"angle_deg": 120.0}, "angle_deg = 120 deg is out of range: expected (0, 90] deg")
        self.check("c_angle0", {"angle_deg": 0.0}, "angle_deg = 0 deg")

    def test_non_positive_t_end(self):
        self.check("c_tend", {"t_end": 0.0}, "t_end = 0 s is out of range")

    def test_negative_force(self):
        self.check("c_fmax", {"f_max": -10.0}, "f_max = -10 N")

    def test_mismatched_samples(self):
        self.check("c_samples", {"times": [0.0, 0.1], "forces": [1.0]}, "must match")

    def test_unknown_drive(self):
        self.check("c_drive", {"drive": "rocket"}, "drive is 'rocket'; expected default, profile or spring")

    def test_misspelled_parameter(self):
        self.check("c_typo", {"angel_deg": 30.0}, "c_typo/angel_deg is not a parameter of this node")


if __name__ == "__main__":
    rospy.init_node("check_bad_controller_params")
    rostest.rosrun("granular_hopper", "check_bad_controller_params", BadControllerParams)
