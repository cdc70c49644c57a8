# cahsor_daemon_core: the pure part (supervisor, envelope, queues, configuration, sd_notify):
# no CAN, serial, LCM or model dependency, so its unit tests build and run on their own.
# cahsor_daemon: threads, sources, telemetry on top of it. cahsord is a thin main() on that.
cahsor_lcm_types(cahsor_daemon_lcmtypes ${CMAKE_CURRENT_SOURCE_DIR}/lcmtypes)
cahsor_glob_library(cahsor_daemon_core ${CMAKE_CURRENT_SOURCE_DIR}/src/core
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPS cahsor_bridge_common yaml-cpp)
cahsor_glob_library(cahsor_daemon ${CMAKE_CURRENT_SOURCE_DIR}/src
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPS cahsor_daemon_core cahsor_bridge cahsor_models cahsor_daemon_lcmtypes
       cahsor_bridge_lcmtypes yaml-cpp)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(cahsord ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  target_link_libraries(cahsord PRIVATE cahsor_daemon)
  cahsor_target_warnings(cahsord)
  install(TARGETS cahsord RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
endif()

# cahsor-lcm-decode: prints an lcm-logger recording of the cahsord channels, decoded.
add_executable(cahsor-lcm-decode ${CMAKE_CURRENT_SOURCE_DIR}/tools/lcm_decode.cpp)
target_link_libraries(cahsor-lcm-decode PRIVATE cahsor_daemon_lcmtypes cahsor_bridge_lcmtypes)
cahsor_target_warnings(cahsor-lcm-decode)
install(TARGETS cahsor-lcm-decode RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
