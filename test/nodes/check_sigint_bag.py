#!/usr/bin/python3
"""Ctrl-C in the middle of a trial still leaves a complete, readable bag under its final name (~robot: a hop of the
robot simulator instead of a plate trial)."""
import os
import signal
import unittest

import rosbag
import rospy
import rostest
from granular_hopper.msg import HopMetrics, KickoffProfile

import gh_test_util as util


class SigintBag(unittest.TestCase):
    def test_interrupted_trial_leaves_a_valid_bag(self):
        robot = rospy.get_param("~robot", False)
        path = util.temp_path("interrupted.bag")
        # Slow motion (0.02 x real time): the 0.15 s trial (a hop: ~0.5 s) would take 7.5 s (25 s) of wall time.
        params = {"bag": path, "rate": 0.02}
        if robot:
            params["config"] = util.robot_config()
        proc = util.start_sim("sim_sigint", params)
        seen = []
        sub = rospy.Subscriber("/hop/metrics", HopMetrics, seen.append)
        pub = rospy.Publisher("/kickoff", KickoffProfile, queue_size=1, latch=True)
        util.wait_for(lambda: pub.get_num_connections() > 0, 20, "the simulator to subscribe")
        pub.publish(util.spring_command() if robot else util.paper_command())
        util.wait_for(lambda: len(seen) > 10, 20, "the trial to be under way")
        proc.send_signal(signal.SIGINT)
        code, out = util.finish(proc, 20)
        sub.unregister()
        self.assertEqual(code, 0, out)
        self.assertTrue(os.path.exists(path), out)
        self.assertFalse(os.path.exists(path + ".active"))
        with rosbag.Bag(path) as bag:  # opens only if the index was written
            metrics = [m for _, m, _ in bag.read_messages(topics=["/hop/metrics"])]
            topics = bag.get_type_and_topic_info().topics
        self.assertGreater(len(metrics), 10)
        # The config and the command that started it are never lost; a hop's body pose is there up to the signal.
        self.assertIn("/granular_hopper/config", topics)
        self.assertIn("/kickoff", topics)
        if robot:
            self.assertGreater(topics["/hopper/body_pose"].message_count, 10)
        self.assertFalse(any(m.final for m in metrics), "the trial cannot have finished")
        self.assertLess(len(metrics), 150)


if __name__ == "__main__":
    rospy.init_node("check_sigint_bag")
    rostest.rosrun("granular_hopper", "check_sigint_bag", SigintBag)
