# A rover controller's command to the hopping robot: an actuator force along the leg axis, acting on top of the
# kick-off drive and held until the next command (zero-order hold). In lockstep mode the simulator waits each
# control period for a command stamped with the HopperState it answers (header.stamp equal to it, or later).
std_msgs/Header header
float64 leg_force   # [N] + pushes hip and foot apart; finite, |leg_force| <= the simulator's ~max_leg_force
