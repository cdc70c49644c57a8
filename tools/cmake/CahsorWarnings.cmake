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

# cahsor_known_false_positives(): GCC 12's optimisers report three warnings inside libstdc++ at
# call sites in our code that are correct; they are GCC bugs. Each warning is switched off only
# for the one source file where it fires, only with GCC < 13 (the only GCC this project is built
# with; the bug reports list later releases too: check there before widening the range), and only
# in optimised configurations (the warnings need inlining; a Debug build never reports them).
#   models/src/networks.cpp      -Wrestrict: `(d ? "," : "") + std::to_string(...)` is
#                                std::string::insert of a literal into an rvalue: GCC bug 105651
#   tools/hunter-can/main.cpp    -Wrestrict: `o[k] = "1"` assigns a one-character literal:
#                                GCC bug 105329
#   tools/sim/src/recorder.cpp   -Wnull-dereference: std::vector<can_frame_t>::resize of an empty
#                                vector (default-append): GCC bug 108860
# Called once from the top-level CMakeLists.txt, after every target exists.
function(cahsor_known_false_positives)
  set(_gcc12_opt
      "$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>,$<NOT:$<CONFIG:Debug>>>")
  foreach(_case IN ITEMS "cahsor_models|models/src/networks.cpp|restrict"
                         "hunter-can|tools/hunter-can/main.cpp|restrict"
                         "cahsor_sim|tools/sim/src/recorder.cpp|null-dereference")
    string(REPLACE "|" ";" _case "${_case}")
    list(GET _case 0 _target)
    list(GET _case 1 _file)
    list(GET _case 2 _warning)
    if(TARGET ${_target})
      set_property(SOURCE ${CMAKE_SOURCE_DIR}/${_file} TARGET_DIRECTORY ${_target}
        APPEND PROPERTY COMPILE_OPTIONS "$<${_gcc12_opt}:-Wno-${_warning}>")
    endif()
  endforeach()
endfunction()
