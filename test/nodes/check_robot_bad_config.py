#!/usr/bin/python3
"""A bad robot config makes the simulator exit non-zero before starting, with an error naming what is wrong."""
import os
import unittest

import rospy
import rostest

import gh_test_util as util


class RobotBadConfig(unittest.TestCase):
    def rejected(self, name, config=None, params=None, *expected):
        bag = util.temp_path("never.bag")
        all_params = dict(params or {}, bag=bag, config=config or util.robot_config())
        code, out = util.finish(util.start_sim(name, all_params), 30)
        self.assertIsNotNone(code, "hung on a bad config:\n" + out)
        self.assertNotEqual(code, 0, "accepted a bad config:\n" + out)
        for text in expected:
            self.assertIn(text, out)
        self.assertFalse(os.path.exists(bag) or os.path.exists(bag + ".active"), "wrote a bag for a bad config")

    def test_urdf_missing_a_link(self):
        # Renamed everywhere: removing it would leave a tree urdfdom itself rejects.
        c = util.robot_config()
        c["robot"]["urdf"] = util.edited_urdf(r'"shin"', '"tibia"')
        self.rejected("sim_urdf", c, None, "has no link 'shin'")

    def test_urdf_file_missing(self):
        c = util.robot_config()
        c["robot"]["urdf"] = "/nonexistent/hopper.urdf"
        self.rejected("sim_urdf_file", c, None, "cannot read URDF file '/nonexistent/hopper.urdf'")

    def test_linkage_that_cannot_close(self):
        c = util.robot_config()
        c["robot"]["leg"]["upper_rocker_tip"] = [0.0, -0.01]
        self.rejected("sim_loop", c, None, "cannot close")

    def test_negative_spring_energy(self):
        c = util.robot_config()
        c["robot"]["spring"]["stored_energy"] = -1.0
        self.rejected("sim_spring", c, None, "spring stored_energy = -1 J")

    def test_friction_table_unsorted_or_out_of_range(self):
        c = util.robot_config()
        c["terrain"]["friction"]["table"]["angle_deg"] = [60.0, 30.0]
        self.rejected("sim_table_order", c, None, "terrain.friction.table")
        c = util.robot_config()
        c["terrain"]["friction"]["table"]["mu"] = [2.5, 0.15]
        self.rejected("sim_table_mu", c, None, "[0, 2]")

    def test_default_kick_angle_that_leaves_the_foot_above_the_surface(self):
        # A body so deep that at 30 deg, the leg far from vertical, its underside reaches lower than the sole.
        c = util.robot_config()
        c["robot"]["urdf"] = util.edited_urdf(r'<box size="0.160 0.100 0.060"/></geometry></collision>',
                                         '<box size="0.160 0.100 0.130"/></geometry></collision>')
        c["robot"]["kick_angle_deg"] = 30.0
        self.rejected("sim_angle", c, None, "kick-off angle 30 deg puts the foot", "above the surface")

    def test_bad_lockstep_parameters(self):
        self.rejected("sim_period", None, {"control_period": 1e-6}, "shorter than the physics step")
        self.rejected("sim_timeout", None, {"command_timeout": -1.0}, "command_timeout = -1 s is out of range")
        self.rejected("sim_lockstep", None, {"lockstep": "yes"}, "lockstep is the string 'yes'; expected true")
        self.rejected("sim_plate_param", None, {"plate_frame": "plate"}, "plate_frame is not a parameter")
        missing = util.temp_path("no_such_hop.bag")
        self.rejected("sim_replay", None, {"replay_bag": missing}, "cannot read replay bag '%s'" % missing)


if __name__ == "__main__":
    rospy.init_node("check_robot_bad_config")
    rostest.rosrun("granular_hopper", "check_robot_bad_config", RobotBadConfig)
