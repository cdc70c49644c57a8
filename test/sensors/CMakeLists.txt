# Sensor bridges (firmware_bridge/{serial,imu,gps,human,camera}):
#   unit/  pure parsers, encoders, mappings, gpsd captures, camera file source (no network)
#   pty/   serial ports and gamepad devices through ptys/FIFOs at full rate, unplug/replug
#   lcm/   LCM teleop and image round trips, run inside tools/netns-run (private netns)
set(_sensor_libs cahsor_bridge_serial cahsor_bridge_imu cahsor_bridge_gps cahsor_bridge_human
    cahsor_bridge_camera)
cahsor_catch_test(sensors_unit_tests ${CMAKE_CURRENT_SOURCE_DIR}/unit
  LIBS ${_sensor_libs} LABELS unit)
cahsor_catch_test(sensors_pty_tests ${CMAKE_CURRENT_SOURCE_DIR}/pty
  LIBS ${_sensor_libs} util LABELS "integration;tsan")

# LCM opens multicast sockets: never in the host namespace. One CTest test for the binary,
# wrapped in tools/netns-run (lo up, 224.0.0.0/4 via lo).
file(GLOB _lcm_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lcm/*.cpp)
add_executable(sensors_lcm_tests ${_lcm_srcs})
target_link_libraries(sensors_lcm_tests PRIVATE cahsor_catch_main ${_sensor_libs})
target_include_directories(sensors_lcm_tests PRIVATE ${CAHSOR_TEST_SUPPORT})
cahsor_target_warnings(sensors_lcm_tests)
add_test(NAME sensors_lcm_tests
  COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run $<TARGET_FILE:sensors_lcm_tests>)
set_tests_properties(sensors_lcm_tests PROPERTIES LABELS "integration;netns"
  SKIP_REGULAR_EXPRESSION "CAHSOR-SKIPPED:")
