#!/usr/bin/python3
"""A minimal rover controller for the granular_hopper simulator, written only against its documented interface
(README, "Robot topics"): it asks for a spring-released kick-off on /kickoff, then answers every /hopper/state
with a /hopper/leg_command stamped with that state's stamp, and follows its kick-off's fate on /kickoff_result
(exiting with status 1 if the simulator refuses it). Its policy is a ramped extra push along the leg while
the foot is on the ground:

    leg_force = push_force * min(1, time / ramp_time)   in stance with the foot in contact, else 0

Run it instead of kickoff_controller:  roslaunch granular_hopper hop.launch robot:=true lockstep:=true
controller:=false  and  rosrun granular_hopper minimal_rover_controller.py
"""
import math
import time

import rospy

from granular_hopper.msg import HopMetrics, HopperState, KickoffProfile, KickoffResult, LegCommand


def policy(state, push_force, ramp_time):
    if state.phase != HopMetrics.PHASE_STANCE or not state.foot_in_contact:
        return 0.0
    return push_force * min(1.0, state.time / ramp_time)


class MinimalRoverController(object):
    def __init__(self):
        self.angle_deg = rospy.get_param("~angle_deg", 60.0)
        self.push_force = rospy.get_param("~push_force", 30.0)
        self.ramp_time = rospy.get_param("~ramp_time", 0.02)
        self.answer_delay = rospy.get_param("~answer_delay", 0.0)  # wall seconds, to play a slow controller
        if not (0.0 < self.angle_deg <= 90.0) or not self.ramp_time > 0.0 or not math.isfinite(self.push_force):
            rospy.logfatal("minimal_rover_controller: bad parameters (angle_deg in (0, 90], ramp_time > 0, "
                           "finite push_force)")
            raise SystemExit(2)
        self.command_pub = rospy.Publisher("/hopper/leg_command", LegCommand, queue_size=100)
        self.kickoff_pub = rospy.Publisher("/kickoff", KickoffProfile, queue_size=1, latch=True)
        rospy.Subscriber("/hopper/state", HopperState, self.on_state, queue_size=100)
        self.result_sub = rospy.Subscriber("/kickoff_result", KickoffResult, self.on_result, queue_size=100)
        self.kick_stamp = None
        self.refused = False

    def on_result(self, r):
        if self.kick_stamp is None or r.command.header.stamp != self.kick_stamp:
            return  # another controller's command
        if r.status == KickoffResult.REFUSED:
            rospy.logerr("minimal_rover_controller: kick-off refused (field '%s'): %s", r.field, r.reason)
            self.refused = True
            rospy.signal_shutdown("kick-off refused")
        elif r.status == KickoffResult.STARTED:
            rospy.loginfo("minimal_rover_controller: hop %d started", r.trial)
        elif r.status in (KickoffResult.FINISHED, KickoffResult.FAILED):
            rospy.loginfo("minimal_rover_controller: hop %d %s: %s", r.trial,
                          "finished" if r.status == KickoffResult.FINISHED else "failed", r.reason)

    def on_state(self, state):
        if self.answer_delay > 0.0:
            time.sleep(self.answer_delay)
        cmd = LegCommand()
        cmd.header.stamp = state.header.stamp  # answers this tick
        cmd.leg_force = policy(state, self.push_force, self.ramp_time)
        self.command_pub.publish(cmd)

    def kick(self):
        # Kick only once the simulator listens to our leg commands and we hear its answers: a kick-off sent earlier
        # would run the hop free of this controller.
        while not rospy.is_shutdown() and (self.kickoff_pub.get_num_connections() == 0
                                           or self.command_pub.get_num_connections() == 0
                                           or self.result_sub.get_num_connections() == 0):
            time.sleep(0.01)
        m = KickoffProfile()
        m.header.stamp = rospy.Time.now()  # how /kickoff_result names the command it answers
        self.kick_stamp = m.header.stamp
        m.angle = math.radians(self.angle_deg)
        m.drive = KickoffProfile.DRIVE_SPRING
        self.kickoff_pub.publish(m)
        rospy.loginfo("minimal_rover_controller: asked for a spring kick-off at %.1f deg", self.angle_deg)


if __name__ == "__main__":
    rospy.init_node("minimal_rover_controller")
    controller = MinimalRoverController()
    controller.kick()
    rospy.spin()
    raise SystemExit(1 if controller.refused else 0)
