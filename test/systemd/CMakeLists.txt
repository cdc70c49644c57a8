# systemd unit checks (offline; no running systemd needed).
find_program(SYSTEMD_ANALYZE systemd-analyze)
if(NOT SYSTEMD_ANALYZE)
  message(STATUS "systemd-analyze not found: unit checks not registered")
  return()
endif()
set(_args ${CMAKE_BINARY_DIR}/systemd ${CMAKE_SOURCE_DIR}/systemd $<TARGET_FILE:cahsord>
          ${CMAKE_SOURCE_DIR}/config/vehicle.yaml)
add_test(NAME systemd_units_verify
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh ${_args} verify)
add_test(NAME systemd_units_security
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh ${_args} security)
set_tests_properties(systemd_units_verify systemd_units_security PROPERTIES LABELS "unit;systemd")
