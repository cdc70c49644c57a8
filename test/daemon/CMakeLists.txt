# The safety core on its own (supervisor, envelope, final transmit check, protocols, health):
# links only cahsor_safety, so tools/safety-coverage and tools/mutate-safety build just this.
cahsor_catch_test(safety_tests ${CMAKE_CURRENT_SOURCE_DIR}/safety
  LIBS cahsor_safety LABELS "unit;safety")
# Daemon unit tests (pure: queues, config, sd_notify) and the ThreadSanitizer stress tests of the
# lock-free queues and mailboxes.
cahsor_catch_test(daemon_unit_tests ${CMAKE_CURRENT_SOURCE_DIR}/unit
  LIBS cahsor_daemon_core LABELS unit)
target_compile_definitions(daemon_unit_tests PRIVATE
  CAHSOR_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config")
cahsor_catch_test(daemon_stress_tests ${CMAKE_CURRENT_SOURCE_DIR}/stress
  LIBS cahsor_daemon_core LABELS tsan)

# The daemon's data path under ThreadSanitizer (opens UDP on loopback: runs in tools/netns-run).
add_executable(daemon_core_stress_tests ${CMAKE_CURRENT_SOURCE_DIR}/stress_core/control_core_stress.cpp
                                        ${CMAKE_SOURCE_DIR}/daemon/src/control_core.cpp)
target_link_libraries(daemon_core_stress_tests PRIVATE cahsor_catch_main cahsor_daemon_core
  cahsor_bridge_can cahsor_models Eigen3::Eigen)
cahsor_target_warnings(daemon_core_stress_tests)
add_dependencies(cahsor_tsan_tests daemon_core_stress_tests)
add_test(NAME daemon_core_stress COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run
         $<TARGET_FILE:daemon_core_stress_tests>)
set_tests_properties(daemon_core_stress PROPERTIES LABELS tsan TIMEOUT 300)

# Daemon modules on an in-memory CAN port (test/support/fake_can_port.hpp): CAN rx, control core.
cahsor_catch_test(daemon_module_tests ${CMAKE_CURRENT_SOURCE_DIR}/modules
  LIBS cahsor_daemon LABELS unit)

# The IMU/GPS thread bodies against absent, appearing and vanishing pty devices (ManualClock).
cahsor_catch_test(daemon_sensor_tests ${CMAKE_CURRENT_SOURCE_DIR}/sensors
  LIBS cahsor_daemon util LABELS unit)

# Perception's deterministic part (patch extraction through the camera calibration).
cahsor_catch_test(daemon_perception_tests ${CMAKE_CURRENT_SOURCE_DIR}/perception
  LIBS cahsor_daemon LABELS "unit;tsan")
# The representation tests run the shipped weights (models/weights, models/MODEL_CARD.md).
target_compile_definitions(daemon_perception_tests PRIVATE
  CAHSOR_SHIPPED_WEIGHTS="${CMAKE_SOURCE_DIR}/models/weights/cahsor_tron.cahw")

# The shared-control filter and its start-up (src/learned) on the shipped weights and on the
# golden generator's random ones (fixture cahsor_models_golden, test/models/golden).
cahsor_catch_test(daemon_learned_tests ${CMAKE_CURRENT_SOURCE_DIR}/learned
  LIBS cahsor_shared_control LABELS unit
  DEFINES CAHSOR_SHIPPED_WEIGHTS_FILE="${CMAKE_SOURCE_DIR}/models/weights/cahsor_tron.cahw"
          CAHSOR_E2E_VS_WEIGHTS_FILE="${CMAKE_SOURCE_DIR}/models/weights/cahsor_e2e_vs.cahw"
  PROPERTIES FIXTURES_REQUIRED cahsor_models_golden)

# The MPPI planner (rollouts, course, world-fixed cache, closed loop on the kinematic model, the
# module on the shipped weights).
cahsor_catch_test(daemon_planner_tests ${CMAKE_CURRENT_SOURCE_DIR}/planner
  LIBS cahsor_planner cahsor_daemon LABELS unit
  DEFINES CAHSOR_SHIPPED_MODEL="${CMAKE_SOURCE_DIR}/models/weights/cahsor_tron.cahw")
