#!/usr/bin/python3
"""kickoff_controller publishes the profile its parameters describe, in SI units, latched."""
import math
import unittest

import rospy
import rostest

from granular_hopper.msg import KickoffProfile


class KickoffControllerOutput(unittest.TestCase):
    def test_profile_matches_parameters(self):
        m = rospy.wait_for_message("/kickoff", KickoffProfile, timeout=20)
        self.assertAlmostEqual(m.angle, math.radians(30.0), places=12)
        self.assertEqual(m.f_max, 300.0)
        self.assertEqual(m.t_end, 0.05)
        self.assertEqual(list(m.times), [])
        self.assertGreater(m.header.stamp.to_sec(), 0.0)
        self.assertEqual(m.drive, KickoffProfile.DRIVE_DEFAULT)

    def test_sampled_profile_from_lists(self):
        m = rospy.wait_for_message("/sampled/kickoff", KickoffProfile, timeout=20)
        self.assertEqual(list(m.times), [0.0, 0.02, 0.06])
        self.assertEqual(list(m.forces), [0.0, 400.0, 0.0])
        self.assertEqual(m.f_max, 400.0)
        self.assertEqual(m.t_end, 0.06)
        self.assertAlmostEqual(m.angle, math.pi / 2, places=15)

    def test_spring_release_for_the_robot(self):
        m = rospy.wait_for_message("/spring/kickoff", KickoffProfile, timeout=20)
        self.assertEqual(m.drive, KickoffProfile.DRIVE_SPRING)
        self.assertAlmostEqual(m.angle, math.radians(45.0), places=12)


if __name__ == "__main__":
    rospy.init_node("check_kickoff_controller")
    rostest.rosrun("granular_hopper", "check_kickoff_controller", KickoffControllerOutput)
