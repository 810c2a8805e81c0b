#!/usr/bin/python3
"""SIGKILL in the middle of a trial: `rosbag reindex` recovers the config, the command and every message up to at
most 0.1 s of sim time before the kill (~robot: a hop of the robot simulator instead of a plate trial)."""
import os
import signal
import subprocess
import threading
import unittest

import rosbag
import rospy
import rostest
from granular_hopper.msg import HopMetrics, KickoffProfile
from rosgraph_msgs.msg import Clock

import gh_test_util as util


class SigkillBag(unittest.TestCase):
    def test_a_killed_trial_leaves_a_recoverable_bag(self):
        robot = rospy.get_param("~robot", False)
        path = util.temp_path("killed.bag")
        # Slow motion (0.05 x real time): the 0.15 s trial (a hop: ~0.5 s) would take 3 s (10 s) of wall time.
        params = {"bag": path, "rate": 0.05}
        if robot:
            params["config"] = util.robot_config()
        proc = util.start_sim("sim_sigkill", params)
        lock = threading.Lock()
        seen, clock = [], [0.0]

        def on_clock(m):
            with lock:
                clock[0] = max(clock[0], m.clock.to_sec())

        subs = [rospy.Subscriber("/hop/metrics", HopMetrics, seen.append),
                rospy.Subscriber("/clock", Clock, on_clock)]
        pub = rospy.Publisher("/kickoff", KickoffProfile, queue_size=1, latch=True)
        util.wait_for(lambda: pub.get_num_connections() > 0, 20, "the simulator to subscribe")
        command = util.spring_command() if robot else util.paper_command()
        pub.publish(command)
        util.wait_for(lambda: len(seen) > 120, 30, "the trial to be 0.12 s under way")
        with lock:
            killed_at = clock[0]
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=20)
        for s in subs:
            s.unregister()
        self.assertFalse(os.path.exists(path), "a killed simulator cannot have finished its bag")
        active = path + ".active"
        self.assertTrue(os.path.exists(active))
        r = subprocess.run(["rosbag", "reindex", active], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout)
        with rosbag.Bag(active) as bag:
            config = [m for _, m, _ in bag.read_messages(topics=["/granular_hopper/config"])]
            commands = [m for _, m, _ in bag.read_messages(topics=["/kickoff"])]
            stamps = [t.to_sec() for _, _, t in bag.read_messages(topics=["/hop/metrics"])]
            poses = [m for _, m, _ in bag.read_messages(topics=["/hopper/body_pose"])]
        if robot:
            self.assertGreater(len(poses), 50, "the hop's body poses up to the kill")
        self.assertEqual(len(config), 1)
        self.assertIn("terrain", config[0].data)
        self.assertEqual(len(commands), 1)
        self.assertEqual(commands[0].f_max, command.f_max)
        self.assertTrue(stamps, "no metrics recovered")
        # The last recovered message is at most 0.1 s of sim time (plus one publish period and the test's own lag
        # behind /clock) before the kill.
        self.assertGreater(max(stamps), killed_at - 0.1 - 0.005, (max(stamps), killed_at))


if __name__ == "__main__":
    rospy.init_node("check_sigkill_bag")
    rostest.rosrun("granular_hopper", "check_sigkill_bag", SigkillBag)
