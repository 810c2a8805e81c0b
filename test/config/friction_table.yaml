# A mu(theta) table in the format dem_sweep writes (friction_table.yaml), with values no config uses.
angle_deg: [30, 45, 90]
mu: [0.3456, 0.2345, 0.0123]
