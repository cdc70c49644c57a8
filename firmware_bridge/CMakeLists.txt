# cahsor_bridge: the hardware edge. Drivers parse bytes and know nothing of policy.
# One static library per component (src/<component>/*.cpp), so a component builds and tests on
# its own; cahsor_bridge links them all. Public headers: include/cahsor/bridge/.

add_library(cahsor_bridge_common INTERFACE)
target_include_directories(cahsor_bridge_common INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cahsor_bridge_common INTERFACE Threads::Threads)

# Raw-sensor and input LCM types (camera images, teleop commands). Telemetry types live in daemon/.
cahsor_lcm_types(cahsor_bridge_lcmtypes ${CMAKE_CURRENT_SOURCE_DIR}/lcmtypes)

cahsor_glob_library(cahsor_bridge_can ${CMAKE_CURRENT_SOURCE_DIR}/src/can
  DEPS cahsor_bridge_common)
cahsor_glob_library(cahsor_bridge_serial ${CMAKE_CURRENT_SOURCE_DIR}/src/serial
  DEPS cahsor_bridge_common)
cahsor_glob_library(cahsor_bridge_imu ${CMAKE_CURRENT_SOURCE_DIR}/src/imu
  DEPS cahsor_bridge_common cahsor_bridge_serial Eigen3::Eigen)
cahsor_glob_library(cahsor_bridge_gps ${CMAKE_CURRENT_SOURCE_DIR}/src/gps
  DEPS cahsor_bridge_common cahsor_bridge_serial Eigen3::Eigen)
cahsor_glob_library(cahsor_bridge_auth ${CMAKE_CURRENT_SOURCE_DIR}/src/auth
  DEPS cahsor_bridge_common cahsor_bridge_lcmtypes PkgConfig::SODIUM)
cahsor_glob_library(cahsor_bridge_human ${CMAKE_CURRENT_SOURCE_DIR}/src/human
  DEPS cahsor_bridge_common cahsor_bridge_can cahsor_bridge_auth cahsor_bridge_lcmtypes)
cahsor_glob_library(cahsor_bridge_camera ${CMAKE_CURRENT_SOURCE_DIR}/src/camera
  DEPS cahsor_bridge_common cahsor_bridge_lcmtypes ${OpenCV_LIBS} Eigen3::Eigen)

add_library(cahsor_bridge INTERFACE)
target_link_libraries(cahsor_bridge INTERFACE
  cahsor_bridge_can cahsor_bridge_serial cahsor_bridge_imu cahsor_bridge_gps
  cahsor_bridge_auth cahsor_bridge_human cahsor_bridge_camera)
