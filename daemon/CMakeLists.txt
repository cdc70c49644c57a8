# cahsor_daemon: threads, queues, supervisor, filters, telemetry. cahsord is a thin main() on it.
cahsor_lcm_types(cahsor_daemon_lcmtypes ${CMAKE_CURRENT_SOURCE_DIR}/lcmtypes)
cahsor_glob_library(cahsor_daemon ${CMAKE_CURRENT_SOURCE_DIR}/src
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPS cahsor_bridge cahsor_models cahsor_daemon_lcmtypes yaml-cpp)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(cahsord ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  target_link_libraries(cahsord PRIVATE cahsor_daemon)
  cahsor_target_warnings(cahsord)
  install(TARGETS cahsord RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
endif()
