#!/usr/bin/python3
"""A bad scenario config makes the simulator exit non-zero before starting, naming key, value and range."""
import os
import unittest

import rospy
import rostest

import gh_test_util as util


class BadConfig(unittest.TestCase):
    def rejected(self, name, params, *expected):
        bag = util.temp_path("never.bag")
        params = dict(params, bag=bag)
        code, out = util.finish(util.start_sim(name, params), 30)
        self.assertNotEqual(code, 0, "accepted a bad config:\n" + out)
        self.assertIsNotNone(code, "hung on a bad config:\n" + out)
        for text in expected:
            self.assertIn(text, out)
        self.assertFalse(os.path.exists(bag) or os.path.exists(bag + ".active"), "wrote a bag for a bad config")

    def test_zero_or_negative_mass(self):
        self.rejected("sim_mass", {"config": {"plate": {"mass": -0.5}}},
                      "plate mass = -0.5 kg is out of range: expected [0.001, 100] kg")
        self.rejected("sim_zero_mass", {"config": {"plate": {"mass": 0.0}}}, "plate mass = 0 kg")

    def test_unknown_key(self):
        self.rejected("sim_typo", {"config": {"terrain": {"spring": {"stifness": 100.0}}}},
                      "'terrain.spring.stifness' is not a known key", "did you mean 'stiffness'")

    def test_mistyped_value(self):
        self.rejected("sim_type", {"config": {"terrain": {"damper": {"damping": "high"}}}},
                      "'terrain.damper.damping' is 'high'; expected a number")

    def test_unstable_time_step(self):
        self.rejected("sim_dt", {"config": {"simulation": {"dt": 0.002}}}, "dt = 0.002 s", "critical step")

    def test_unknown_node_parameter(self):
        self.rejected("sim_param", {"bagg": "/tmp/x.bag"}, "sim_param/bagg is not a parameter of this node")

    def test_negative_rate(self):
        self.rejected("sim_rate", {"rate": -1.0}, "rate = -1 is out of range")


if __name__ == "__main__":
    rospy.init_node("check_bad_config")
    rostest.rosrun("granular_hopper", "check_bad_config", BadConfig)
