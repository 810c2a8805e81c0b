#!/usr/bin/python3
"""The simulator's graph: one kick-off in, every documented topic out, consistent and in sim time."""
import math
import threading
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from granular_hopper.msg import HopMetrics, KickoffProfile, PlateContact
import gh_test_util as util

TOPICS = {
    "/clock": Clock, "/tf": TFMessage, "/plate/contact": PlateContact, "/plate/terrain_wrench": WrenchStamped,
    "/plate/command": WrenchStamped, "/plate/pose": PoseStamped, "/plate/twist": TwistStamped,
    "/hop/metrics": HopMetrics, "/granular_hopper/config": String,
}


class HopTopics(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.got = {t: [] for t in TOPICS}
        self.subs = [rospy.Subscriber(t, c, self.store, callback_args=t, queue_size=10000) for t, c in TOPICS.items()]

    def store(self, msg, topic):
        with self.lock:
            self.got[topic].append(msg)

    def final_metrics(self):
        with self.lock:
            return [m for m in self.got["/hop/metrics"] if m.final]

    def test_one_kick_publishes_every_topic_consistently(self):
        pub = rospy.Publisher("/kickoff", KickoffProfile, queue_size=1, latch=True)
        util.wait_for(lambda: pub.get_num_connections() > 0, 20, "the simulator to subscribe to /kickoff")
        util.wait_for(lambda: all(s.get_num_connections() > 0 for s in self.subs), 20, "publisher connections")
        pub.publish(util.paper_command(60.0))
        util.wait_for(lambda: self.final_metrics(), 30, "the final HopMetrics of the trial")
        rospy.sleep(0.2)
        with self.lock:
            got = {t: list(v) for t, v in self.got.items()}

        for topic in TOPICS:
            self.assertTrue(got[topic], "nothing on " + topic)
        clocks = [c.clock.to_sec() for c in got["/clock"]]
        self.assertGreater(min(clocks), 0.0, "/clock published 0")
        self.assertEqual(clocks, sorted(clocks), "/clock went backwards")

        tf = got["/tf"][-1].transforms[0]
        self.assertEqual((tf.header.frame_id, tf.child_frame_id), ("world", "plate"))

        final = self.final_metrics()[-1]
        self.assertEqual(final.phase_name, "rest" if final.phase == HopMetrics.PHASE_REST else "rebound")
        self.assertGreater(final.depth, 0.02)
        self.assertAlmostEqual(final.depth, final.axis_travel * math.sin(math.radians(60)), places=9)
        self.assertAlmostEqual(final.slip, final.axis_travel * math.cos(math.radians(60)), places=9)
        self.assertAlmostEqual(final.mean_mu_eff, 0.5, delta=0.05)  # fixed friction in the default config
        self.assertTrue(math.isnan(final.efficiency), "plate trials must report NaN efficiency")
        self.assertTrue(math.isnan(final.takeoff_velocity.x))

        # Messages of one instant share a stamp and agree with each other.
        by_stamp = {m.header.stamp: m for m in got["/plate/pose"]}
        for c, w in zip(got["/plate/contact"], got["/plate/terrain_wrench"]):
            self.assertEqual(c.header.stamp, w.header.stamp)
            self.assertEqual(c.header.frame_id, "world")
            self.assertAlmostEqual(w.wrench.force.z, c.n_bottom, places=9)
            if c.n_bottom > 1.0:
                self.assertAlmostEqual(c.mu_eff, c.f_friction / c.n_bottom, places=12)
        last_pose = by_stamp[final.header.stamp]
        self.assertAlmostEqual(-last_pose.pose.position.z, final.depth, places=12)
        peak_cmd = max(math.sqrt(w.wrench.force.x ** 2 + w.wrench.force.z ** 2) for w in got["/plate/command"])
        self.assertAlmostEqual(peak_cmd, 500.0, delta=1.0)
        self.assertIn("terrain:", got["/granular_hopper/config"][0].data)


if __name__ == "__main__":
    rospy.init_node("check_hop_topics")
    rostest.rosrun("granular_hopper", "check_hop_topics", HopTopics)
