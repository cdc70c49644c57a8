add_executable(cahsor-imu main.cpp)
target_link_libraries(cahsor-imu PRIVATE cahsor_bridge_imu)
cahsor_target_warnings(cahsor-imu)
install(TARGETS cahsor-imu RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
