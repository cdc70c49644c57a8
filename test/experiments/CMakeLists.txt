# tools/experiments: the metric definitions (Table 1's columns, the 0.1 s windows, loops,
# interventions, the paper's summary figure) and the recording reader, on synthetic signals and
# synthetic LCM logs (a few seconds; the HIL pipeline itself is `tools/experiments/run-all
# --quick`, a manual command: CI has no time for another HIL run).
find_program(CAHSOR_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(CAHSOR_LCM_GEN lcm-gen)
if(NOT CAHSOR_PYTHON OR NOT CAHSOR_LCM_GEN)
  message(STATUS "experiments_python_unittest: no /usr/bin/python3 or lcm-gen, not registered")
  return()
endif()
add_test(NAME experiments_python_unittest
  COMMAND ${CAHSOR_PYTHON} -m unittest discover -s ${CMAKE_SOURCE_DIR}/tools/experiments/tests)
set_tests_properties(experiments_python_unittest PROPERTIES LABELS unit TIMEOUT 120)
