#!/usr/bin/python3
"""The robot simulator answers every kick-off on /kickoff_result: a spring release reads only the angle (its profile
fields may be anything), a kick at an angle the robot cannot stand for is REFUSED when its hop would start, and a
hop that runs is FINISHED with its landing in the summary."""
import unittest

import rospy
import rostest

from granular_hopper.msg import KickoffProfile, KickoffResult
import gh_test_util as util


class RobotKickoffResult(unittest.TestCase):
    def test_each_kickoff_is_answered(self):
        c = util.deep_body_robot_config()
        sim = util.start_sim("robot_result_sim", {"config": c, "max_trials": 1})
        results = util.ResultWatch()
        kick = rospy.Publisher("/kickoff", KickoffProfile, queue_size=10)
        util.wait_for(lambda: kick.get_num_connections() > 0 and results.sub.get_num_connections() > 0, 30,
                      "the simulator to connect")
        cannot_stand = util.stamped(util.spring_command(30.0), 11.0)
        release = util.stamped(util.spring_command(90.0), 12.0)
        release.f_max, release.t_end = float("nan"), -1.0  # not used by a spring release
        kick.publish(cannot_stand)
        kick.publish(release)
        refused = results.wait_status(cannot_stand, KickoffResult.REFUSED)
        self.assertEqual(refused.field, "angle", refused.reason)
        self.assertIn("puts the foot", refused.reason)
        self.assertEqual([r.status for r in results.of(cannot_stand)], [KickoffResult.ACCEPTED, KickoffResult.REFUSED])
        done = results.wait_status(release, KickoffResult.FINISHED, 60)
        self.assertEqual(done.trial, 1)
        self.assertIn("efficiency", done.reason)
        self.assertIn("lands", done.reason)
        code, out = util.finish(sim, 60)
        self.assertEqual(code, 0, out)


if __name__ == "__main__":
    rospy.init_node("check_robot_kickoff_result")
    rostest.rosrun("granular_hopper", "check_robot_kickoff_result", RobotKickoffResult)
