# tools/reliability's Python tools that can be checked without a HIL run: thread_stalls.py (the gap
# bookkeeping on scripted samples, and the tool on a live child process).
find_program(CAHSOR_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT CAHSOR_PYTHON)
  message(STATUS "reliability_python_unittest: no /usr/bin/python3, not registered")
  return()
endif()
add_test(NAME reliability_python_unittest
  COMMAND ${CAHSOR_PYTHON} -m unittest discover -s ${CMAKE_SOURCE_DIR}/tools/reliability/tests)
set_tests_properties(reliability_python_unittest PROPERTIES LABELS unit TIMEOUT 120)
