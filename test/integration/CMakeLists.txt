# Integration tests: the real cahsord binary against a scripted vehicle peer (UDP CAN backend),
# pty sensors, a fake notify socket and lcm-logger. Each TEST_CASE is one CTest test run inside
# tools/netns-run (private network namespace: LCM and UDP stay on this loopback).
file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(daemon_integration_tests ${_srcs})
target_link_libraries(daemon_integration_tests PRIVATE cahsor_catch_main cahsor_bridge_can
  cahsor_bridge_imu cahsor_bridge_gps cahsor_bridge_camera cahsor_bridge_auth
  cahsor_daemon_lcmtypes util)
target_include_directories(daemon_integration_tests PRIVATE ${CAHSOR_TEST_SUPPORT})
target_compile_definitions(daemon_integration_tests PRIVATE CAHSOR_BINARY_DIR="${CMAKE_BINARY_DIR}"
  CAHSOR_SHIPPED_WEIGHTS_FILE="${CMAKE_SOURCE_DIR}/models/weights/cahsor_tron.cahw")
cahsor_target_warnings(daemon_integration_tests)
add_dependencies(daemon_integration_tests cahsord cahsor-lcm-decode cahsor-auth)

set(_cases
  "cahsord is silent until healthy then sends 0x421 once and 0x111 at 50 Hz"
  "cahsord stops under control when RC input goes stale"
  "cahsord stops and reports on vehicle fault bits and re-engages only on a new edge"
  "cahsord: a press during a fault never engages later"
  "cahsord: no motion while the vehicle stays in standby"
  "cahsord: after an RC takeover no motion without a new edge"
  "cahsord: a frozen RC rolling count stops the vehicle"
  "cahsord: SIGTERM while driving ends with a zero command at standstill"
  "cahsord: SIGTERM during a fault ramp ends with a zero command at standstill"
  "cahsord: SIGTERM during a controlled stop ends with a zero command at standstill"
  "cahsord faults on CAN bus-off and sends only zero commands"
  "cahsord telemetry recorded by lcm-logger decodes and hot threads never allocate"
  "cahsord refuses a bad configuration naming file line and key"
  "cahsord refuses a bad weight file naming the file and the key"
  "cahsord runs the shared-control filter and publishes every decision on CAHSOR_FILTER"
  "cahsord waits for absent serial devices without busy looping or allocating"
  "cahsord camera and perception follow LCM JPEG frames and degrade on camera loss"
  "cahsord clears a latched vehicle fault with 0x441 on a safe operator request"
  # learned_it.cpp
  "cahsord filter degrades with its inputs: camera loss to I then IMU loss to VS then both to the cap"
  "cahsord caps the speed on terrain novel to the model (unknown-terrain cap)")
# The stall cases need the test-only fault hook (CAHSOR_TEST_STALL), compiled only with
# CAHSOR_TEST_HOOKS: a shipped build has no such hook, and these tests do not exist there.
if(CAHSOR_TEST_HOOKS)
  list(APPEND _cases
    "cahsord stops under control and withholds WATCHDOG when the IMU thread stalls"
    "cahsord with a hung control thread stops 0x111 and WATCHDOG"
    "cahsord autonomy: the planner drives then a stick takes over then a stalled planner stops")
endif()
# (A case name must not hold a ';': CMake would split it into two list items.)
foreach(_c IN LISTS _cases)
  add_test(NAME "${_c}" COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run
           $<TARGET_FILE:daemon_integration_tests> "${_c}")
  # A name Catch does not find runs nothing and exits 0: that is a failure here.
  set_tests_properties("${_c}" PROPERTIES LABELS "integration" TIMEOUT 120
    FAIL_REGULAR_EXPRESSION "No test cases matched")
endforeach()

# tools/lcm-spy (Debian's launcher is broken on Java 17) loads every project type headless.
find_program(CAHSOR_XVFB_RUN xvfb-run)
if(TARGET cahsor_lcm_jar AND CAHSOR_XVFB_RUN)
  file(GLOB _all_lcm ${CMAKE_SOURCE_DIR}/daemon/lcmtypes/*.lcm ${CMAKE_SOURCE_DIR}/firmware_bridge/lcmtypes/*.lcm)
  set(_n_types 0)
  foreach(_f IN LISTS _all_lcm)
    file(STRINGS ${_f} _structs REGEX "^struct ")
    list(LENGTH _structs _k)
    math(EXPR _n_types "${_n_types} + ${_k}")
  endforeach()
  add_test(NAME lcm_spy_loads_every_type
           COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run ${CMAKE_CURRENT_SOURCE_DIR}/lcm_spy_check.sh
                   ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/cahsor-lcmtypes.jar ${_n_types})
  set_tests_properties(lcm_spy_loads_every_type PROPERTIES LABELS "integration" TIMEOUT 60)
endif()
