#!/usr/bin/python3
"""The DEM backend publishes what the ROM backend does, plus the grain field and the added-mass region."""
import math
import struct
import threading
import unittest

import rospy
import rostest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

from granular_hopper.msg import HopMetrics, KickoffProfile, PlateContact
import gh_test_util as util


class DemBackend(unittest.TestCase):
    def test_dem_kick_publishes_state_particles_and_added_mass(self):
        lock = threading.Lock()
        got = {"clouds": [], "markers": [], "contact": [], "metrics": [], "wrench": []}

        def store(key):
            def cb(m):
                with lock:
                    got[key].append(m)
            return cb

        subs = [rospy.Subscriber("/terrain/particles", PointCloud2, store("clouds"), queue_size=100),
                rospy.Subscriber("/terrain/added_mass", MarkerArray, store("markers"), queue_size=100),
                rospy.Subscriber("/plate/contact", PlateContact, store("contact"), queue_size=10000),
                rospy.Subscriber("/hop/metrics", HopMetrics, store("metrics"), queue_size=10000),
                rospy.Subscriber("/plate/terrain_wrench", WrenchStamped, store("wrench"), queue_size=10000)]
        pub = rospy.Publisher("/kickoff", KickoffProfile, queue_size=1, latch=True)
        # The simulator prepares its (tiny) bed before it subscribes.
        util.wait_for(lambda: pub.get_num_connections() > 0, 120, "the DEM simulator to subscribe")
        util.wait_for(lambda: all(s.get_num_connections() > 0 for s in subs), 20, "publisher connections")
        pub.publish(util.paper_command(60.0, f_max=60.0, t_end=0.05))
        util.wait_for(lambda: any(m.final for m in got["metrics"]), 120, "the end of the DEM trial")
        rospy.sleep(0.3)
        with lock:
            clouds, markers, contact, metrics = list(got["clouds"]), list(got["markers"]), list(got["contact"]), \
                list(got["metrics"])

        self.assertGreaterEqual(len(clouds), 2)
        cloud = clouds[len(clouds) // 2]
        self.assertEqual([f.name for f in cloud.fields], ["x", "y", "z", "vx", "vy", "vz", "v_norm", "radius"])
        self.assertEqual(cloud.width, 800)
        self.assertEqual(cloud.point_step, 32)
        rec = [struct.unpack_from("<8f", cloud.data, i * 32) for i in range(cloud.width)]
        self.assertTrue(all(abs(r[7] - 0.005) < 1e-6 for r in rec), "radius field")
        self.assertTrue(any(r[6] > 0.5 for r in rec if not math.isnan(r[6])), "no grain moves with the plate")
        self.assertTrue(any(m.markers and m.markers[0].points for m in markers), "empty added-mass region")
        final = [m for m in metrics if m.final][-1]
        self.assertGreater(final.axis_travel, 0.002)
        # Grains move with the plate during the drive; as it stops, eq. 2 with its floor speed lets them go (the bare
        # ratio would count every slow grain).
        in_drive = [m.added_mass for m in metrics if 0.0 < m.time <= 0.05 and not math.isnan(m.added_mass)]
        self.assertGreater(max(in_drive), 0.0)
        self.assertTrue(math.isfinite(final.added_mass))
        self.assertLessEqual(final.added_mass, max(in_drive))
        self.assertTrue(math.isnan(final.efficiency))
        loaded = [c for c in contact if c.n_bottom > 1.0]
        self.assertTrue(loaded)
        for c in loaded:
            self.assertLessEqual(c.mu_eff, 0.5 + 1e-9)  # Coulomb at every grain bounds eq. 3 by the plate's 0.5
            self.assertGreater(c.bottom.normal.z, 0.0)


if __name__ == "__main__":
    rospy.init_node("check_dem_backend")
    rostest.rosrun("granular_hopper", "check_dem_backend", DemBackend)
