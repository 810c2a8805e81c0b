#!/usr/bin/python3
"""hop.launch robot:=true backend:=dem: the robot's own foot digs into the grains. The ROM robot's topics, plus the
grain field with eq. 2's v_norm against the foot's velocity and the added-mass region, all consistent."""
import math
import struct
import threading
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from granular_hopper.msg import HopMetrics, HopperState
import gh_test_util as util

TOPICS = {
    "/tf": TFMessage, "/joint_states": JointState, "/hopper/foot_wrench": WrenchStamped,
    "/hopper/foot_pose": PoseStamped, "/hopper/state": HopperState, "/hop/metrics": HopMetrics,
    "/terrain/particles": PointCloud2, "/terrain/added_mass": MarkerArray,
}


class RobotOnDem(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.got = {t: [] for t in TOPICS}
        self.subs = [rospy.Subscriber(t, c, self.store, callback_args=t, queue_size=100000) for t, c in TOPICS.items()]

    def store(self, msg, topic):
        with self.lock:
            self.got[topic].append(msg)

    def test_the_robot_hops_off_the_grains(self):
        # The simulator prepares its bed and lets the robot settle on it before it takes the kick-off.
        util.wait_for(lambda: any(m.final for m in list(self.got["/hop/metrics"])), 150, "the final HopMetrics")
        rospy.sleep(0.3)
        with self.lock:
            got = {t: list(v) for t, v in self.got.items()}
        for topic in TOPICS:
            self.assertTrue(got[topic], "nothing on " + topic)
        final = [m for m in got["/hop/metrics"] if m.final][0]
        self.assertEqual(final.phase, HopMetrics.PHASE_LANDED, "the robot did not take off from the grains")
        self.assertGreater(final.efficiency, 0.0)
        self.assertLess(final.efficiency, 1.0)
        self.assertGreater(final.depth, 0.0, "the foot never sank into the bed")

        # The foot wrench: the grains carry the robot in stance, with a moment about the sole centre.
        loaded = [w for w in got["/hopper/foot_wrench"] if w.wrench.force.z > 1.0]
        self.assertTrue(loaded)
        self.assertTrue(any(abs(w.wrench.torque.y) > 1e-4 for w in loaded), "no moment about the sole centre")
        # The controller's ticks carry the same contact.
        self.assertTrue(any(s.foot_normal_force > 1.0 for s in got["/hopper/state"]))

        # The grain field in the world frame around the foot: 800 grains of the tiny bed, v_norm against the foot.
        clouds = got["/terrain/particles"]
        self.assertGreaterEqual(len(clouds), 2)
        cloud = clouds[-1]
        self.assertEqual([f.name for f in cloud.fields], ["x", "y", "z", "vx", "vy", "vz", "v_norm", "radius"])
        self.assertEqual(cloud.width, 800)
        self.assertEqual(cloud.header.frame_id, "world")
        rec = [struct.unpack_from("<8f", c.data, i * 32) for c in clouds for i in range(c.width)]
        self.assertTrue(all(abs(r[7] - 0.005) < 1e-6 for r in rec), "radius field")
        # The surface under the standing foot is z = 0: the grains lie below it (give or take a grain), centred in y.
        self.assertLess(max(r[2] for r in rec), 0.02)
        self.assertLess(abs(sum(r[1] for r in rec) / len(rec)), 0.01)
        self.assertTrue(any(r[6] > 0.5 for r in rec if not math.isnan(r[6])), "no grain moves with the foot")
        self.assertTrue(any(m.markers and m.markers[0].points for m in got["/terrain/added_mass"]),
                        "empty added-mass region")

        config = rospy.wait_for_message("/granular_hopper/config", String, timeout=10).data
        self.assertIn("backend: dem", config)


if __name__ == "__main__":
    rospy.init_node("check_robot_dem")
    rostest.rosrun("granular_hopper", "check_robot_dem", RobotOnDem)
