#!/usr/bin/python3
"""One spring-released hop of the robot: every documented topic out, consistent with the URDF, and in the bag."""
import math
import os
import threading
import time
import unittest
import xml.etree.ElementTree as ET

import rospy
import rostest
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from granular_hopper.msg import HopMetrics, HopperState
import gh_test_util as util

TOPICS = {
    "/tf": TFMessage, "/joint_states": JointState, "/hopper/foot_wrench": WrenchStamped,
    "/hopper/leg_wrench": WrenchStamped, "/hopper/body_pose": PoseStamped, "/hopper/foot_pose": PoseStamped,
    "/hopper/state": HopperState, "/hop/metrics": HopMetrics,
}
# The URDF tree: child link -> (parent link, joint).
TREE = {"thigh": ("base_link", "hip"), "upper_rocker": ("base_link", "upper_rocker_joint"),
        "knee": ("thigh", "knee_joint"), "shin": ("knee", "shin_joint"),
        "lower_rocker": ("knee", "lower_rocker_joint"), "foot": ("shin", "ankle")}


def planar(transform):
    """(x, z, CCW angle in x-z) of a transform that turns about y only."""
    t, q = transform.translation, transform.rotation
    assert abs(t.y) < 1e-12 and abs(q.x) < 1e-12 and abs(q.z) < 1e-12, "transform leaves the x-z plane"
    return t.x, t.z, -2.0 * math.atan2(q.y, q.w)


