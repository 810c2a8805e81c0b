# A kick-off command: the drive force the plate (or the robot's foot) is pushed with, or, for the robot, the
# release of its wound spring at the kick-off angle.
# Default shape is the paper's half sine F(t) = f_max * sin(pi t / t_end) for 0 <= t <= t_end, then zero.
# Time t counts from the moment the simulator starts the trial (it starts one as soon as it accepts the command).
std_msgs/Header header

float64 f_max    # [N] peak force, in [0, 1e4] (ignored, but must be in that range, when times[] is set)
float64 t_end    # [s] duration of the half sine, in (0, 10] (ignored, but must be in [0, 10], when times[] is set)
float64 angle    # [rad] force axis from the horizontal, in (0, pi/2]; the axis points down and forward (+x, -z).
                 # For the robot: the kick-off angle, its leg axis tilted back from vertical by pi/2 - angle.

uint8 DRIVE_DEFAULT=0        # plate: the force profile; robot: the config's robot.drive
uint8 DRIVE_FORCE_PROFILE=1  # the profile below pushes the plate, or the robot's leg actuator
uint8 DRIVE_SPRING=2         # robot only: release the wound spring (only angle is read; the profile fields are ignored)
uint8 drive

# Optional sampled profile for shapes other than the half sine: force [N] at times [s], linearly
# interpolated, zero outside [times[0], times[-1]]. Same length, at least 2 samples, times strictly increasing
# in [0, 10] s, forces in [0, 1e4] N, at most 1e6 samples. When times[] is empty the half sine above is used.
float64[] times
float64[] forces
