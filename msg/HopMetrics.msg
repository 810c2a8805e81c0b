# Running and final figures of one hop (one trial). Fields that do not apply to the current trial are NaN,
# never zero: efficiency and take-off figures are NaN for plate trials (they belong to robot hops), the plate's
# axis_travel, peak_intrusion_speed and added_mass are NaN for robot hops. For the robot, depth is the deepest sole point so far, slip the
# sole centre's horizontal travel since release, intrusion_speed the sole centre's downward speed.
std_msgs/Header header

uint8 PHASE_IDLE=0        # waiting for a kick-off command
uint8 PHASE_LOADING=1     # drive force rising
uint8 PHASE_UNLOADING=2   # drive force falling
uint8 PHASE_REBOUND=3     # drive over, plate moving back out of the bed
uint8 PHASE_REST=4        # drive over, plate still or sinking under its own weight
uint8 PHASE_STANCE=5      # robot: leg released, foot on the bed
uint8 PHASE_FLIGHT=6      # robot: take-off detected, airborne
uint8 PHASE_LANDED=7      # robot: touched down (the final message)
uint8 PHASE_STUCK=8       # robot: no take-off within the stance limit (the final message)
uint8 phase
string phase_name

uint32 trial              # 1-based trial counter of this simulator run
bool final                # true on the one message that closes a trial (its summary)
float64 time              # [s] since the trial started

float64 depth             # [m] vertical depth of the plate's bottom-face centre below the initial surface
float64 axis_travel       # [m] displacement along the force axis
float64 slip              # [m] horizontal displacement along the surface (+x forward)
float64 intrusion_speed   # [m/s] velocity along the force axis, + into the bed
float64 peak_intrusion_speed  # [m/s] largest intrusion_speed so far in this trial
float64 mu_eff            # [-] current effective friction (eq. 3); NaN while the bottom face carries no load
float64 mean_mu_eff       # [-] sum(F_friction dt) / sum(N_bottom dt) over the drive so far; NaN before any load
float64 added_mass        # [kg] grain mass moving with the plate; NaN when the terrain model has none (the ROM's
                          # v^2 drag hands momentum to grains left behind, it is not a co-moving mass)

# Robot hops; NaN for plate trials. Take-off figures are NaN until take-off, flight figures until touch-down.
float64 efficiency        # [-] kinetic energy of the centre of mass at take-off / energy used up to take-off
geometry_msgs/Vector3 takeoff_velocity  # [m/s] of the centre of mass, world frame
float64 takeoff_angle     # [rad] of that velocity above the horizontal
float64 takeoff_time      # [s] since the trial started
float64 energy_used       # [J] drive energy spent so far (spring released, actuator and commanded work)
float64 peak_foot_force   # [N] largest bed force on the foot so far
float64 jump_height       # [m] ballistic apex of the centre of mass above its take-off height
float64 jump_distance     # [m] centre of mass, ballistic, back to its take-off height
float64 landing_x         # [m] sole centre at touch-down, from its position at release
float64 flight_time       # [s] take-off to touch-down
float64 takeoff_pitch_rate  # [rad/s] body pitch rate at take-off (+ nose up); the flight turns at this rate
float64 touchdown_pitch   # [rad] body pitch when the sole reaches the surface, wrapped to (-pi, pi]
uint8 LANDING_UNKNOWN=0   # not landed yet, or a plate trial
uint8 LANDING_ON_FOOT=1   # touchdown_pitch within 45 deg of level: the robot lands on its foot
uint8 LANDING_NOT_ON_FOOT=2  # pitched further: its body meets the ground (landing_x is where the sole would have)
uint8 landing
