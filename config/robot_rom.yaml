# The spring-driven hopping robot on the reduced-order terrain (paper §II.C, Fig. 5 and 11, Table III).
# SI units; every key is checked. Angles in degrees where the key says _deg.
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
  foot:
    segments: 8                     # sole segments, each with its share of the terrain laws and its own crater
    tangential_stiffness: 2.0e5     # N/m, regularised stick (slip below 1 mm at the Coulomb cap of 200 N)
    tangential_damping: 100.0       # N s/m
    pad_compliance: 0.0             # m/N, an elastic pad under the sole in series with the bed (0: rigid sole)
  kick_angle_deg: 60.0       # default thrust angle from the horizontal (the command's angle overrides it)
  drive: spring              # spring | profile (an actuator along the leg following the kick-off profile)

# The foot is the paper's 150 x 50 mm plate: the plate's ROM laws (config/plate_rom.yaml, fitted to the LAMMPS
# anchor) apply unchanged.
terrain:
  spring: {enabled: true, stiffness: 350.0}
  plasticity: {enabled: true, unloading_stiffness: 2.0e6}
  damper: {enabled: true, damping: 2.0}
  inertial: {enabled: true, drag: 300.0, depth_gain: 800.0}
  friction:
    enabled: true
    mode: fixed              # fixed: the material's 0.5 (Table I); table: mu(theta) below
    mu: 0.5
    table:                   # the paper's steady values (§III) until a DEM sweep's friction_table.yaml replaces them
      angle_deg: [30.0, 60.0]
      mu: [0.37, 0.15]

simulation:
  dt: 2.0e-5                 # s
  gravity: 9.81              # m/s^2
  publish_rate: 1000.0       # Hz of sim time, for the node
  max_stance_time: 0.5       # s without take-off: stuck
  flight_settle_time: 0.005  # s integrated after take-off before the ballistic flight
