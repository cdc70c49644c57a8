# Daemon benchmarks (programs that print figures; CAHSOR_BENCH=ON). Run them from a Release tree:
#   build/<dir>/daemon/bench/bench_queues
#   tools/netns-run build/<dir>/daemon/bench/bench_human_to_can
#   build/<dir>/daemon/bench/bench_control_jitter
# They link only what they measure (the pure core, the CAN port, ControlCore), not the sensor
# drivers (the models only for the sizes of the topics, daemon/include/cahsor/daemon/topics.hpp).
add_executable(bench_queues ${CMAKE_CURRENT_SOURCE_DIR}/bench_queues.cpp)
target_link_libraries(bench_queues PRIVATE cahsor_daemon_core)
add_executable(bench_control_jitter ${CMAKE_CURRENT_SOURCE_DIR}/bench_control_jitter.cpp)
target_link_libraries(bench_control_jitter PRIVATE cahsor_daemon_core)
add_executable(bench_human_to_can ${CMAKE_CURRENT_SOURCE_DIR}/bench_human_to_can.cpp
                                  ${CMAKE_CURRENT_SOURCE_DIR}/../src/control_core.cpp)
target_link_libraries(bench_human_to_can PRIVATE cahsor_daemon_core cahsor_bridge_can cahsor_models
  Eigen3::Eigen)
foreach(_b bench_queues bench_control_jitter bench_human_to_can)
  cahsor_target_warnings(${_b})
endforeach()
