# cahsor_safety: the safety core (src/safety): supervisor, envelope, final transmit check,
# engage / enable / fault-clear protocols, thread health. Pure (time passed in, no I/O), small,
# measured for coverage and mutation-tested (tools/safety-coverage, tools/mutate-safety).
# cahsor_daemon_core: queues, configuration, sd_notify on top of it: no CAN port, serial, LCM or
# model dependency, so its unit tests build and run on their own.
# cahsor_daemon: the thread modules (src/modules), sources, telemetry on top of it. cahsord is a
# thin main() on that.
cahsor_lcm_types(cahsor_daemon_lcmtypes ${CMAKE_CURRENT_SOURCE_DIR}/lcmtypes)
cahsor_glob_library(cahsor_safety ${CMAKE_CURRENT_SOURCE_DIR}/src/safety
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPS cahsor_bridge_common cahsor_bridge_can)
cahsor_glob_library(cahsor_daemon_core ${CMAKE_CURRENT_SOURCE_DIR}/src/core
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPS cahsor_safety cahsor_bridge_common yaml-cpp)
cahsor_glob_library(cahsor_daemon ${CMAKE_CURRENT_SOURCE_DIR}/src
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPS cahsor_daemon_core cahsor_bridge cahsor_models cahsor_features cahsor_daemon_lcmtypes
       cahsor_bridge_lcmtypes yaml-cpp)
# The thread bodies' modules (src/modules/, one per thread) are part of cahsor_daemon.
file(GLOB _daemon_modules CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/modules/*.cpp)
target_sources(cahsor_daemon PRIVATE ${_daemon_modules})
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

# One jar with every LCM type of the project (firmware_bridge + daemon), so lcm-spy decodes every
# channel (tools/lcm-spy puts it on the class path). Built with the rest when a JDK is present.
find_program(CAHSOR_JAVAC javac)
find_program(CAHSOR_JAR jar)
find_file(CAHSOR_LCM_JAVA_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
if(CAHSOR_JAVAC AND CAHSOR_JAR AND CAHSOR_LCM_JAVA_JAR)
  get_property(_java_dirs GLOBAL PROPERTY CAHSOR_LCM_JAVA_DIRS)
  get_property(_gen_targets GLOBAL PROPERTY CAHSOR_LCM_GEN_TARGETS)
  set(_jar ${CMAKE_BINARY_DIR}/cahsor-lcmtypes.jar)
  set(_classes ${CMAKE_CURRENT_BINARY_DIR}/lcm_java_classes)
  # The .lcm files themselves, so a new or changed type rebuilds the jar (a target in DEPENDS
  # only orders the build, it does not make the jar out of date).
  file(GLOB _lcm_files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/firmware_bridge/lcmtypes/*.lcm
       ${CMAKE_CURRENT_SOURCE_DIR}/lcmtypes/*.lcm)
  add_custom_command(OUTPUT ${_jar}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tools/build-lcm-jar.sh ${CAHSOR_JAVAC} ${CAHSOR_JAR}
            ${CAHSOR_LCM_JAVA_JAR} ${_jar} ${_classes} ${_java_dirs}
    DEPENDS ${_gen_targets} ${_lcm_files} ${CMAKE_CURRENT_SOURCE_DIR}/tools/build-lcm-jar.sh
    COMMENT "javac + jar: cahsor-lcmtypes.jar (every LCM type, for lcm-spy)")
  add_custom_target(cahsor_lcm_jar ALL DEPENDS ${_jar})
  add_dependencies(cahsor_lcm_jar ${_gen_targets})
  install(FILES ${_jar} DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
endif()

if(CAHSOR_BENCH)
  add_subdirectory(bench)
endif()
