# cahsor_lcm_types(<target> <dir>): generate C++ headers (and Java classes for lcm-spy) from every
# .lcm file in <dir> with lcm-gen at build time. <target> is an INTERFACE library whose include
# directory holds the generated headers; <target>_java is the list of generated .java files.
# Debian's LCM 1.3.1 ships no CMake package config (only pkg-config `lcm`), hence this helper.
function(cahsor_lcm_types target dir)
  file(GLOB _lcm CONFIGURE_DEPENDS ${dir}/*.lcm)
  if(NOT _lcm)
    add_library(${target} INTERFACE)
    target_link_libraries(${target} INTERFACE PkgConfig::LCM)
    target_compile_options(${target} INTERFACE -fno-strict-aliasing)
    return()
  endif()
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/${target})
  set(_stamp ${_out}/.stamp)
  add_custom_command(OUTPUT ${_stamp}
    COMMAND ${CMAKE_COMMAND} -E remove_directory ${_out}/cpp ${_out}/java
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_out}/cpp ${_out}/java
    COMMAND ${LCM_GEN} --cpp --cpp-std c++11 --cpp-hpath ${_out}/cpp ${_lcm}
    COMMAND ${LCM_GEN} --java --jpath ${_out}/java ${_lcm}
    COMMAND ${CMAKE_COMMAND} -E touch ${_stamp}
    DEPENDS ${_lcm}
    COMMENT "lcm-gen ${target}")
  add_custom_target(${target}_gen DEPENDS ${_stamp})
  add_library(${target} INTERFACE)
  add_dependencies(${target} ${target}_gen)
  target_include_directories(${target} SYSTEM INTERFACE ${_out}/cpp)
  target_link_libraries(${target} INTERFACE PkgConfig::LCM)
  # LCM 1.3.1's lcm_coretypes.h (inlined into every generated type) encodes and decodes doubles
  # and floats through int64_t* / int32_t* casts of the same memory: with strict aliasing, GCC 12
  # at -O2 drops the decoded values (a {}-initialised message came back all zeros). Every target
  # that includes generated types compiles without strict-aliasing assumptions.
  target_compile_options(${target} INTERFACE -fno-strict-aliasing)
  set_property(GLOBAL APPEND PROPERTY CAHSOR_LCM_JAVA_DIRS ${_out}/java)
  set_property(GLOBAL APPEND PROPERTY CAHSOR_LCM_GEN_TARGETS ${target}_gen)
endfunction()
