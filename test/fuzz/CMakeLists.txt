# libFuzzer harnesses: every fuzz_<name>.cpp here becomes the binary fuzz_<name>, linked against
# the bridge libraries (some also against the models library, the daemon's configuration or its
# LCM types, or the dataset builder, below). Seed corpora live in corpus/<name>/. tools/test runs
# each briefly; tools/fuzz-long runs them for hours on a persistent corpus, or one by hand:
#   build/fuzz/test/fuzz/fuzz_<name> -max_total_time=600 test/fuzz/corpus/<name>
add_custom_target(cahsor_fuzzers)
file(GLOB _fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(_src IN LISTS _fuzzers)
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE cahsor_bridge)
  target_compile_options(${_name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${_name} PRIVATE -fsanitize=fuzzer)
  cahsor_target_warnings(${_name})
  add_dependencies(cahsor_fuzzers ${_name})
endforeach()
target_link_libraries(fuzz_weight_file PRIVATE cahsor_models)
target_link_libraries(fuzz_config PRIVATE cahsor_daemon_core)
target_link_libraries(fuzz_fault_clear PRIVATE cahsor_daemon_lcmtypes)
target_link_libraries(fuzz_course_request PRIVATE cahsor_daemon_lcmtypes cahsor_planner)
target_link_libraries(fuzz_lcm_log PRIVATE cahsor_dataset)
