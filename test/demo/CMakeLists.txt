# tools/run-demo end to end, short: 8 s of simulated shared-control driving per arm (envelope
# only, then CAHSOR where the daemon has the learned filter) with this tree's binaries (no
# install, no build), then the summaries are checked: 0x111 at about 50 Hz at the vehicle, a
# supervisor that reached ACTIVE, the paper's metrics per terrain side by side, the plots; then a
# dataset built from the envelope arm's recording (cahsord's own, no truth channel in it).
# run-demo enters tools/netns-run itself (LCM and the UDP CAN ports stay on a private loopback).
if(TARGET cahsord AND TARGET hunter-sim AND TARGET cahsor-lcm-decode AND TARGET cahsor-dataset)
  add_test(NAME run_demo_short
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/demo)
  set_tests_properties(run_demo_short PROPERTIES LABELS "integration" TIMEOUT 180 COST 30)
endif()
