# hunter-sim tests: physical plausibility and firmware behaviour on short scripted runs
# (deterministic per seed, no timing thresholds), and the CAN protocol over UDP on loopback
# against the real hunter-sim process (inside tools/netns-run: it opens UDP sockets).
if(NOT TARGET cahsor_sim)
  return()
endif()
cahsor_catch_test(test_sim ${CMAKE_CURRENT_SOURCE_DIR} LIBS cahsor_sim LABELS unit)
# The recording test decodes JPEG frames and the daemon's LCM types (LCM's generated decoders
# need -fno-strict-aliasing: see tools/sim/CMakeLists.txt).
target_link_libraries(test_sim PRIVATE ${OpenCV_LIBS})
target_compile_options(test_sim PRIVATE -fno-strict-aliasing)

file(GLOB _proto_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/protocol/*.cpp)
add_executable(test_sim_protocol ${_proto_srcs})
target_link_libraries(test_sim_protocol PRIVATE cahsor_catch_main cahsor_bridge_can)
target_include_directories(test_sim_protocol PRIVATE ${CAHSOR_TEST_SUPPORT})
target_compile_definitions(test_sim_protocol PRIVATE
  HUNTER_SIM_BIN="$<TARGET_FILE:hunter-sim>")
cahsor_target_warnings(test_sim_protocol)
add_dependencies(test_sim_protocol hunter-sim)
add_test(NAME sim_protocol_can_udp
  COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run $<TARGET_FILE:test_sim_protocol>)
set_tests_properties(sim_protocol_can_udp PROPERTIES LABELS "integration;netns"
  SKIP_REGULAR_EXPRESSION "CAHSOR-SKIPPED:" TIMEOUT 60)
