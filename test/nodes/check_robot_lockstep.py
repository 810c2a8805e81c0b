#!/usr/bin/python3
"""Lockstep with an external controller: every control period's state is answered before the simulator steps on,
so the command acting over each period is the controller's answer to the state that opened it. The test's ~config
(a robot config in the package) picks the backend; on the DEM the period is a whole number of DEM steps, within
~period_tolerance_ns of the 2 ms asked for."""
import os
import sys
import unittest

import rospy
import rostest

from granular_hopper.msg import HopMetrics
import gh_test_util as util

sys.path.insert(0, util.package_path("examples"))
from minimal_rover_controller import policy  # noqa: E402  (the controller's own law, to check its answers)


class RobotLockstep(unittest.TestCase):
    def test_each_period_applies_the_answer_to_its_state(self):
        bag = util.temp_path("lockstep.bag")
        config = util.robot_config(rospy.get_param("~config", "config/robot_rom.yaml"))
        tolerance_ns = rospy.get_param("~period_tolerance_ns", 0)
        params = {"config": config, "bag": bag, "max_trials": 1, "lockstep": True,
                  "control_period": 0.002, "command_timeout": 10.0}
        code, out = util.finish(util.start_sim("lockstep_sim", params), 150)
        self.assertEqual(code, 0, out)
        self.assertNotIn("no leg command", out)
        # The controller answers the flight's states too, copying their stamps: nothing is wrong, nothing is warned.
        self.assertNotIn("answers no state", out)
        self.assertTrue(os.path.exists(bag), out)
        states = [m for _, m in util.read_topic(bag, "/hopper/state")]
        commands = [m for _, m in util.read_topic(bag, "/hopper/leg_command")]
        stance = [s for s in states if s.phase == HopMetrics.PHASE_STANCE]
        self.assertGreater(len(stance), 5, out)
        self.assertTrue(stance[0].foot_in_contact, "the first state after the release has the foot in the air")
        for a, b in zip(stance, stance[1:]):
            self.assertLessEqual(abs((b.header.stamp - a.header.stamp).to_nsec() - 2000000), tolerance_ns)
            # The controller's defaults: 30 N ramped over 20 ms.
            self.assertEqual(b.leg_command, policy(a, 30.0, 0.02), "t = %.4f s" % b.time)
        self.assertGreater(max(s.leg_command for s in stance), 10.0)
        # Every stance state was answered with its own stamp.
        answered = {c.header.stamp for c in commands}
        self.assertTrue(all(s.header.stamp in answered for s in stance))
        final = [m for _, m in util.read_topic(bag, "/hop/metrics") if m.final][0]
        self.assertEqual(final.phase, HopMetrics.PHASE_LANDED)


if __name__ == "__main__":
    rospy.init_node("check_robot_lockstep")
    rostest.rosrun("granular_hopper", "check_robot_lockstep", RobotLockstep)
