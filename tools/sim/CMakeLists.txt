# hunter-sim: the MuJoCo hardware-in-the-loop world (issue 6). cahsor_sim is the library (world,
# terrain, sensors, vehicle firmware model, drivers, faults); hunter-sim and hunter-sim-bench are
# thin programs on it. Needs Debian's libmujoco-dev (MuJoCo 2.2.2), no renderer.
find_package(mujoco REQUIRED)
# Debian's mujocoConfig names /usr/include/libqhull_r/ as an include path although libqhull-dev
# is not installed (and not needed by the public headers): keep only the paths that exist.
get_target_property(_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(_mj_inc_ok "")
foreach(_p IN LISTS _mj_inc)
  if(EXISTS "${_p}")
    list(APPEND _mj_inc_ok "${_p}")
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mj_inc_ok}")

cahsor_lcm_types(cahsor_sim_lcmtypes ${CMAKE_CURRENT_SOURCE_DIR}/lcmtypes)
file(GLOB _sim_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(cahsor_sim STATIC ${_sim_srcs})
target_include_directories(cahsor_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cahsor_sim PUBLIC mujoco::mujoco yaml-cpp Eigen3::Eigen Threads::Threads
  cahsor_bridge_can cahsor_bridge_imu cahsor_bridge_gps cahsor_bridge_lcmtypes
  cahsor_daemon_lcmtypes cahsor_sim_lcmtypes ${OpenCV_LIBS} util)
target_compile_definitions(cahsor_sim PRIVATE
  CAHSOR_SIM_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config/sim")
# LCM 1.3.1's generated (de)coders move doubles through int64_t pointers (lcm_coretypes.h
# __double_decode_array), which breaks strict aliasing: GCC 12 at -O2 then decodes every double
# of a value-initialised message as 0 (test/sim/test_recording.cpp catches it). Code that
# encodes or decodes LCM messages is compiled without that assumption.
target_compile_options(cahsor_sim PRIVATE -fno-strict-aliasing)
cahsor_target_warnings(cahsor_sim)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(hunter-sim ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  target_link_libraries(hunter-sim PRIVATE cahsor_sim)
  cahsor_target_warnings(hunter-sim)
  install(TARGETS hunter-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(CAHSOR_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench.cpp)
  add_executable(hunter-sim-bench ${CMAKE_CURRENT_SOURCE_DIR}/bench.cpp)
  target_link_libraries(hunter-sim-bench PRIVATE cahsor_sim)
  cahsor_target_warnings(hunter-sim-bench)
endif()
