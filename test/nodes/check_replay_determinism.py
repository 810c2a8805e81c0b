#!/usr/bin/python3
"""Replaying a bag's commands gives bit-identical metrics, stamps included."""
import os
import unittest

import rospy
import rostest

import gh_test_util as util


class ReplayDeterminism(unittest.TestCase):
    def test_replay_reproduces_every_metric_bit_for_bit(self):
        original = rospy.get_param("~bag")
        util.wait_for(lambda: os.path.exists(original), 60, "the simulator to finish " + original)
        replayed = util.temp_path("replay.bag")
        proc = util.start_sim("replay_sim", {"replay_bag": original, "bag": replayed})
        code, out = util.finish(proc, 60)
        self.assertEqual(code, 0, out)

        a = [m for _, m in util.read_topic(original, "/hop/metrics")]
        b = [m for _, m in util.read_topic(replayed, "/hop/metrics")]
        self.assertGreater(len(a), 100)
        self.assertEqual(len(a), len(b))
        self.assertEqual([util.metrics_key(m) for m in a], [util.metrics_key(m) for m in b])
        self.assertTrue(a[-1].final)
        # The replay ran the recorded command and the recorded model.
        cmd_a = util.read_topic(original, "/kickoff")
        cmd_b = util.read_topic(replayed, "/kickoff")
        self.assertEqual([(t, m.f_max, m.t_end, m.angle) for t, m in cmd_a],
                         [(t, m.f_max, m.t_end, m.angle) for t, m in cmd_b])
        self.assertEqual(util.read_topic(original, "/granular_hopper/config")[0][1].data,
                         util.read_topic(replayed, "/granular_hopper/config")[0][1].data)


if __name__ == "__main__":
    rospy.init_node("check_replay_determinism")
    rostest.rosrun("granular_hopper", "check_replay_determinism", ReplayDeterminism)