def compose(a, b):
    x, z, th = a
    return (x + math.cos(th) * b[0] - math.sin(th) * b[1], z + math.sin(th) * b[0] + math.cos(th) * b[1], th + b[2])


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class RobotTopics(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.got = {t: [] for t in TOPICS}
        self.subs = [rospy.Subscriber(t, c, self.store, callback_args=t, queue_size=100000) for t, c in TOPICS.items()]
        urdf = ET.parse(util.package_path("urdf", "hopper.urdf")).getroot()
        self.joints = {}
        for j in urdf.findall("joint"):
            xyz = [float(v) for v in j.find("origin").get("xyz").split()]
            axis_y = float(j.find("axis").get("xyz").split()[1])
            self.joints[j.get("name")] = (xyz[0], xyz[2], axis_y)
        foot = [l for l in urdf.findall("link") if l.get("name") == "foot"][0]
        col = foot.find("collision")
        self.sole = [float(v) for v in col.find("origin").get("xyz").split()]
        self.sole[2] -= 0.5 * float(col.find("geometry/box").get("size").split()[2])

    def store(self, msg, topic):
        with self.lock:
            self.got[topic].append(msg)

    def finals(self):
        with self.lock:
            return [m for m in self.got["/hop/metrics"] if m.final]

    def test_one_hop_publishes_a_consistent_robot(self):
        bag = util.temp_path("robot.bag")
        sim = util.start_sim("robot_sim", {"config": util.robot_config(), "bag": bag, "max_trials": 1})
        from granular_hopper.msg import KickoffProfile
        pub = rospy.Publisher("/kickoff", KickoffProfile, queue_size=1, latch=True)
        util.wait_for(lambda: pub.get_num_connections() > 0, 30, "the simulator to subscribe to /kickoff")
        util.wait_for(lambda: all(s.get_num_connections() > 0 for s in self.subs), 20, "publisher connections")
        pub.publish(util.spring_command(60.0))
        code, out = util.finish(sim, 60)
        self.assertEqual(code, 0, out)
        # Wall time: the simulator, and with it /clock, has stopped. Its final metrics may still be in flight.
        util.wait_for(lambda: self.finals(), 5, "the final /hop/metrics")
        time.sleep(0.2)
        with self.lock:
            got = {t: list(v) for t, v in self.got.items()}
        for topic in TOPICS:
            self.assertTrue(got[topic], "nothing on " + topic)

        # The tf tree: world -> base_link -> the URDF's links, each on its joint's origin.
        tf_by_stamp = {}
        for m in got["/tf"]:
            frames = {(t.header.frame_id, t.child_frame_id): t for t in m.transforms}
            if ("world", "base_link") in frames:
                tf_by_stamp[m.transforms[0].header.stamp] = frames
        self.assertTrue(tf_by_stamp)
        for frames in tf_by_stamp.values():
            for child, (parent, joint) in TREE.items():
                self.assertIn((parent, child), frames)
                x, z, _ = planar(frames[(parent, child)].transform)
                self.assertAlmostEqual(x, self.joints[joint][0], places=9)
                self.assertAlmostEqual(z, self.joints[joint][1], places=9)

        # joint_states rebuild the same tree (what robot_state_publisher would do), and the foot pose.
        foot_poses = {m.header.stamp: m.pose for m in got["/hopper/foot_pose"]}
        checked = 0
        for js in got["/joint_states"]:
            frames = tf_by_stamp.get(js.header.stamp)
            if frames is None or js.header.stamp not in foot_poses:
                continue
            q = dict(zip(js.name, js.position))
            self.assertEqual(sorted(q), sorted(j for _, j in TREE.values()))
            pose = {"base_link": planar(frames[("world", "base_link")].transform)}
            for child in ["thigh", "upper_rocker", "knee", "shin", "lower_rocker", "foot"]:
                parent, joint = TREE[child]
                jx, jz, axis_y = self.joints[joint]
                pose[child] = compose(pose[parent], (jx, jz, -axis_y * q[joint]))
                tf_pose = compose(pose[parent], planar(frames[(parent, child)].transform))
                self.assertAlmostEqual(wrap(pose[child][2] - tf_pose[2]), 0.0, places=9)
            sole = compose(pose["foot"], (self.sole[0], self.sole[2], 0.0))
            fp = foot_poses[js.header.stamp]
            self.assertAlmostEqual(sole[0], fp.position.x, places=9)
            self.assertAlmostEqual(sole[1], fp.position.z, places=9)
            checked += 1
        self.assertGreater(checked, 10)

        final = self.finals()[-1]
        self.assertEqual(final.phase, HopMetrics.PHASE_LANDED)
        self.assertEqual(final.phase_name, "landed")
        self.assertGreater(final.efficiency, 0.0)
        self.assertLess(final.efficiency, 1.0)
        v = final.takeoff_velocity
        self.assertAlmostEqual(math.degrees(math.atan2(v.z, v.x)), math.degrees(final.takeoff_angle), places=9)
        self.assertGreater(final.energy_used, 1.0)
        self.assertGreater(final.landing_x, 0.0)
        self.assertGreater(final.flight_time, 0.0)
        self.assertAlmostEqual(final.jump_height, v.z ** 2 / (2 * 9.81), places=9)
        self.assertTrue(math.isnan(final.axis_travel) and math.isnan(final.added_mass))

        # The foot wrench carries the robot: its peak is the metrics' peak foot force.
        peak = max(math.hypot(w.wrench.force.x, w.wrench.force.z) for w in got["/hopper/foot_wrench"])
        self.assertGreater(peak, 1.38 * 9.81)
        self.assertAlmostEqual(peak, final.peak_foot_force, delta=0.02 * final.peak_foot_force)
        # Controller ticks every control period (1 ms by default) through the stance.
        stance = [s for s in got["/hopper/state"] if s.phase == HopMetrics.PHASE_STANCE]
        self.assertGreater(len(stance), 5)
        for a, b in zip(stance, stance[1:]):
            self.assertEqual((b.header.stamp - a.header.stamp).to_nsec(), 1000000)
        self.assertEqual(got["/hopper/state"][-1].phase, HopMetrics.PHASE_LANDED)

        # The bag holds the same hop, and the command that started it.
        self.assertTrue(os.path.exists(bag), "no bag")
        self.assertEqual(len(util.read_topic(bag, "/kickoff")), 1)
        bag_finals = [m for _, m in util.read_topic(bag, "/hop/metrics") if m.final]
        self.assertEqual(len(bag_finals), 1)
        self.assertEqual(bag_finals[0].efficiency, final.efficiency)
        self.assertTrue(util.read_topic(bag, "/joint_states"))
        self.assertIn("robot:", util.read_topic(bag, "/granular_hopper/config")[0][1].data)


if __name__ == "__main__":
    rospy.init_node("check_robot_topics")
    rostest.rosrun("granular_hopper", "check_robot_topics", RobotTopics)
