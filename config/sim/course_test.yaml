# A straight strip of 16 m cells, one terrain each, for the short plausibility tests
# (test/sim): pavement, grass, rocks, gravel. Terrain physics from terrain.yaml, like every course.
course:
  cell_size: 16.0
  hfield_resolution: 0.05
  season: spring             # palette (terrain.yaml seasons)
  sun_elevation_deg: [35, 65]  # drawn once per seed
  physics_dt: 0.0005         # s; at 1 ms the explicit tyre force rings at low speed
  start: [2.0, 8.0, 0.0]
  rows:
    - "PGRX"
  legend:
    P: {type: pavement}
    G: {type: grass}
    R: {type: rocks}
    X: {type: gravel}
  waypoints:
    - [2.0, 8.0]
    - [60.0, 8.0]
