"""Helpers shared by the rostest test nodes: start the simulator as a child process, read bags, wait."""
import math
import os
import re
import signal
import subprocess
import tempfile
import time

import rosbag
import rospy

from granular_hopper.msg import KickoffProfile


def paper_command(angle_deg=60.0, f_max=500.0, t_end=0.1):
    m = KickoffProfile()
    m.header.stamp = rospy.Time.now()
    m.f_max = f_max
    m.t_end = t_end
    m.angle = math.radians(angle_deg)
    return m


def temp_path(name):
    return os.path.join(tempfile.mkdtemp(prefix="granular_hopper_rostest_"), name)


def start_sim(name, params=None, extra_args=()):
    """Starts terrain_sim_node as a child process named /<name> with the given private parameters
    (set on the master first, so nested config trees work). Returns the Popen."""
    for key, value in (params or {}).items():
        rospy.set_param("/%s/%s" % (name, key), value)
    cmd = ["rosrun", "granular_hopper", "terrain_sim_node", "__name:=" + name] + list(extra_args)
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)


def finish(proc, timeout=30.0):
    """Waits for the child to exit; returns (exit code, combined output)."""
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGKILL)
        out, _ = proc.communicate()
        return None, out
    return proc.returncode, out


def wait_for(predicate, timeout, what):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError("timed out after %.0f s waiting for %s" % (timeout, what))


def read_topic(bag_path, topic):
    """[(bag time, message)] of one topic."""
    with rosbag.Bag(bag_path) as bag:
        return [(t, m) for _, m, t in bag.read_messages(topics=[topic])]


def metrics_key(m):
    """Every number of a HopMetrics message, bit-exact (NaN-safe), with its stamp."""
    return (m.header.stamp.to_nsec(), m.trial, m.final, m.phase, m.phase_name, repr(m.time), repr(m.depth),
            repr(m.axis_travel), repr(m.slip), repr(m.intrusion_speed), repr(m.peak_intrusion_speed),
            repr(m.mu_eff), repr(m.mean_mu_eff), repr(m.added_mass), repr(m.efficiency))


def package_path(*parts):
    import rospkg
    return os.path.join(rospkg.RosPack().get_path("granular_hopper"), *parts)


def robot_config(path="config/robot_rom.yaml"):
    """A robot config (a path in the package) as a dict, its URDF path made absolute (a rosparam config has no
    directory)."""
    import yaml
    with open(package_path(path)) as f:
        config = yaml.safe_load(f)
    config["robot"]["urdf"] = package_path("urdf", "hopper.urdf")
    return config


def edited_urdf(pattern, replacement):
    """The shipped URDF with every match of pattern replaced, written to a temporary file."""
    with open(package_path("urdf", "hopper.urdf")) as f:
        text = re.sub(pattern, replacement, f.read())
    path = temp_path("hopper.urdf")
    with open(path, "w") as f:
        f.write(text)
    return path


def deep_body_robot_config():
    """config/robot_rom.yaml with a deeper body: fine with the leg straight down (90 deg, the default kick), but at
    30 deg its underside is below the sole, so a 30 deg kick is refused when its hop would stand the robot."""
    c = robot_config()
    c["robot"]["urdf"] = edited_urdf(r'<box size="0.160 0.100 0.060"/></geometry></collision>',
                                     '<box size="0.160 0.100 0.130"/></geometry></collision>')
    c["robot"]["kick_angle_deg"] = 90.0
    return c


def spring_command(angle_deg=60.0):
    m = paper_command(angle_deg)
    m.drive = KickoffProfile.DRIVE_SPRING
    return m


class RosoutWatch(object):
    """Collects /rosout lines of one node at or above a level (rostest starts no rosout aggregator)."""

    def __init__(self, node_name, level):
        import threading
        from rosgraph_msgs.msg import Log
        self.lock = threading.Lock()
        self.lines = []
        self.node_name, self.level = node_name, level
        self.sub = rospy.Subscriber("/rosout", Log, self._on_log, queue_size=1000)

    def _on_log(self, log):
        if log.name == self.node_name and log.level >= self.level:
            with self.lock:
                self.lines.append(log.msg)

    def count(self):
        with self.lock:
            return len(self.lines)

    def text(self):
        with self.lock:
            return "\n".join(self.lines)


class ResultWatch(object):
    """Collects /kickoff_result answers, keyed by the stamp of the command they answer."""

    def __init__(self):
        import threading
        from granular_hopper.msg import KickoffResult
        self.lock = threading.Lock()
        self.results = []
        self.sub = rospy.Subscriber("/kickoff_result", KickoffResult, self.on_result, queue_size=1000)

    def on_result(self, r):
        with self.lock:
            self.results.append(r)

    def of(self, command):
        with self.lock:
            return [r for r in self.results if r.command.header.stamp == command.header.stamp]

    def wait_status(self, command, status, timeout=30.0):
        """The first answer to command with this status (waits for it)."""
        wait_for(lambda: any(r.status == status for r in self.of(command)), timeout,
                 "a /kickoff_result with status %d" % status)
        return [r for r in self.of(command) if r.status == status][0]


def stamped(command, seconds):
    """command with a header stamp of its own, so its answers can be told from another's."""
    command.header.stamp = rospy.Time(seconds)
    return command


def check_dem_sweep_resumes(test, args, checkpoint, resumed_says, files):
    """Runs dem_sweep (dem_tiny.yaml with args) once whole, once SIGKILLed as soon as OUT/<checkpoint> exists (the
    first bed checkpoint is written a chunk into the settling, the first sweep checkpoint a sample into the first
    angle: either way the kill lands mid-run), resumes the killed run with --resume and checks that it says
    resumed_says, removes its checkpoint and writes files byte for byte as the whole run did."""
    def command(out, *extra):
        return ["rosrun", "granular_hopper", "dem_sweep", "--config",
                package_path("test", "config", "dem_tiny.yaml"), "--out", out] + args + list(extra)

    def run(out, *extra):
        return subprocess.run(command(out, *extra), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              universal_newlines=True, timeout=180)

    whole = temp_path("whole")
    p = run(whole)
    test.assertEqual(p.returncode, 0, p.stdout)
    killed = temp_path("killed")
    os.makedirs(killed)
    ckpt = os.path.join(killed, checkpoint)
    proc = subprocess.Popen(command(killed, "--checkpoint-every", "0"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    while not os.path.exists(ckpt) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.005)
    test.assertIsNone(proc.poll(), "the run ended before it could be killed")
    test.assertTrue(os.path.exists(ckpt), "no %s was written" % checkpoint)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    test.assertEqual(proc.returncode, -signal.SIGKILL)
    test.assertFalse(os.path.exists(os.path.join(killed, "sweep.csv")))
    p = run(killed, "--resume", "--checkpoint-every", "0")
    test.assertEqual(p.returncode, 0, p.stdout)
    test.assertIn(resumed_says, p.stdout)
    test.assertFalse(os.path.exists(ckpt), "the checkpoint outlived the run")
    for name in files:
        with open(os.path.join(whole, name)) as a, open(os.path.join(killed, name)) as b:
            test.assertEqual(a.read(), b.read(), name + " differs from the uninterrupted run's")
