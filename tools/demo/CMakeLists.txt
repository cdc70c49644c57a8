# tools/run-demo helpers. cahsor-demo-relay: the demo's RC operator (flips the deadman once the
# daemon is up) as a CAN relay between hunter-sim and cahsord; see deadman_relay.cpp.
add_executable(cahsor-demo-relay ${CMAKE_CURRENT_SOURCE_DIR}/deadman_relay.cpp)
target_link_libraries(cahsor-demo-relay PRIVATE cahsor_bridge_can)
cahsor_target_warnings(cahsor-demo-relay)
