add_executable(cahsor-gps main.cpp)
target_link_libraries(cahsor-gps PRIVATE cahsor_bridge_gps cahsor_tools_common)
cahsor_target_warnings(cahsor-gps)
install(TARGETS cahsor-gps RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(CAHSOR_TESTS)
  set(_captures ${CMAKE_SOURCE_DIR}/test/data/gpsd-captures)
  # Decodes real receiver captures and checks the JSON against gpsd's expected output
  # (check_decode.py compares every fix with the .chk TPV records).
  foreach(_log ublox-neo-m8p ublox-zed-f9p-rtk ublox-zed-f9p-hp ublox-neo-m8n ublox-lea-m8f
               ublox-neo-f9v ublox-zed-f9t-ubx_nmea_l5 nmea-rtk ublox-zed-f9p-nmea)
    add_test(NAME cahsor_gps_decode_${_log}
      COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_decode.py $<TARGET_FILE:cahsor-gps>
              ${_captures}/${_log}.log)
    set_tests_properties(cahsor_gps_decode_${_log} PROPERTIES LABELS unit)
  endforeach()
endif()

if(CAHSOR_TESTS)
  add_test(NAME cahsor_gps_listen_pty
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_listen.py gps $<TARGET_FILE:cahsor-gps>)
  set_tests_properties(cahsor_gps_listen_pty PROPERTIES LABELS integration)
endif()
