# The hopping robot at one instant, published every control period while a hop runs. In lockstep mode this is
# the tick a controller answers: the simulator waits for a LegCommand stamped with this header.stamp (or later).
# World frame (header.frame_id), x forward, z up, the bed surface at z = 0; SI units, angles in rad.
std_msgs/Header header

uint32 trial              # 1-based hop counter of this simulator run
uint8 phase               # HopMetrics codes: PHASE_STANCE 5 (from the release), _FLIGHT 6, _LANDED 7, _STUCK 8
float64 time              # [s] since the trial started (release)

geometry_msgs/Pose body_pose        # base_link in the world (planar: y = 0, rotation about y only)
geometry_msgs/Twist body_twist      # of base_link's origin, world axes
geometry_msgs/Point com             # centre of mass of the whole robot
geometry_msgs/Vector3 com_velocity
geometry_msgs/Pose foot_pose        # centre of the sole (the foot's bottom face)

float64 leg_length        # [m] hip to ankle
float64 leg_opening       # [rad] half-opening beta of the diamond leg (smaller = longer leg)
float64 leg_opening_rate  # [rad/s]
geometry_msgs/Vector3 leg_axis  # unit vector hip -> ankle, world
float64 leg_force         # [N] the drive's force along the leg axis (spring or actuator), + pushes hip and foot apart
float64 leg_command       # [N] the commanded force acting on top of it (last LegCommand held)

bool foot_in_contact
float64 foot_normal_force    # [N] vertical force of the bed on the foot (>= 0)
float64 foot_friction_force  # [N] horizontal force of the bed on the foot, + forward
float64 foot_mu              # [-] friction coefficient in use (fixed, or mu(theta) at the intrusion angle)
