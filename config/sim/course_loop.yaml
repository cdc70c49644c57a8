# The course: a grid of 12 m cells (rows[0] is the southern row), the loop of six GPS waypoints
# around it crossing every terrain, and the GPS origin. Gravel (X) and mud (M) are kept out of
# training: the data-collection driver avoids them; the loop crosses them.
course:
  cell_size: 12.0
  hfield_resolution: 0.05
  physics_dt: 0.0005         # s; 1 ms lets the explicit tyre force ring at low speed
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
    P: {type: pavement, friction: 1.3, rolling_resistance: 0.015, color: [0.46, 0.46, 0.47], color_variation: 0.15, texture_density: 0.5}
    G: {type: grass, friction: 0.4, rolling_resistance: 0.05, color: [0.22, 0.48, 0.16], color_variation: 0.25, texture_density: 0.7}
    R: {type: rocks, friction: 0.8, rolling_resistance: 0.03, roughness: 0.01, rock_height: 0.10, rock_density: 1.2,
        rock_radius: 0.18, color: [0.45, 0.36, 0.26], color_variation: 0.15, texture_density: 0.5}
    X: {type: gravel, friction: 0.6, rolling_resistance: 0.04, roughness: 0.02, rock_height: 0.025, rock_density: 6.0,
        rock_radius: 0.06, training: false, color: [0.58, 0.54, 0.48], color_variation: 0.1,
        texture_density: 0.8}
    M: {type: mud, friction: 0.3, rolling_resistance: 0.06, roughness: 0.03, solref_timeconst: 0.06, training: false,
        color: [0.33, 0.24, 0.15], color_variation: 0.1, texture_density: 0.5}
  waypoints:
    - [12.0, 8.0]
    - [40.0, 6.0]
    - [54.0, 20.0]
    - [52.0, 36.0]
    - [26.0, 42.0]
    - [6.0, 26.0]
