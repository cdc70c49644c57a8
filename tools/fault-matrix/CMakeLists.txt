# cahsor-fault-matrix: the fault matrix of issue 16 (README.md here). It reads hunter-sim's fault
# events (cahsor_sim_lcmtypes), so it exists only with the simulator.
if(NOT CAHSOR_SIM)
  return()
endif()
add_executable(cahsor-fault-matrix ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rows.cpp ${CMAKE_CURRENT_SOURCE_DIR}/analyze.cpp)
target_link_libraries(cahsor-fault-matrix PRIVATE cahsor_safety cahsor_daemon_lcmtypes
  cahsor_sim_lcmtypes)
# LCM's generated decoders break strict aliasing (tools/sim/CMakeLists.txt says how).
target_compile_options(cahsor-fault-matrix PRIVATE -fno-strict-aliasing)
cahsor_target_warnings(cahsor-fault-matrix)

# Three rows (a fault, a controlled stop, a degradation), reaction and reason asserted, not
# latency; about 15 s of real time per row. Not in a sanitized tree: there an ASan world and
# daemon on a loaded machine are often not driving yet when the fault comes (the row measures
# nothing). CI runs the same subset on the release stage's tree (tools/test).
if(CAHSOR_TESTS AND NOT CAHSOR_SANITIZE)
  add_test(NAME fault_matrix_ci_subset
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run --build ${CMAKE_BINARY_DIR}
                   --out ${CMAKE_BINARY_DIR}/fault-matrix-ci
                   --rows second-commander,human-frozen,imu-unplug --ci
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(fault_matrix_ci_subset PROPERTIES LABELS "integration" TIMEOUT 180)
endif()
