#!/usr/bin/python3
"""dem_sweep killed with SIGKILL during the bed's preparation resumes from its checkpoint with --resume, and what it
writes is byte for byte what a run never interrupted writes."""
import os
import signal
import subprocess
import time
import unittest

import rostest

import gh_test_util as util

ARGS = ["--angles", "90", "--fmax", "60", "--tend", "0.03", "--no-plots"]


def command(out, *extra):
    return ["rosrun", "granular_hopper", "dem_sweep", "--config",
            util.package_path("test", "config", "dem_tiny.yaml"), "--out", out] + ARGS + list(extra)


def run(out, *extra):
    return subprocess.run(command(out, *extra), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, timeout=120)


class DemSweepResume(unittest.TestCase):
    def test_a_killed_preparation_resumes_bit_identically(self):
        whole = util.temp_path("whole")
        p = run(whole)
        self.assertEqual(p.returncode, 0, p.stdout)

        killed = util.temp_path("killed")
        os.makedirs(killed)
        ckpt = os.path.join(killed, "bed.ckpt")
        proc = subprocess.Popen(command(killed, "--checkpoint-every", "0"), stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
        deadline = time.time() + 60
        while not os.path.exists(ckpt) and proc.poll() is None and time.time() < deadline:
            time.sleep(0.005)
        self.assertIsNone(proc.poll(), "the preparation ended before it could be killed")
        self.assertTrue(os.path.exists(ckpt), "no checkpoint was written")
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        self.assertEqual(proc.returncode, -signal.SIGKILL)
        self.assertFalse(os.path.exists(os.path.join(killed, "sweep.csv")))

        p = run(killed, "--resume", "--checkpoint-every", "0")
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertIn("resumed from", p.stdout)
        self.assertFalse(os.path.exists(ckpt), "the checkpoint outlived the preparation")
        for name in ("sweep.csv", "trial_90.csv", "friction_table.yaml"):
            with open(os.path.join(whole, name)) as a, open(os.path.join(killed, name)) as b:
                self.assertEqual(a.read(), b.read(), name + " differs from the uninterrupted run's")


if __name__ == "__main__":
    rostest.rosrun("granular_hopper", "dem_sweep_resume", DemSweepResume)
