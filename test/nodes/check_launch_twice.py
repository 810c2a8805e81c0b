#!/usr/bin/python3
"""hop.launch robot:=true, then hop.launch for the plate, on one master (rostest's): both run their trial, neither
complains of a parameter the other left, and each ends without roslaunch's REQUIRED-process alarm."""
import subprocess
import unittest

import rospy
import rostest


def launch(*args):
    p = subprocess.run(["roslaunch", "granular_hopper", "hop.launch", "record:=false"] + list(args),
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=120)
    return p.returncode, p.stdout


class LaunchTwice(unittest.TestCase):
    def test_robot_then_plate_on_one_master(self):
        for args, summary in ((["robot:=true"], "hop summary, hop 1"), ([], "hop summary, trial 1"),
                              (["robot:=true", "tf_prefix:=rover1"], "hop summary, hop 1")):
            code, out = launch(*args)
            self.assertEqual(code, 0, out)
            self.assertIn(summary, out, out)
            self.assertNotIn("is not a parameter of this node", out, out)
            self.assertNotIn("REQUIRED process", out, out)
            self.assertIn("kickoff_controller: trial 1 finished", out, out)
        # The robot's parameters are gone after the plate run cleared them, and no bag was asked for.
        self.assertEqual(rospy.get_param("/terrain_sim/bag"), "")


if __name__ == "__main__":
    rospy.init_node("check_launch_twice")
    rostest.rosrun("granular_hopper", "check_launch_twice", LaunchTwice)
