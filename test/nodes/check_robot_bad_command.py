#!/usr/bin/python3
"""Bad kick-off and leg commands are refused with an error naming them; the simulator stays up and serves the next
good command."""
import math
import time
import unittest

import rospy
import rostest

from granular_hopper.msg import KickoffProfile, LegCommand
import gh_test_util as util


class RobotBadCommand(unittest.TestCase):
    def test_bad_commands_are_refused_and_the_node_keeps_serving(self):
        c = util.deep_body_robot_config()
        bag = util.temp_path("bad_command.bag")
        sim = util.start_sim("bad_command_sim", {"config": c, "bag": bag, "max_trials": 1})
        kick = rospy.Publisher("/kickoff", KickoffProfile, queue_size=10)
        leg = rospy.Publisher("/hopper/leg_command", LegCommand, queue_size=10)
        util.wait_for(lambda: kick.get_num_connections() > 0 and leg.get_num_connections() > 0, 30,
                      "the simulator to subscribe")
        bad = util.spring_command(60.0)
        bad.angle = 2.0
        kick.publish(bad)
        bad = util.spring_command(60.0)
        bad.drive = 7
        kick.publish(bad)
        bad = util.spring_command(60.0)
        bad.drive, bad.f_max = KickoffProfile.DRIVE_FORCE_PROFILE, float("nan")
        kick.publish(bad)
        for force in (float("nan"), 1e5):
            m = LegCommand()
            m.leg_force = force
            leg.publish(m)
        time.sleep(1.0)
        kick.publish(util.spring_command(30.0))  # accepted, then refused when its hop would stand the robot
        time.sleep(1.0)
        kick.publish(util.spring_command(90.0))
        code, out = util.finish(sim, 60)
        self.assertEqual(code, 0, out)
        for text in ("refused kick-off command: kick-off angle = 2 rad is out of range",
                     "refused kick-off command: kick-off drive = 7 is out of range",
                     "refused kick-off command: kick-off f_max = nan",
                     "refused leg command: leg command leg_force = nan N",
                     "refused leg command: leg command leg_force = 100000 N is out of range: expected [-2000, 2000] N",
                     "refused kick-off command: kick-off angle 30 deg puts the foot",
                     "hop summary, hop 1 (landed)"):
            self.assertIn(text, out)
        finals = [m for _, m in util.read_topic(bag, "/hop/metrics") if m.final]
        self.assertEqual(len(finals), 1, "a refused command started a hop")
        self.assertEqual(finals[0].trial, 1)
        self.assertTrue(math.isfinite(finals[0].efficiency))
        self.assertEqual(len(util.read_topic(bag, "/hopper/leg_command")), 0, "a refused leg command was recorded")


if __name__ == "__main__":
    rospy.init_node("check_robot_bad_command")
    rostest.rosrun("granular_hopper", "check_robot_bad_command", RobotBadCommand)
