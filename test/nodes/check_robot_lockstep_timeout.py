#!/usr/bin/python3
"""Lockstep with a controller that kicks off and then never answers: each control period waits the timeout,
warns, holds the last command, and the hop still finishes."""
import time
import unittest

import rospy
import rostest

from granular_hopper.msg import KickoffProfile, LegCommand
import gh_test_util as util


class RobotLockstepTimeout(unittest.TestCase):
    def test_a_silent_controller_is_warned_about_and_the_hop_finishes(self):
        bag = util.temp_path("timeout.bag")
        params = {"config": util.robot_config(), "bag": bag, "max_trials": 1, "lockstep": True,
                  "control_period": 0.005, "command_timeout": 0.05}
        sim = util.start_sim("timeout_sim", params)
        # Connected but silent: the simulator must wait for it (it has a publisher) and time out.
        silent = rospy.Publisher("/hopper/leg_command", LegCommand, queue_size=1)
        kick = rospy.Publisher("/kickoff", KickoffProfile, queue_size=1, latch=True)
        util.wait_for(lambda: kick.get_num_connections() > 0 and silent.get_num_connections() > 0, 30,
                      "the simulator to subscribe")
        start = time.time()
        kick.publish(util.spring_command(60.0))
        code, out = util.finish(sim, 60)
        self.assertEqual(code, 0, out)
        self.assertIn("lockstep: no leg command on /hopper/leg_command", out)
        self.assertIn("holding the last command (0.0 N)", out)
        self.assertIn("had no leg command in time", out)
        self.assertIn("missed 3 control periods in a row", out)
        self.assertIn("hop summary, hop 1 (landed)", out)
        # Bounded: 3 timeouts of 0.05 s, then it runs free; far from a deadlock.
        self.assertLess(time.time() - start, 30.0)
        final = [m for _, m in util.read_topic(bag, "/hop/metrics") if m.final]
        self.assertEqual(len(final), 1)


if __name__ == "__main__":
    rospy.init_node("check_robot_lockstep_timeout")
    rostest.rosrun("granular_hopper", "check_robot_lockstep_timeout", RobotLockstepTimeout)
