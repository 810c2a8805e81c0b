#!/usr/bin/python3
"""dem_sweep killed with SIGKILL in the middle of an angle's intrusion resumes from its sweep checkpoint with
--resume, and what it writes is byte for byte what a run never interrupted writes."""
import unittest

import rostest

import gh_test_util as util


class DemSweepResumeTrial(unittest.TestCase):
    def test_a_sweep_killed_mid_angle_resumes_bit_identically(self):
        util.check_dem_sweep_resumes(self, ["--angles", "90,45", "--fmax", "60", "--tend", "0.03", "--no-plots"],
                                     "sweep.ckpt", "the sweep continues from",
                                     ("sweep.csv", "trial_90.csv", "trial_45.csv", "friction_table.yaml"))


if __name__ == "__main__":
    rostest.rosrun("granular_hopper", "dem_sweep_resume_trial", DemSweepResumeTrial)
