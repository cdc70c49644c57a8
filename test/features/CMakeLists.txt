# The feature code the daemon and the dataset builder share (models/features).
cahsor_catch_test(features_tests ${CMAKE_CURRENT_SOURCE_DIR} LIBS cahsor_features LABELS unit)
