#!/usr/bin/python3
"""Every kick-off command gets an answer on /kickoff_result: REFUSED with the field at fault, or ACCEPTED with its
place in the queue, then STARTED and FINISHED with the trial's number."""
import unittest

import rospy
import rostest

from granular_hopper.msg import KickoffProfile, KickoffResult
import gh_test_util as util


class KickoffResultTest(unittest.TestCase):
    def test_each_command_is_answered(self):
        results = util.ResultWatch()
        pub = rospy.Publisher("/kickoff", KickoffProfile, queue_size=10)
        util.wait_for(lambda: pub.get_num_connections() > 0, 20, "the simulator to subscribe")
        util.wait_for(lambda: results.sub.get_num_connections() > 0, 20, "the simulator's /kickoff_result")

        bad = {"f_max": util.stamped(util.paper_command(), 101.0), "angle": util.stamped(util.paper_command(), 102.0),
               "forces": util.stamped(util.paper_command(), 103.0), "drive": util.stamped(util.paper_command(), 104.0)}
        bad["f_max"].f_max = float("nan")
        bad["angle"].angle = 2.0
        bad["forces"].times, bad["forces"].forces = [0.0, 0.1], [10.0, -5.0]
        bad["drive"].drive = KickoffProfile.DRIVE_SPRING  # a plate has no spring
        for m in bad.values():
            pub.publish(m)
        for field, m in bad.items():
            r = results.wait_status(m, KickoffResult.REFUSED)
            self.assertEqual(r.field, field, r.reason)
            self.assertIn("kick-off " + field, r.reason)
            self.assertEqual(r.trial, 0)
            self.assertEqual([x.status for x in results.of(m)], [KickoffResult.REFUSED])

        # Two good ones at once (the simulator runs at real time, so the second waits behind the first).
        first, second = util.stamped(util.paper_command(90.0), 201.0), util.stamped(util.paper_command(60.0), 202.0)
        pub.publish(first)
        pub.publish(second)
        self.assertEqual(results.wait_status(first, KickoffResult.ACCEPTED).queued_ahead, 0)
        self.assertEqual(results.wait_status(second, KickoffResult.ACCEPTED).queued_ahead, 1)
        done1 = results.wait_status(first, KickoffResult.FINISHED)
        done2 = results.wait_status(second, KickoffResult.FINISHED)
        self.assertEqual((done1.trial, done2.trial), (1, 2))
        self.assertEqual(results.wait_status(second, KickoffResult.STARTED).trial, 2)
        self.assertIn("final depth", done1.reason)
        self.assertEqual([r.status for r in results.of(first)],
                         [KickoffResult.ACCEPTED, KickoffResult.STARTED, KickoffResult.FINISHED])
        self.assertGreaterEqual(done2.header.stamp, results.wait_status(second, KickoffResult.STARTED).header.stamp)


if __name__ == "__main__":
    rospy.init_node("check_kickoff_result")
    rostest.rosrun("granular_hopper", "check_kickoff_result", KickoffResultTest)
