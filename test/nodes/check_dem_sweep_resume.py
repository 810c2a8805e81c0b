#!/usr/bin/python3
"""dem_sweep killed with SIGKILL during the bed's preparation resumes from its checkpoint with --resume, and what it
writes is byte for byte what a run never interrupted writes."""
import unittest

import rostest

import gh_test_util as util


class DemSweepResume(unittest.TestCase):
    def test_a_killed_preparation_resumes_bit_identically(self):
        util.check_dem_sweep_resumes(self, ["--angles", "90", "--fmax", "60", "--tend", "0.03", "--no-plots"],
                                     "bed.ckpt", "resumed from", ("sweep.csv", "trial_90.csv", "friction_table.yaml"))


if __name__ == "__main__":
    rostest.rosrun("granular_hopper", "dem_sweep_resume", DemSweepResume)
