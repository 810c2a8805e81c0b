# DEM plate intrusion at the paper's scale: Table I grains (r = 1 mm) and plate, in a bed long enough for
# the 30 deg kick (the plate travels ~120 mm forward). 9e5 grains; expect ~4 h to prepare the bed and ~2 h per
# angle on 2 cores (README: estimated from measured throughput; not yet run to the end). Only the packing
# friction (0.55, see dem_quick.yaml) is not the paper's.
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
    rolling_stiffness: 5000.0  # N/m (SDS, as the LAMMPS anchor)
    rolling_damping: 1.0       # N s/m
  bed:
    box: [0.45, 0.15, 0.20]    # m; the bed fills it from the floor, open top
    count: 900000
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
