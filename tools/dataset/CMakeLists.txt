# cahsor-dataset: recordings (lcm-logger logs of the CAHSOR_* channels, from the vehicle or the
# simulator) -> training shards (README.md). cahsor_dataset is the library (the tests and the fuzz
# harness use it); cahsor-dataset a thin program on it.
cahsor_glob_library(cahsor_dataset ${CMAKE_CURRENT_SOURCE_DIR}/src
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPS cahsor_features cahsor_bridge_can cahsor_bridge_imu cahsor_bridge_gps cahsor_bridge_camera
       cahsor_daemon cahsor_daemon_lcmtypes cahsor_bridge_lcmtypes Eigen3::Eigen yaml-cpp
       PkgConfig::SODIUM)
# LCM 1.3's generated decoders store doubles through int64_t pointers (lcm_coretypes.h
# __double_decode_array): with strict aliasing GCC may keep a field's previous value (seen here:
# a value-initialised gps_fix_t decoded to latitude 0). Every target here that decodes LCM
# messages is built without the aliasing assumption.
target_compile_options(cahsor_dataset PRIVATE -fno-strict-aliasing)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(cahsor-dataset ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  target_link_libraries(cahsor-dataset PRIVATE cahsor_dataset)
  target_compile_definitions(cahsor-dataset PRIVATE CAHSOR_VERSION="${PROJECT_VERSION}")
  cahsor_target_warnings(cahsor-dataset)
  install(TARGETS cahsor-dataset RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# Checking a simulator-made dataset against the simulator's ground truth (the truth channel is
# read here and nowhere in the builder). Only with the simulator's LCM types.
if(CAHSOR_SIM)
  add_library(cahsor_dataset_truth STATIC ${CMAKE_CURRENT_SOURCE_DIR}/truth/truth_check.cpp)
  target_include_directories(cahsor_dataset_truth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/truth)
  target_link_libraries(cahsor_dataset_truth PUBLIC cahsor_dataset cahsor_sim_lcmtypes)
  target_compile_options(cahsor_dataset_truth PRIVATE -fno-strict-aliasing)
  cahsor_target_warnings(cahsor_dataset_truth)
  add_executable(cahsor-dataset-check ${CMAKE_CURRENT_SOURCE_DIR}/truth/main.cpp)
  target_link_libraries(cahsor-dataset-check PRIVATE cahsor_dataset_truth)
  cahsor_target_warnings(cahsor-dataset-check)
endif()
