#!/usr/bin/python3
"""A restarted ROS master does not know the simulator: it notices within seconds, says so and exits with status 2."""
import os
import signal
import socket
import subprocess
import time
import unittest

import rosgraph
import rospy
import rostest

import gh_test_util as util


def free_port():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


class MasterRestart(unittest.TestCase):
    def start_master(self):
        core = subprocess.Popen(["roscore", "-p", str(self.port)], env=self.env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
        util.wait_for(lambda: self.master_answers(), 30, "a master on port %d" % self.port)
        return core

    def master_answers(self):
        try:
            rosgraph.Master("/check_master_restart", master_uri=self.uri).getPid()
            return True
        except Exception:
            return False

    def knows_sim(self):
        try:
            rosgraph.Master("/check_master_restart", master_uri=self.uri).lookupNode("/restart_sim")
            return True
        except Exception:
            return False

    def stop_master(self, core):
        os.killpg(core.pid, signal.SIGINT)
        core.wait(timeout=20)

    def test_the_simulator_leaves_a_restarted_master(self):
        self.port = free_port()
        self.uri = "http://localhost:%d" % self.port
        self.env = dict(os.environ, ROS_MASTER_URI=self.uri)
        core = self.start_master()
        sim = subprocess.Popen(["rosrun", "granular_hopper", "terrain_sim_node", "__name:=restart_sim",
                                "_config_file:=" + util.package_path("config", "plate_rom.yaml")],
                               env=self.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)
        try:
            util.wait_for(self.knows_sim, 30, "the simulator to register")
            self.stop_master(core)
            time.sleep(2.5)  # gone for a while: the simulator notices and waits
            self.assertIsNone(sim.poll(), "the simulator exited while the master was away")
            core = self.start_master()
            code, out = util.finish(sim, 20)
            self.assertEqual(code, 2, out)
            self.assertIn("does not answer", out)
            self.assertIn("was restarted and does not know this node", out)
        finally:
            if sim.poll() is None:
                sim.kill()
            self.stop_master(core)


if __name__ == "__main__":
    rospy.init_node("check_master_restart")
    rostest.rosrun("granular_hopper", "check_master_restart", MasterRestart)
