#!/usr/bin/python3
"""dem_sweep --engine lammps --bed-engine lammps (the bed's preparation and the intrusions in LAMMPS) writes what
the built-in engine writes: the table, the ROM's friction table, the trial and field CSVs and a readable recording
bag per angle; bad engine options are refused with status 2."""
import csv
import os
import subprocess
import unittest

import rosbag
import rostest
import yaml

import gh_test_util as util


def sweep(*args):
    return subprocess.run(["rosrun", "granular_hopper", "dem_sweep", "--no-plots"] + list(args),
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=280)


class DemSweepLammps(unittest.TestCase):
    def test_a_sweep_on_two_ranks_writes_every_output(self):
        out = util.temp_path("lammps_sweep")
        p = sweep("--config", util.package_path("test", "config", "dem_tiny.yaml"), "--out", out, "--engine",
                  "lammps", "--bed-engine", "lammps", "--ranks", "2", "--angles", "90,45", "--fmax", "60",
                  "--tend", "0.03")
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertIn("LAMMPS on 2 MPI rank(s), the bed prepared in LAMMPS on 2 MPI rank(s)", p.stdout)
        # The preparation ran in LAMMPS, phase by phase, and made a bed of every grain.
        self.assertIn("preparing the bed: settle", p.stdout)
        self.assertIn("preparing the bed: relax", p.stdout)
        self.assertTrue(os.path.exists(os.path.join(out, "lammps", "bed", "log.lammps")))
        self.assertIn("(in LAMMPS)", p.stdout)  # the estimate line names the engine
        rows = list(csv.DictReader(open(os.path.join(out, "sweep.csv"))))
        self.assertEqual([float(r["angle_deg"]) for r in rows], [90.0, 45.0])
        for r in rows:
            self.assertGreater(float(r["final_depth_m"]), 0.0)
            self.assertGreater(float(r["peak_speed_mps"]), 0.0)
        table = yaml.safe_load(open(os.path.join(out, "friction_table.yaml")))
        self.assertEqual(table["angle_deg"], [45, 90])
        self.assertIn("LAMMPS on 2 MPI rank(s)", open(os.path.join(out, "friction_table.yaml")).read())
        for angle in ("90", "45"):
            self.assertTrue(os.path.exists(os.path.join(out, "trial_%s.csv" % angle)))
            self.assertTrue(os.path.exists(os.path.join(out, "field_%s_t15ms.csv" % angle)))
            with rosbag.Bag(os.path.join(out, "trial_%s.bag" % angle)) as bag:
                topics = bag.get_type_and_topic_info().topics
                self.assertGreater(topics["/plate/pose"].message_count, 50)
                self.assertIn("/plate/terrain_wrench", topics)
            self.assertTrue(os.path.exists(os.path.join(out, "lammps", "angle_%s" % angle, "log.lammps")))

    def test_bad_engine_options_are_refused(self):
        config = util.package_path("test", "config", "dem_tiny.yaml")
        out = util.temp_path("bad")
        p = sweep("--config", config, "--out", out, "--engine", "yade")
        self.assertEqual(p.returncode, 2, p.stdout)
        self.assertIn("--engine 'yade': expected builtin or lammps", p.stdout)
        p = sweep("--config", config, "--out", out, "--engine", "lammps", "--ranks", "0")
        self.assertEqual(p.returncode, 2, p.stdout)
        self.assertIn("--ranks 0", p.stdout)
        p = sweep("--config", config, "--out", out, "--bed-engine", "yade")
        self.assertEqual(p.returncode, 2, p.stdout)
        self.assertIn("--bed-engine 'yade': expected builtin or lammps", p.stdout)
        # A missing LAMMPS binary is named before the bed is prepared.
        p = sweep("--config", config, "--out", out, "--engine", "lammps", "--lmp", "/nonexistent/lmp")
        self.assertEqual(p.returncode, 1, p.stdout)
        self.assertIn("'/nonexistent/lmp', which is not found", p.stdout)
        self.assertNotIn("preparing the bed", p.stdout)
        p = sweep("--config", config, "--out", out, "--bed-engine", "lammps", "--lmp", "/nonexistent/lmp")
        self.assertEqual(p.returncode, 1, p.stdout)
        self.assertIn("'/nonexistent/lmp', which is not found", p.stdout)
        self.assertNotIn("preparing the bed", p.stdout)


if __name__ == "__main__":
    rostest.rosrun("granular_hopper", "dem_sweep_lammps", DemSweepLammps)
