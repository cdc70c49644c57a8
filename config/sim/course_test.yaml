# A straight strip of 16 m cells, one terrain each, for the short plausibility tests
# (test/sim): pavement, grass, rocks, gravel. Same terrain parameters as course_loop.yaml.
course:
  cell_size: 16.0
  hfield_resolution: 0.05
  physics_dt: 0.0005         # s; 1 ms lets the explicit tyre force ring at low speed
  start: [2.0, 8.0, 0.0]
  rows:
    - "PGRX"
  legend:
    P: {type: pavement, friction: 1.3, rolling_resistance: 0.015, color: [0.46, 0.46, 0.47], color_variation: 0.15, texture_density: 0.5}
    G: {type: grass, friction: 0.4, rolling_resistance: 0.05, color: [0.22, 0.48, 0.16], color_variation: 0.25, texture_density: 0.7}
    R: {type: rocks, friction: 0.8, rolling_resistance: 0.03, roughness: 0.01, rock_height: 0.10, rock_density: 1.2,
        rock_radius: 0.18, color: [0.45, 0.36, 0.26], color_variation: 0.15, texture_density: 0.5}
    X: {type: gravel, friction: 0.6, rolling_resistance: 0.04, roughness: 0.02, rock_height: 0.025, rock_density: 6.0,
        rock_radius: 0.06, training: false, color: [0.58, 0.54, 0.48], color_variation: 0.1,
        texture_density: 0.8}
  waypoints:
    - [2.0, 8.0]
    - [60.0, 8.0]
