# tools/experiments: the metric definitions (Table 1's columns, the 0.1 s windows, loops,
# interventions, the paper's summary figure) and the recording reader, on synthetic signals and
# synthetic LCM logs (a few seconds; the HIL pipeline itself is `tools/experiments/run-all
# --quick`, a manual command: CI has no time for another HIL run).
find_program(CAHSOR_LCM_GEN lcm-gen)
if(NOT CAHSOR_LCM_GEN)
  message(STATUS "experiments_python_unittest: no lcm-gen, not registered")
  return()
endif()
cahsor_python_unittest(experiments_python_unittest ${CMAKE_SOURCE_DIR}/tools/experiments/tests)
