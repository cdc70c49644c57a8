# World sets of hunter-sim (tools/sim/README.md, "Worlds"). A world is (set, seed): its layout
# (a grid of terrain cells), its lighting (sun elevation and azimuth, light level) and its season
# (texture palette) are a pure function of the two, generated from the set's style. The set's
# name salts every field, so the same number in two sets would be two different worlds; the
# seeds of different sets must not overlap (the loader refuses it, test/sim asserts it).
#   train             training locations: what `hunter-sim collect --world train` records
#   val               for model selection: more worlds of the training locations' kind (same
#                     style: spring palette, high sun, 12 m cells), never used for training
#   heldout_location  "new location": another layout generator (10 m cells, 6 x 5), autumn
#                     palette, low sun; never used for training or model selection
# Gravel and mud are held out as terrain types in every world (terrain.yaml training: false):
# the collect driver stays off them, the truth marks them, reports show them separately.
base_course: course_loop.yaml   # physics step, heightfield resolution, GPS origin (not its layout)
styles:
  training_location:
    season: spring
    sun_elevation_deg: [35, 65]
    light: [0.80, 1.15]
    cell_size: 12.0
    grid: [5, 4]                # cols, rows
    mix: {pavement: 0.30, grass: 0.30, rocks: 0.25, gravel: 0.075, mud: 0.075}
  new_location:
    season: autumn
    sun_elevation_deg: [12, 28]
    light: [0.65, 1.00]
    cell_size: 10.0
    grid: [6, 5]
    mix: {pavement: 0.25, grass: 0.35, rocks: 0.25, gravel: 0.075, mud: 0.075}
sets:
  train:
    style: training_location
    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]
  val:
    style: training_location
    seeds: [101, 102, 103, 104]
  heldout_location:
    style: new_location
    seeds: [901, 902, 903, 904]
