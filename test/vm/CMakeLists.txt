# Tests that need a real kernel CAN stack or systemd as PID 1: they run in the test guest
# (tools/vm/, not under CTest here): test/vm/socketcan.sh and test/vm/systemd.sh. Built here:
#   cahsor-sandbox-probe  tries what cahsord.service must not allow (test/vm/systemd.sh)
add_executable(cahsor-sandbox-probe sandbox_probe.cpp)
cahsor_target_warnings(cahsor-sandbox-probe)
