# Tests, one folder per area, each with its own CMakeLists.txt:
#   can/ sensors/ models/ features/ dataset/ train/ daemon/ sim/ integration/ fuzz/ systemd/ vm/
# Helpers for the areas:
#   cahsor_catch_test(<name> <dir> LIBS ... [LABELS ...] [PREFIX <p>] [NETNS] [GLOB <pattern>]
#                     [DEFINES ...] [PROPERTIES ...]): a Catch2 binary from <dir>/<pattern>
#   (default *.cpp), one CTest test per TEST_CASE, named <p><test case>. NETNS: the binary is
#   listed and run inside tools/netns-run (it opens sockets). DEFINES: extra compile definitions;
#   PROPERTIES: extra test properties (e.g. FIXTURES_REQUIRED <fixture>). Labels: unit (fast),
#   contract, integration (spawns processes), tsan, netns.
#   cahsor_python_unittest(<name> <dir> [TOP <dir>] [ENV VAR=value ...] [TIMEOUT s] [COST c]):
#   one CTest test (label unit) that runs `python3 -m unittest discover` over <dir> (TOP: the
#   top-level directory of its imports) with CAHSOR_PYTHON.
# tools/test builds the product in unity batches (CMAKE_UNITY_BUILD); tests stay one translation
# unit per file: their file-local helpers share names (Bench, kWait, kShipped, ...) on purpose.
set(CMAKE_UNITY_BUILD OFF)
set(CAHSOR_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(CAHSOR_TEST_SUPPORT ${CMAKE_CURRENT_SOURCE_DIR}/support)

# Our own Catch2 main (not libCatch2WithMain.a), so cross builds link too.
# A fuzz-only tree (CAHSOR_TESTS=OFF) has no Catch2 and no Python tests.
if(CAHSOR_TESTS)
  add_library(cahsor_catch_main STATIC ${CAHSOR_TEST_SUPPORT}/catch_main.cpp)
  target_link_libraries(cahsor_catch_main PUBLIC Catch2::Catch2)
  # Debian's interpreter has torch/scipy/numpy; the first python3 on PATH may be a pyenv build
  # without them.
  find_program(CAHSOR_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT CAHSOR_PYTHON)
    find_program(CAHSOR_PYTHON NAMES python3 REQUIRED)
  endif()
endif()
# Every binary with a "tsan" test is built by the ThreadSanitizer stage of tools/test.
add_custom_target(cahsor_tsan_tests)

function(cahsor_catch_test name dir)
  cmake_parse_arguments(ARG "NETNS" "PREFIX;GLOB" "LIBS;LABELS;DEFINES;PROPERTIES" ${ARGN})
  if(NOT ARG_GLOB)
    set(ARG_GLOB "*.cpp")
  endif()
  file(GLOB _srcs CONFIGURE_DEPENDS ${dir}/${ARG_GLOB})
  add_executable(${name} ${_srcs})
  target_link_libraries(${name} PRIVATE cahsor_catch_main ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${CAHSOR_TEST_SUPPORT})
  target_compile_definitions(${name} PRIVATE
    CAHSOR_TEST_DATA="${CAHSOR_TEST_DATA}"
    CAHSOR_BINARY_DIR="${CMAKE_BINARY_DIR}" ${ARG_DEFINES})
  cahsor_target_warnings(${name})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if("tsan" IN_LIST ARG_LABELS)
    add_dependencies(cahsor_tsan_tests ${name})
  endif()
  if(ARG_NETNS)
    # catch_discover_tests runs the binary through CROSSCOMPILING_EMULATOR, to list and to run.
    set_target_properties(${name} PROPERTIES
      CROSSCOMPILING_EMULATOR ${CMAKE_SOURCE_DIR}/tools/netns-run)
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${ARG_PREFIX}"
    PROPERTIES SKIP_REGULAR_EXPRESSION "CAHSOR-SKIPPED:" ${ARG_PROPERTIES})
  # Labels are set by a second CTest include file over the discovered names (${name}_TESTS):
  # catch_discover_tests' PROPERTIES flattens a list value, so "integration;tsan" would be lost.
  set(_labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${_labels_file} "if(${name}_TESTS)\n"
    "  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${ARG_LABELS}\")\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_labels_file})
endfunction()

function(cahsor_python_unittest name dir)
  cmake_parse_arguments(ARG "" "TOP;TIMEOUT;COST" "ENV" ${ARGN})
  set(_discover -m unittest discover -s ${dir})
  if(ARG_TOP)
    list(APPEND _discover -t ${ARG_TOP})
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -E env PYTHONDONTWRITEBYTECODE=1 ${ARG_ENV} ${CAHSOR_PYTHON} ${_discover})
  set_tests_properties(${name} PROPERTIES LABELS unit TIMEOUT ${ARG_TIMEOUT})
  if(ARG_COST)
    set_tests_properties(${name} PROPERTIES COST ${ARG_COST})
  endif()
endfunction()

set(_areas can sensors models features dataset train daemon sim integration systemd vm demo experiments
  reliability)
if(CAHSOR_MODELS_ONLY)
  set(_areas models)
endif()
if(CAHSOR_TESTS)
  foreach(_a IN LISTS _areas)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_a}/CMakeLists.txt)
      add_subdirectory(${_a})
    endif()
  endforeach()
endif()
if(CAHSOR_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
