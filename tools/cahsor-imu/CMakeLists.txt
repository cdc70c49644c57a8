add_executable(cahsor-imu main.cpp)
target_link_libraries(cahsor-imu PRIVATE cahsor_bridge_imu cahsor_tools_common)
cahsor_target_warnings(cahsor-imu)
install(TARGETS cahsor-imu RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(CAHSOR_TESTS)
  add_test(NAME cahsor_imu_decode_reference_stream
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_decode.py $<TARGET_FILE:cahsor-imu>)
  set_tests_properties(cahsor_imu_decode_reference_stream PROPERTIES LABELS unit)
endif()
if(CAHSOR_TESTS)
  add_test(NAME cahsor_imu_listen_pty
    COMMAND python3 ${CMAKE_SOURCE_DIR}/tools/cahsor-gps/check_listen.py imu
            $<TARGET_FILE:cahsor-imu>)
  set_tests_properties(cahsor_imu_listen_pty PROPERTIES LABELS integration)
endif()
