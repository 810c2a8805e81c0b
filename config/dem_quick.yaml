# DEM plate intrusion, scaled so that a 90 deg kick runs in about two minutes on 2 cores (40k grains).
# Against the paper (Table I), what changes and why:
#   grain radius 3 mm instead of 1 mm: 27x fewer grains for the same bed volume and a 3x larger stable time
#     step (the Rayleigh step scales with the radius), ~80x less work. The plate is still 25 grain diameters
#     long (paper: 75), and the contact laws, moduli, friction and rolling resistance are the paper's.
#   bed 400 x 150 mm, ~140 mm deep: the LAMMPS anchor's 40k grains in a longer box. Still small for the plate:
#     at 60 deg it ends ~35 mm above the floor and at 30 deg ~10 mm from the end wall, and dem_sweep warns so;
#     dem_deep.yaml is the same bed in a box that does not reach the plate (docs/dem.md, "What the box does").
#   packing friction 0.55 while settling (then 0.45): with the paper's high rolling resistance alone
#     (mu_r = 1 while packing) spheres settle at porosity ~0.453 here and in LAMMPS; 0.55 brings it to 0.46.
# Everything not listed has the paper's value. SI units. hop.launch backend:=dem uses this file.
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
