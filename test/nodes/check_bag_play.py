#!/usr/bin/python3
"""`rosbag play` of a bag the simulator wrote publishes its topics again, message for message."""
import collections
import os
import subprocess
import threading
import unittest

import rosbag
import rospy
import rostest
from geometry_msgs.msg import PoseStamped, WrenchStamped

from granular_hopper.msg import HopMetrics, PlateContact
import gh_test_util as util

TOPICS = {"/hop/metrics": HopMetrics, "/plate/contact": PlateContact, "/plate/pose": PoseStamped,
          "/plate/terrain_wrench": WrenchStamped, "/plate/command": WrenchStamped}


class BagPlay(unittest.TestCase):
    def test_rosbag_play_reproduces_the_topics(self):
        path = rospy.get_param("~bag")
        util.wait_for(lambda: os.path.exists(path), 60, "the simulator to finish " + path)
        lock = threading.Lock()
        got = collections.defaultdict(list)

        def store(msg, topic):
            with lock:
                got[topic].append(msg)

        subs = [rospy.Subscriber(t, c, store, callback_args=t, queue_size=10000) for t, c in TOPICS.items()]
        with rosbag.Bag(path) as bag:
            info = bag.get_type_and_topic_info().topics
            recorded = [m for _, m, _ in bag.read_messages(topics=["/hop/metrics"])]
        expected = {t: info[t].message_count for t in TOPICS}
        play = subprocess.Popen(["rosbag", "play", "--clock", "-d", "2", "-q", path])
        try:
            util.wait_for(lambda: all(s.get_num_connections() > 0 for s in subs), 20, "rosbag play to advertise")
            self.assertEqual(play.wait(timeout=60), 0)
            util.wait_for(lambda: all(len(got[t]) >= expected[t] for t in TOPICS), 10, "every played message")
        finally:
            if play.poll() is None:
                play.kill()
        with lock:
            for t in TOPICS:
                self.assertEqual(len(got[t]), expected[t], t)
            self.assertEqual([util.metrics_key(m) for m in got["/hop/metrics"]],
                             [util.metrics_key(m) for m in recorded])


if __name__ == "__main__":
    rospy.init_node("check_bag_play")
    rostest.rosrun("granular_hopper", "check_bag_play", BagPlay)
