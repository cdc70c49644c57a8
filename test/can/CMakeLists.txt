# CAN tests. Every binary here opens loopback UDP sockets, so each runs (for discovery and for
# every test) inside tools/netns-run: a private network namespace with only lo.
#   test_can_unit      pure codec/parser/frame/uri tests and HunterLink on a ManualClock
#   test_can_contract  the CanPort contract against every backend, plus UDP specifics
#   test_can_threads   concurrent link + port use (also built and run under TSan: label tsan)
set(_netns ${CMAKE_SOURCE_DIR}/tools/netns-run)

function(cahsor_can_test name dir label)
  file(GLOB _srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
  add_executable(${name} ${_srcs})
  target_link_libraries(${name} PRIVATE cahsor_catch_main cahsor_bridge_can)
  target_include_directories(${name} PRIVATE ${CAHSOR_TEST_SUPPORT})
  target_compile_definitions(${name} PRIVATE
    CAHSOR_TEST_DATA="${CAHSOR_TEST_DATA}" CAHSOR_SHARED_DIR="${CAHSOR_SHARED_DIR}"
    CAHSOR_BINARY_DIR="${CMAKE_BINARY_DIR}")
  cahsor_target_warnings(${name})
  # catch_discover_tests runs the binary through CROSSCOMPILING_EMULATOR, both to list and to run.
  set_target_properties(${name} PROPERTIES CROSSCOMPILING_EMULATOR ${_netns})
  if(label STREQUAL "tsan")
    add_dependencies(cahsor_tsan_tests ${name})
  endif()
  # Prefix "can:" so `ctest -R "^can:"` selects this area.
  catch_discover_tests(${name} TEST_PREFIX "can:" PROPERTIES LABELS ${label}
    SKIP_REGULAR_EXPRESSION "CAHSOR-SKIPPED:")
endfunction()

cahsor_can_test(test_can_unit ${CMAKE_CURRENT_SOURCE_DIR}/unit unit)
cahsor_can_test(test_can_contract ${CMAKE_CURRENT_SOURCE_DIR}/contract contract)
cahsor_can_test(test_can_threads ${CMAKE_CURRENT_SOURCE_DIR}/threads tsan)
