#!/usr/bin/python3
"""A robot hop driven by a rover controller (free-running, its leg commands applied as they arrive), recorded, then
replayed from the bag alone (model, kick-off and leg commands): every metric, state and applied command is
bit-identical. The test's ~config (a robot config in the package) picks the backend."""
import unittest

import rospy
import rostest

import gh_test_util as util


def state_key(s):
    return (s.header.stamp.to_nsec(), s.phase, repr(s.time), repr(s.leg_command), repr(s.leg_force),
            repr(s.body_pose.position.x), repr(s.body_pose.position.z), repr(s.foot_normal_force))


class RobotReplay(unittest.TestCase):
    def test_replay_reproduces_the_hop_bit_for_bit(self):
        original = util.temp_path("robot_original.bag")
        # At a tenth of real time the free-running controller answers each state within the stance, however loaded
        # the machine; the replay runs as fast as it can.
        config = util.robot_config(rospy.get_param("~config", "config/robot_rom.yaml"))
        code, out = util.finish(util.start_sim("robot_original", {"config": config, "bag": original,
                                                                 "max_trials": 1, "rate": 0.1}), 90)
        self.assertEqual(code, 0, out)
        replayed = util.temp_path("robot_replay.bag")
        code, out = util.finish(util.start_sim("robot_replay", {"replay_bag": original, "bag": replayed}), 90)
        self.assertEqual(code, 0, out)
        self.assertIn("replaying 1 command(s)", out)

        legs_a = [(t.to_nsec(), repr(m.leg_force)) for t, m in util.read_topic(original, "/hopper/leg_command")]
        legs_b = [(t.to_nsec(), repr(m.leg_force)) for t, m in util.read_topic(replayed, "/hopper/leg_command")]
        self.assertGreater(len(legs_a), 10, "the controller pushed on no tick")
        self.assertTrue(any(float(f) > 0.0 for _, f in legs_a))
        # The stance's commands, at the ticks they were applied (answers to the flight's states act on nothing and
        # are not replayed).
        self.assertGreater(len(legs_b), 10)
        self.assertEqual(legs_b, legs_a[:len(legs_b)])
        a = [m for _, m in util.read_topic(original, "/hop/metrics")]
        b = [m for _, m in util.read_topic(replayed, "/hop/metrics")]
        self.assertGreater(len(a), 100)
        self.assertEqual([util.metrics_key(m) for m in a], [util.metrics_key(m) for m in b])
        self.assertTrue(b[-1].final)
        sa = [state_key(m) for _, m in util.read_topic(original, "/hopper/state")]
        sb = [state_key(m) for _, m in util.read_topic(replayed, "/hopper/state")]
        self.assertEqual(sa, sb)
        self.assertGreater(max(float(k[3]) for k in sa), 10.0, "no commanded force acted in the recorded hop")
        self.assertEqual(util.read_topic(original, "/granular_hopper/config")[0][1].data,
                         util.read_topic(replayed, "/granular_hopper/config")[0][1].data)


if __name__ == "__main__":
    rospy.init_node("check_robot_replay")
    rostest.rosrun("granular_hopper", "check_robot_replay", RobotReplay)
