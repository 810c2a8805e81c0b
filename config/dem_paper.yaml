# DEM plate intrusion at the paper's scale: Table I grains (r = 1 mm) and plate, in a bed long enough for
# the 30 deg kick (the plate travels ~120 mm forward). 9e5 grains: the preparation took ~57 min on 2 cores (with the
# anchor's rolling coefficients, below); the rest and the three angles are estimated at ~3-4 h more (~2e7
# particle-steps/s, README).
# What is not Table I's:
#   rolling_stiffness, rolling_damping (SDS): the LAMMPS anchor's 5000 N/m and 1 N s/m are for r = 3 mm grains.
#     Scaled to 1 mm as k_r ~ r and g_r ~ r^2 (the rolling spring and its damping ratio keep their size against the
#     grain's contact stiffness and mass); kept as they were, the rolling mode is 9x more damped relative to the
#     grain and the bed packed much denser: porosity 0.414 here. dem_quick's box shrunk to 1 mm grains (40k, every
#     length / 3) packed at 0.424 with the anchor's values, 0.470 with the scaled ones (rolling damping alone:
#     0.470; stiffness alone: 0.417), and at 0.459 with the scaled ones and the packing friction left at 0.45.
#   packing friction: 0.45, the production value (dem_quick.yaml needs 0.55 at r = 3 mm to reach 0.46).
backend: dem

plate:
  mass: 0.585        # kg, steel 150 x 50 x 10 mm (not in the paper)
  length: 0.150
  width: 0.050
  thickness: 0.010

dem:
  grain:
    radius: 0.001              # m (Table I)
    radius_spread: 0.0
    density: 2500.0            # kg/m^3
    youngs_modulus: 1.0e9      # Pa, "stiffness 1 GPa"
    poisson_ratio: 0.3
    restitution: 0.5           # not in the paper; the LAMMPS anchor's choice
    friction: 0.45             # grain-grain
    wall_friction: 0.45        # grain-container
    plate_friction: 0.50       # grain-plate
    rolling_friction: 0.15     # after preparation
    rolling_stiffness: 1666.7  # N/m (SDS: the anchor's 5000 at r = 3 mm, x r / 3 mm)
    rolling_damping: 0.1111    # N s/m (the anchor's 1.0 at r = 3 mm, x (r / 3 mm)^2)
  bed:
    box: [0.45, 0.15, 0.20]    # m; the bed fills it from the floor, open top
    count: 900000
    seed: 1
    cloud_solid_fraction: 0.33
    packing_youngs_modulus: 1.0e7
    packing_rolling_friction: 1.0   # "high rotational resistance during the packing phase"
    packing_friction: 0.45     # no raise needed with the scaled rolling law (header)
    packing_drag: 2.0          # 1/s, light drag while settling
    stiffening_stages: 8
    time_step_fraction: 0.2
    settle_time: 0.6
    stage_time: 0.01
    final_relax_time: 0.05
    rest_kinetic_energy: 1.0e-8
  plate_start_back: 0.0        # m behind the box centre; dem_sweep moves it back for 60 and 30 deg
  time_step_fraction: 0.19     # production dt = 0.19 x Rayleigh step (1.6e-6 s for r = 1 mm)
  rest_time_max: 0.08          # s the plate may take to settle on the surface before the kick
  added_mass:
    threshold: 0.5             # v_norm above which a grain moves with the plate
    reach: 0.05                # m around the plate searched for it
  threads: 2
  cache_dir: ~/.cache/granular_hopper/beds   # prepared beds, keyed by this section; "none" to disable

simulation:
  post_drive_duration: 0.02    # s observed after the drive
  gravity: 9.81
  publish_rate: 1000.0         # Hz of sim time
