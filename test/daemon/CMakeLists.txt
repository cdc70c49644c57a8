# Daemon unit tests (pure: supervisor, envelope, queues, config, sd_notify) and the
# ThreadSanitizer stress tests of the lock-free queues and mailboxes.
cahsor_catch_test(daemon_unit_tests ${CMAKE_CURRENT_SOURCE_DIR}/unit
  LIBS cahsor_daemon_core LABELS unit)
target_compile_definitions(daemon_unit_tests PRIVATE
  CAHSOR_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config")
cahsor_catch_test(daemon_stress_tests ${CMAKE_CURRENT_SOURCE_DIR}/stress
  LIBS cahsor_daemon_core LABELS "unit;tsan")
