# DEM plate intrusion at the paper's scale: Table I grains (r = 1 mm) and plate, in a box that does not shape the
# result: 600 mm long (room ahead for the 30 deg kick, which travels ~0.25 m forward) and ~215 mm deep (the 60 deg
# plate goes ~130 mm down, extrapolated from the 3 and 2.5 mm beds of dem_deep.yaml; dem_sweep's floor and end-wall
# clearances must stay above the 50 mm added-mass reach).
# 2.5e6 grains, ~2.5 GB. Not run to the end on the project's 2-core machine: at the measured ~1.4e7 particle-steps/s
# one angle (rest and drive, <= 1.25e5 steps of 1.6e-6 s) is up to ~6 h there, so this is a job for a cluster
# (dem_sweep --engine lammps --bed-engine lammps --ranks N). The earlier, shallower 9e5-grain box (450 x 150 mm,
# ~100 mm deep) would have put the 60 deg plate near or on the floor.
# What is not Table I's:
#   rolling_stiffness, rolling_damping (SDS): the LAMMPS anchor's 5000 N/m and 1 N s/m are for r = 3 mm grains.
#     Scaled to 1 mm as k_r ~ r and g_r ~ r^2 (the rolling spring and its damping ratio keep their size against the
#     grain's contact stiffness and mass); kept as they were, the rolling mode is 9x more damped relative to the
#     grain, and the earlier 9e5-grain bed packed at porosity 0.414. dem_quick's box shrunk to 1 mm grains (40k, every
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
    box: [0.60, 0.15, 0.35]    # m; the bed fills it from the floor (~215 mm), open top
    count: 2500000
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
