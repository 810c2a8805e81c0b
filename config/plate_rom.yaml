# Plate intrusion on the reduced-order terrain (paper §II.C): the default scenario of hop.launch.
# SI units throughout. Every key is checked: an unknown or mistyped key is an error, not a silent default.
#
# Terrain normal force on the plate's bottom face (z = depth below the initial surface, v = dz/dt):
#   N = spring + damper + inertial, clamped at >= 0, while the plate is below the bed surface
#   spring      k z on virgin loading (depth-dependent, hydrostatic-like bearing resistance)
#   plasticity  below the deepest point reached the bed answers only through a stiff elastic branch k_u:
#               unloading leaves a crater (permanent deformation) with little rebound
#   damper      c v
#   inertial    (drag + depth_gain * z_max) v^2 while moving in (grains set in motion; z_max = crater depth)
#   added_mass  co-moving grains m_a = mass_per_depth * z: the bed's reaction is d(m_a v)/dt, m_a a plus
#               v^2 dm_a/dz while moving in (off by default: the anchor fit did not need it)
#   friction    |F_t| <= mu N on the bottom face, mu fixed or mu(theta) from a table in the intrusion angle
#   extra_terms generic terms for physics the laws above have no switch for (hop_diagnose writes them into its
#               augmented.yaml): F = coefficient * product of features, normal (upward) or tangential (along -x),
#               in the phases listed (moving_in: v > 0; moving_out: v <= 0). Features: depth, max_depth, v_in,
#               abs_v_in, sign_v_in, v_slip, abs_v_slip, sign_v_slip, sin_angle, cos_angle, accel_in (a term with
#               accel_in is a mass moving with the body). Example:
#                 extra_terms:
#                   - {name: rate_hardening, direction: normal, features: [v_in, abs_v_in, depth],
#                      coefficient: 1500.0, phases: [moving_in]}
#
# Coefficients: least-squares fit of this model to the LAMMPS anchor runs (40k-grain bed, R = 3 mm,
# E = 1 GPa, 500 N / 0.1 s at 90 and 60 deg; ../shared/anchors/REPORT.md). The fit gives 90.4 mm (LAMMPS 91.1)
# at 90 deg and 107 mm along the axis (LAMMPS 105) at 60 deg at t_end. They are a starting point, not the
# paper's numbers: the paper gives none for its reduced-order model.
backend: rom

plate:
  mass: 0.585        # kg; steel 150 x 50 x 10 mm (the paper gives no mass; the LAMMPS anchor's choice)
  length: 0.150      # m, along x (the horizontal direction of the push)
  width: 0.050       # m
  thickness: 0.010   # m

terrain:
  spring:
    enabled: true
    stiffness: 350.0            # N/m
  plasticity:
    enabled: true
    unloading_stiffness: 2.0e6  # N/m, >= spring stiffness
  damper:
    enabled: true
    damping: 2.0                # N s/m
  inertial:
    enabled: true
    drag: 300.0                 # N s^2/m^2 (Katsuragi-Durian m/d1)
    depth_gain: 800.0           # N s^2/m^3
  added_mass:
    enabled: false
    mass_per_depth: 10.0        # kg/m: bulk density 1350 kg/m^3 x the plate's 150 x 50 mm
  friction:
    enabled: true
    mode: fixed                 # fixed | table | power
    mu: 0.5                     # grain-plate material friction (Table I)
    mu_max: 0.5                 # used when mode is power: mu(theta) = mu_max cos(theta)^exponent, within [0, 2]
    exponent: 1.0               # within (0, 10]
    table:                      # used when mode is table; the paper's steady values (§III)
      angle_deg: [30.0, 60.0]   # strictly increasing, within [0, 90]; held constant beyond the ends
      mu: [0.37, 0.15]          # each within [0, 2]

simulation:
  dt: 1.0e-5                    # s; refused above half the critical step of the stiffest law
  post_drive_duration: 0.05     # s observed after the drive ends
  gravity: 9.81                 # m/s^2 (1.62 for the Moon)
  publish_rate: 1000.0          # Hz of sim time for the node's state messages
