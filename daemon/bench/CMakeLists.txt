# Daemon benchmarks (programs that print figures; CAHSOR_BENCH=ON). Run them from a Release tree:
#   build/<dir>/daemon/bench/bench_queues
#   tools/netns-run build/<dir>/daemon/bench/bench_human_to_can
#   build/<dir>/daemon/bench/bench_control_jitter
#   build/<dir>/daemon/bench/bench_shared_control --weights models/weights/cahsor_tron.cahw
#   daemon/bench/run_filter_bench.sh   (the filter's budget table, PyTorch beside it)
# They link only what they measure (the pure core, the CAN port, ControlCore, the shared-control
# filter, bench_planner: the planner and the models), not the sensor drivers.
add_executable(bench_queues ${CMAKE_CURRENT_SOURCE_DIR}/bench_queues.cpp)
target_link_libraries(bench_queues PRIVATE cahsor_daemon_core)
add_executable(bench_control_jitter ${CMAKE_CURRENT_SOURCE_DIR}/bench_control_jitter.cpp)
target_link_libraries(bench_control_jitter PRIVATE cahsor_daemon_core)
add_executable(bench_human_to_can ${CMAKE_CURRENT_SOURCE_DIR}/bench_human_to_can.cpp
                                  ${CMAKE_CURRENT_SOURCE_DIR}/../src/control_core.cpp)
target_link_libraries(bench_human_to_can PRIVATE cahsor_daemon_core cahsor_bridge_can
  cahsor_shared_control Eigen3::Eigen)
add_executable(bench_shared_control ${CMAKE_CURRENT_SOURCE_DIR}/bench_shared_control.cpp)
target_link_libraries(bench_shared_control PRIVATE cahsor_shared_control)
# The planner cycle (issue 14 §5):
#   build/<dir>/daemon/bench/bench_planner --weights models/weights/cahsor_tron.cahw [--all-known]
add_executable(bench_planner ${CMAKE_CURRENT_SOURCE_DIR}/bench_planner.cpp)
target_link_libraries(bench_planner PRIVATE cahsor_planner cahsor_daemon)
foreach(_b bench_queues bench_control_jitter bench_human_to_can bench_shared_control bench_planner)
  cahsor_target_warnings(${_b})
endforeach()

# Perception's cost per frame (representation.hpp): links the daemon library and the models.
#   build/<dir>/daemon/bench/bench_perception [WEIGHTS]
add_executable(bench_perception ${CMAKE_CURRENT_SOURCE_DIR}/bench_perception.cpp)
target_link_libraries(bench_perception PRIVATE cahsor_daemon)
target_compile_definitions(bench_perception PRIVATE CAHSOR_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
cahsor_target_warnings(bench_perception)
