# Terrain physics per type and season palettes for hunter-sim (tools/sim/README.md, "Terrain").
# Every property is a range [lo, hi]: inside a type it varies continuously over the ground,
# following what the camera sees there (the visible state: wetness, grass density, dust, stones).
# The mapping per type (TerrainField::at, tools/sim/src/terrain_field.cpp):
#   pavement  dry aggregate grips (hi); dark wet patches and light dusty patches grip less, down to
#             lo in a fully wet patch; coarser visible grain: more roughness
#   grass     wet (dark) and dense (no soil showing) grass grips less; dense turf is bumpier,
#             softer (longer contact time constant, overdamped) and rolls harder
#   rocks     damp (dark) soil between the stones grips less; stone height and spacing follow two
#             fields and the heightfield's stones are drawn from them
#   gravel    larger stones grip less and shake more (held out of training)
#   mud       wetter (darker, puddles) mud grips less, sinks deeper, rolls harder (held out)
# Units: friction = tyre-ground mu of the slip curve; rolling_resistance = coefficient x normal
# force; roughness_rms = RMS height of the micro-roughness (m) whose spectrum is flat below
# 1/roughness_wavelength and falls as n^-2 above (ISO 8608 slope); contact_timeconst and
# contact_dampratio = MuJoCo solref of the tyre-ground contact (compliance); stone_height (m) and
# stone_spacing (m, mean distance between stones).
terrain:
  pavement:
    training: true
    friction: [0.55, 1.35]
    rolling_resistance: [0.012, 0.020]
    roughness_rms: [0.0005, 0.0015]
    roughness_wavelength: [0.3, 1.0]
    contact_timeconst: 0.012
    contact_dampratio: 1.0
  grass:
    training: true
    friction: [0.30, 0.60]
    rolling_resistance: [0.035, 0.080]
    roughness_rms: [0.0025, 0.007]
    roughness_wavelength: [0.4, 1.5]
    contact_timeconst: [0.025, 0.045]
    contact_dampratio: [1.3, 2.0]
  rocks:
    training: true
    friction: [0.60, 0.90]
    rolling_resistance: [0.025, 0.040]
    roughness_rms: [0.002, 0.004]
    roughness_wavelength: [0.3, 0.8]
    contact_timeconst: 0.015
    contact_dampratio: 1.0
    stone_height: [0.03, 0.09]
    stone_spacing: [0.5, 1.4]
  gravel:
    training: false
    friction: [0.45, 0.65]
    rolling_resistance: [0.040, 0.070]
    roughness_rms: [0.004, 0.008]
    roughness_wavelength: [0.15, 0.4]
    contact_timeconst: [0.018, 0.028]
    contact_dampratio: [1.0, 1.4]
    stone_height: [0.015, 0.04]
    stone_spacing: [0.25, 0.45]
  mud:
    training: false
    friction: [0.20, 0.40]
    rolling_resistance: [0.060, 0.120]
    roughness_rms: [0.005, 0.012]
    roughness_wavelength: [0.5, 1.5]
    contact_timeconst: [0.05, 0.08]
    contact_dampratio: [1.5, 2.5]
# Base colours (RGB 0..1) per season. spring: the training locations; autumn: the held-out "new
# location" worlds (config/sim/worlds.yaml). tint_variation: per-cell nuisance tint.
seasons:
  spring:
    pavement: [0.46, 0.46, 0.47]
    dust: [0.70, 0.64, 0.52]
    grass: [0.20, 0.47, 0.15]
    grass_dry: [0.52, 0.54, 0.24]
    soil: [0.36, 0.27, 0.16]
    stone: [0.56, 0.56, 0.58]
    gravel: [0.58, 0.54, 0.48]
    mud: [0.33, 0.24, 0.15]
    tint_variation: 0.06
  autumn:
    pavement: [0.50, 0.48, 0.45]
    dust: [0.74, 0.66, 0.50]
    grass: [0.36, 0.42, 0.16]
    grass_dry: [0.66, 0.56, 0.28]
    soil: [0.42, 0.30, 0.18]
    stone: [0.60, 0.57, 0.54]
    gravel: [0.62, 0.56, 0.46]
    mud: [0.38, 0.27, 0.16]
    tint_variation: 0.08
