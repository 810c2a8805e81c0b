# dem_quick.yaml's grains, laws and recipe in a box deep and long enough that neither the floor nor the end wall
# reaches the plate at 90, 60 or 30 deg (dem_sweep's floor and end-wall clearances stay above the 50 mm added-mass
# reach). In dem_quick's 140 mm deep, 400 mm long bed the 60 deg plate ends ~35 mm above the floor and the 30 deg one
# ~10 mm from the end wall, and both shape the result (docs/dem.md, "What the box does").
#   bed 600 x 150 mm, ~250 mm deep: 108 000 grains of 3 mm (2.7x dem_quick); a three-angle sweep takes ~15 min on
#     2 cores.
#   packing friction 0.55 while settling, as dem_quick (porosity 0.450 here: the deeper bed packs a little denser
#     under its own weight).
# Everything not listed has the paper's value (Table I) or dem_quick's. SI units.
backend: dem

plate:
  mass: 0.585        # kg, steel 150 x 50 x 10 mm (not in the paper)
  length: 0.150
  width: 0.050
  thickness: 0.010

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
    plate_friction: 0.50       # grain-plate
    rolling_friction: 0.15     # after preparation
    rolling_stiffness: 5000.0  # N/m (SDS, as the LAMMPS anchor)
    rolling_damping: 1.0       # N s/m
  bed:
    box: [0.60, 0.15, 0.45]    # m; the bed fills it from the floor (~250 mm), open top; the cloud needs the height
    count: 108000              # dem_quick's 40 000 x 1.5 (length) x 1.8 (depth)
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
  time_step_fraction: 0.19     # production dt = 0.19 x Rayleigh step (LAMMPS anchor: 5e-6 s for r = 3 mm)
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
