# The dataset builder (tools/dataset). Unit tests of its parts (unit/), and tests on recordings
# the simulator makes at test time (fixture cahsor_dataset_logs, make_logs.sh): the builder on a
# simulator log with the truth channel removed, checked against that truth.
cahsor_catch_test(dataset_unit_tests ${CMAKE_CURRENT_SOURCE_DIR}/unit LIBS cahsor_dataset_load
  LABELS unit DEFINES CAHSOR_SOURCE_DIR_FOR_TESTS="${CMAKE_SOURCE_DIR}")
if(NOT TARGET cahsor_sim)
  return()
endif()
set(_logs ${CMAKE_BINARY_DIR}/dataset_test)
add_test(NAME dataset_make_logs
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make_logs.sh $<TARGET_FILE:hunter-sim>
          $<TARGET_FILE:cahsor-dataset> ${CMAKE_SOURCE_DIR} ${_logs})
set_tests_properties(dataset_make_logs PROPERTIES FIXTURES_SETUP cahsor_dataset_logs
  LABELS integration TIMEOUT 900 COST 45)
cahsor_catch_test(dataset_tests ${CMAKE_CURRENT_SOURCE_DIR}
  LIBS cahsor_dataset_truth cahsor_dataset_load cahsor_models LABELS integration
  DEFINES CAHSOR_DATASET_LOGS="${_logs}" CAHSOR_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PROPERTIES FIXTURES_REQUIRED cahsor_dataset_logs TIMEOUT 900)
add_dependencies(dataset_tests hunter-sim cahsor-dataset)
# It decodes LCM messages with doubles (tools/dataset/CMakeLists.txt says why this flag).
target_compile_options(dataset_tests PRIVATE -fno-strict-aliasing)
