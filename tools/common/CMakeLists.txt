# Code shared by the sensor command-line tools (cahsor-gps, cahsor-imu): their `listen` command
# and strict option parsing. Tool policy (printing, stop conditions), so it lives here and not in
# the drivers.
add_library(cahsor_tools_common STATIC listen.cpp)
target_include_directories(cahsor_tools_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cahsor_tools_common PUBLIC cahsor_bridge_serial)
cahsor_target_warnings(cahsor_tools_common)
