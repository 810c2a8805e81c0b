#!/usr/bin/python3
"""A bag path that cannot be written stops the simulator before it starts, naming the path."""
import os
import unittest

import rospy
import rostest

import gh_test_util as util


class UnwritableBag(unittest.TestCase):
    def test_missing_directory(self):
        path = "/nonexistent_granular_hopper_dir/hop.bag"
        code, out = util.finish(util.start_sim("sim_nobag", {"bag": path}), 30)
        self.assertNotEqual(code, 0, out)
        self.assertIn("cannot write bag '%s'" % path, out)
        self.assertFalse(os.path.exists(path + ".active"))

    def test_path_is_a_directory(self):
        path = util.temp_path("a_directory.bag")
        os.makedirs(path)
        code, out = util.finish(util.start_sim("sim_dirbag", {"bag": path}), 30)
        self.assertNotEqual(code, 0, out)
        self.assertIn(path, out)


if __name__ == "__main__":
    rospy.init_node("check_unwritable_bag")
    rostest.rosrun("granular_hopper", "check_unwritable_bag", UnwritableBag)
