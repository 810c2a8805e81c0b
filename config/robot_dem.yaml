# The spring-driven hopping robot with its foot on the DEM bed: one simulation, the robot's dynamics and the grains
# coupled both ways at the DEM step. The robot is robot_rom.yaml's (URDF, linkage, spring, stops); the bed, its laws
# and the time step are dem_quick.yaml's (40k grains of r = 3 mm; the same bed section, so the same cached bed).
# The foot is the URDF's collision box (150 x 50 x 4 mm), free in the robot's plane: x, z and pitch, carried by
# the leg. In the dem section the plate keys are the foot's: grain-foot friction, where it stands, the settle time.
# There is no terrain section: the grains are the terrain. The robot steps at the DEM's dt (no simulation.dt).
# SI units; angles in degrees where the key says _deg. hop.launch robot:=true backend:=dem uses this file.
backend: dem

robot:
  urdf: ../urdf/hopper.urdf      # relative to this file's directory, or absolute
  # The joints URDF cannot express: where the rockers close the loops (points [x, z] in the named link's frame),
  # and the knee gear turning the shin by knee_ratio x the thigh's opening (-1: the diamond's symmetry).
  leg:
    upper_rocker_tip: [0.0, -0.06]    # on upper_rocker: equal to the thigh, so the upper loop is a parallelogram
    knee_upper_attach: [-0.025, 0.0]  # on knee: equal to the body's pivot spacing
    lower_rocker_tip: [0.0, -0.06]    # on lower_rocker: equal to the shin
    foot_lower_attach: [0.0, 0.025]   # on foot: equal to the bracket's pivot spacing
    knee_ratio: -1.0
  # Torsion spring at the hip on the half-opening beta. 20 J wound: with 60 mm bars it is released over an 80 mm
  # stroke, a peak foot force of a few hundred newtons (the paper's plate study uses 500 N; a 1.4 kg body with
  # that force over this stroke would leave at ~9 m/s, so we stay below it and report what the model gives).
  spring:
    stiffness: 25.0          # N m/rad
    rest_angle_deg: 0.0      # beta at which the spring is relaxed (fully straight, past the extension stop)
    stored_energy: 20.0      # J; >= 0, and no more than the spring holds at the compression stop
    hysteresis: 0.0          # share of what it stores the spring does not return while relaxing, [0, 0.95]
  stops:
    extension_deg: 15.0      # fully extended half-opening (the leg's end stop)
    compression_deg: 80.0    # fully compressed
    stiffness: 500.0         # N m/rad, stiff rubber stop
    damping: 2.0             # N m s/rad
  kick_angle_deg: 60.0       # default thrust angle from the horizontal (the command's angle overrides it)
  drive: spring              # spring | profile (an actuator along the leg following the kick-off profile)


dem:
  grain:
    radius: 0.003              # m (paper: 0.001)
    radius_spread: 0.0
    density: 2500.0            # kg/m^3
    youngs_modulus: 1.0e9      # Pa, "stiffness 1 GPa"
    poisson_ratio: 0.3
    restitution: 0.5           # not in the paper; the LAMMPS anchor's choice
    friction: 0.45             # grain-grain
    wall_friction: 0.45        # grain-container
    plate_friction: 0.50       # grain-foot (the material's 0.5, as the paper's DEM)
    rolling_friction: 0.15     # after preparation
    rolling_stiffness: 5000.0  # N/m (SDS, as the LAMMPS anchor)
    rolling_damping: 1.0       # N s/m
  bed:
    box: [0.40, 0.15, 0.20]    # m; the bed fills it from the floor, open top
    count: 40000
    seed: 1
    cloud_solid_fraction: 0.33
    packing_youngs_modulus: 1.0e7
    packing_rolling_friction: 1.0   # "high rotational resistance during the packing phase"
    packing_friction: 0.55
    packing_drag: 2.0          # 1/s, light drag while settling
    stiffening_stages: 8
    time_step_fraction: 0.2
    settle_time: 0.6
    stage_time: 0.01
    final_relax_time: 0.05
    rest_kinetic_energy: 1.0e-8
  plate_start_back: 0.0        # m: the foot's sole centre stands this far behind the box centre
  time_step_fraction: 0.19     # production dt = 0.19 x Rayleigh step (LAMMPS anchor: 5e-6 s for r = 3 mm)
  rest_time_max: 0.3           # s the standing robot may take to settle on the bed before the kick
  added_mass:
    threshold: 0.5             # v_norm (eq. 2, against the foot's velocity) above which a grain moves with it
    reach: 0.05                # m around the foot searched for it
  threads: 2
  cache_dir: ~/.cache/granular_hopper/beds   # prepared beds, keyed by this section; "none" to disable

simulation:
  gravity: 9.81              # m/s^2
  publish_rate: 1000.0       # Hz of sim time, for the node
  max_stance_time: 0.5       # s without take-off: stuck
  flight_settle_time: 0.005  # s integrated after take-off before the ballistic flight
