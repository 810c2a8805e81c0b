# A kick-off command: the drive force the plate (or the robot's foot) is pushed with.
# Default shape is the paper's half sine F(t) = f_max * sin(pi t / t_end) for 0 <= t <= t_end, then zero.
# Time t counts from the moment the simulator starts the trial (it starts one as soon as it accepts the command).
std_msgs/Header header

float64 f_max    # [N] peak force, >= 0
float64 t_end    # [s] duration of the half sine, > 0 (ignored, but must be finite and >= 0, when times[] is set)
float64 angle    # [rad] force axis from the horizontal, in (0, pi/2]; the axis points down and forward (+x, -z)

# Optional sampled profile for shapes other than the half sine: force [N] at times [s], linearly
# interpolated, zero outside [times[0], times[-1]]. Same length, at least 2 samples, times strictly increasing
# from >= 0, forces finite and >= 0. When times[] is empty the half sine above is used.
float64[] times
float64[] forces
