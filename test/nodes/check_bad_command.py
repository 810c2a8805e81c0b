#!/usr/bin/python3
"""A malformed KickoffProfile is refused with a message naming the field, and the simulator keeps running."""
import threading
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Log

from granular_hopper.msg import HopMetrics, KickoffProfile
import gh_test_util as util


class BadCommand(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.errors = []
        self.finals = []
        # /rosout itself: rostest starts no rosout aggregator.
        self.log_sub = rospy.Subscriber("/rosout", Log, self.on_log, queue_size=1000)
        rospy.Subscriber("/hop/metrics", HopMetrics, self.on_metrics, queue_size=1000)
        self.pub = rospy.Publisher("/kickoff", KickoffProfile, queue_size=10)
        util.wait_for(lambda: self.pub.get_num_connections() > 0, 20, "the simulator to subscribe")
        util.wait_for(lambda: self.log_sub.get_num_connections() > 0, 20, "the simulator's /rosout")

    def on_log(self, log):
        if log.name == "/terrain_sim" and log.level >= Log.ERROR:
            with self.lock:
                self.errors.append(log.msg)

    def on_metrics(self, m):
        if m.final:
            with self.lock:
                self.finals.append(m)

    def refused(self, msg, expected_text):
        with self.lock:
            n = len(self.errors)
        self.pub.publish(msg)
        util.wait_for(lambda: len(self.errors) > n, 20, "an error naming " + expected_text)
        with self.lock:
            text = self.errors[n]
        self.assertIn("refused kick-off command", text)
        self.assertIn(expected_text, text)

    def test_bad_fields_are_refused_and_the_node_keeps_serving(self):
        m = util.paper_command()
        m.f_max = float("nan")
        self.refused(m, "f_max = nan")
        m = util.paper_command()
        m.t_end = -0.1
        self.refused(m, "t_end = -0.1 s")
        m = util.paper_command()
        m.angle = 2.0
        self.refused(m, "angle = 2 rad is out of range")
        m = util.paper_command()
        m.times, m.forces = [0.0, 0.1], [10.0]
        self.refused(m, "must match")
        m = util.paper_command()
        m.times, m.forces = [0.0, 0.1], [10.0, -5.0]
        self.refused(m, "forces[1] = -5 N")
        with self.lock:
            self.assertEqual(self.finals, [], "a refused command started a trial")
        # Still alive and serving: a good command runs to its end.
        self.pub.publish(util.paper_command(90.0))
        util.wait_for(lambda: self.finals, 30, "the trial of the valid command")


if __name__ == "__main__":
    rospy.init_node("check_bad_command")
    rostest.rosrun("granular_hopper", "check_bad_command", BadCommand)
