# Dataset parameters of the flag test (test/dataset): the defaults, and the grass cell of the
# test strip (config/sim/course_test.yaml: 16 m cells P G R X along x, the simulator's default
# GPS origin 38.83 N, 77.3074 W) declared held out: x 16..32 m, y 0..16 m in the simulator's
# frame, as latitude/longitude (what an operator would draw on a map).
held_out_regions:
  - name: test-strip grass cell
    polygon_lat_lon_deg:
      - [38.830000000, -77.307215742]
      - [38.829999999, -77.307031483]
      - [38.830144126, -77.307031482]
      - [38.830144126, -77.307215741]
