# The course: a grid of 12 m cells (rows[0] is the southern row), the loop of six GPS waypoints
# around it crossing every terrain, and the GPS origin. Gravel (X) and mud (M) are kept out of
# training: the data-collection driver avoids them; the loop crosses them.
course:
  cell_size: 12.0
  hfield_resolution: 0.05
  season: spring             # palette (terrain.yaml seasons)
  sun_elevation_deg: [35, 65]  # drawn once per seed
  physics_dt: 0.0005         # s; at 1 ms the explicit tyre force rings at low speed
  origin_lat: 38.8300000
  origin_lon: -77.3074000
  origin_alt: 92.2
  light_min: 0.7
  light_max: 1.15
  start: [12.0, 8.0, 0.0]      # x, y, yaw (rad)
  rows:
    - "PPGXR"
    - "GPPGR"
    - "RGPRM"
    - "PRGPG"
  legend:
    P: {type: pavement}
    G: {type: grass}
    R: {type: rocks}
    X: {type: gravel}
    M: {type: mud}
  waypoints:
    - [12.0, 8.0]
    - [40.0, 6.0]
    - [54.0, 20.0]
    - [52.0, 36.0]
    - [26.0, 42.0]
    - [6.0, 26.0]
