#!/usr/bin/python3
"""hop.launch robot:=true: kickoff_controller's spring release runs one hop, published in the requested frames."""
import threading
import unittest

import rospy
import rostest
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from granular_hopper.msg import HopMetrics
import gh_test_util as util


class RobotLaunch(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.finals, self.frames = [], set()
        self.subs = [rospy.Subscriber("/hop/metrics", HopMetrics, self.on_metrics, queue_size=10000),
                     rospy.Subscriber("/tf", TFMessage, self.on_tf, queue_size=10000)]

    def on_metrics(self, m):
        if m.final:
            with self.lock:
                self.finals.append(m)

    def on_tf(self, m):
        with self.lock:
            self.frames.update((t.header.frame_id, t.child_frame_id) for t in m.transforms)

    def test_the_launched_robot_hops(self):
        util.wait_for(lambda: self.finals, 60, "the final HopMetrics of the launched hop")
        final = self.finals[0]
        self.assertEqual(final.phase, HopMetrics.PHASE_LANDED)
        self.assertGreater(final.efficiency, 0.0)
        self.assertLess(final.efficiency, 1.0)
        self.assertTrue(rospy.get_param("/robot_description").startswith("<?xml"))
        with self.lock:
            frames = set(self.frames)
        self.assertIn(("map", "rover1/base_link"), frames)
        self.assertIn(("rover1/shin", "rover1/foot"), frames)
        # The table file replaced the config's, and table mode is on.
        config = rospy.wait_for_message("/granular_hopper/config", String, timeout=10).data
        self.assertIn("0.2345", config)
        self.assertIn("mode: table", config)


if __name__ == "__main__":
    rospy.init_node("check_robot_launch")
    rostest.rosrun("granular_hopper", "check_robot_launch", RobotLaunch)
