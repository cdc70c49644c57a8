# cahsor_target_warnings(<target>): the warning set every product target is built with.
# CAHSOR_WERROR turns them into errors (CI does).
function(cahsor_target_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wunused
    -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
  if(CAHSOR_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# cahsor_glob_library(<name> <dir> [INCLUDE <dir>] [DEPS ...] [PRIVATE_DEPS ...]): a static
# library from every .cpp in <dir> (CONFIGURE_DEPENDS, so adding a file needs no CMake edit).
function(cahsor_glob_library name dir)
  cmake_parse_arguments(ARG "" "INCLUDE" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(NOT _srcs)
    # A component whose sources have not landed yet: keep the target so dependents configure.
    add_library(${name} INTERFACE)
    target_link_libraries(${name} INTERFACE ${ARG_DEPS})
    if(ARG_INCLUDE)
      target_include_directories(${name} INTERFACE $<BUILD_INTERFACE:${ARG_INCLUDE}>)
    endif()
    return()
  endif()
  add_library(${name} STATIC ${_srcs})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  if(ARG_INCLUDE)
    target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${ARG_INCLUDE}>)
  endif()
  cahsor_target_warnings(${name})
endfunction()
