# Long strips of one terrain each, 72 m by 12 m, for tools/sim/check_world.py: straight runs at a
# fixed speed for the IMU spectra, and turns at many points of the grass for labels vs friction.
# Not a world of any set (worlds.yaml): never used for datasets.
course:
  cell_size: 12.0
  hfield_resolution: 0.05
  season: spring
  sun_elevation_deg: [35, 65]
  physics_dt: 0.0005
  start: [2.0, 6.0, 0.0]
  rows:
    - "PPPPPP"
    - "GGGGGG"
    - "RRRRRR"
  legend:
    P: {type: pavement}
    G: {type: grass}
    R: {type: rocks}
  waypoints:
    - [2.0, 6.0]
    - [70.0, 6.0]
