#!/usr/bin/python3
"""Lockstep with a rover controller that is killed mid-hop: once its connection is gone the simulator stops waiting
for it at once (no command timeout is waited out, in that hop or the ones after), says so, and finishes every hop."""
import signal
import subprocess
import time
import unittest

import rospy
import rostest

from granular_hopper.msg import HopperState, KickoffProfile
import gh_test_util as util

TIMEOUT = 2.0  # s of wall time the simulator would wait per control period for a controller it still believed in


class RobotControllerLoss(unittest.TestCase):
    def test_a_killed_controller_costs_no_stall(self):
        params = {"config": util.robot_config(), "max_trials": 3, "lockstep": True, "control_period": 0.005,
                  "command_timeout": TIMEOUT}
        sim = util.start_sim("loss_sim", params)
        states = []
        rospy.Subscriber("/hopper/state", HopperState, states.append, queue_size=1000)
        kick = rospy.Publisher("/kickoff", KickoffProfile, queue_size=1, latch=True)
        # The package's example controller kicks off the first hop and answers each state 20 ms late, so that the
        # hop is still in stance when it is killed.
        controller = subprocess.Popen(
            ["rosrun", "granular_hopper", "minimal_rover_controller.py", "__name:=doomed_controller",
             "_answer_delay:=0.02"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)
        try:
            util.wait_for(lambda: len(states) > 10, 60, "the controller's hop to be under way")
        finally:
            controller.send_signal(signal.SIGKILL)
            controller.communicate()
        killed = time.time()
        # Two more hops with nobody answering.
        util.wait_for(lambda: kick.get_num_connections() > 0, 20, "the simulator to subscribe")
        for _ in range(2):
            time.sleep(0.5)
            kick.publish(util.spring_command(60.0))
        code, out = util.finish(sim, 120)
        self.assertEqual(code, 0, out)
        self.assertIn("hop summary, hop 3", out)
        self.assertTrue("is gone" in out or "nobody publishes on /hopper/leg_command" in out, out)
        # Waiting out a timeout would mean the simulator still waited on the dead controller.
        self.assertNotIn("within %.3g s" % TIMEOUT, out)
        self.assertNotIn("missed 3 control periods", out)
        # Three hops at full speed take a few seconds; one timeout per hop would be 3 x 2 s more.
        self.assertLess(time.time() - killed, 3 * 3 * TIMEOUT, out)


if __name__ == "__main__":
    rospy.init_node("check_robot_controller_loss")
    rostest.rosrun("granular_hopper", "check_robot_controller_loss", RobotControllerLoss)
