# cmake -P tools/cmake/lcm_harden.cmake -DDIR=<lcm-gen --cpp output>: bounds the length fields in
# the C++ decoders that lcm-gen 1.3.1 generates, in place. Its decoders trust them:
#  - a string: `if(__s_len__ > maxlen - pos) return -1; s.assign(p, __s_len__ - 1);` lets a length
#    of 0 or below through: assign() of (size_t)(len - 1) throws std::length_error, which, thrown
#    inside an LCM callback, unwinds through LCM's C code and ends the process; INT32_MIN - 1
#    overflows to INT32_MAX, so assign() allocates 2 GiB and reads that far past the datagram;
#  - a variable-length array: `v.resize(this->n)` runs before the bytes are checked, so a negative
#    n throws the same way and a large one allocates (and zeroes) up to 2 GiB for a datagram of a
#    few bytes.
# One datagram from anyone on the LAN, before any MAC is checked, could so crash cahsord (found by
# test/fuzz/fuzz_teleop_lcm). After this: a string needs 1 <= length <= the bytes left, an array
# 0 <= count <= the bytes left (every element takes at least one byte), or decode() returns -1.
# A generated file that does not look as expected fails the build rather than going unguarded.
cmake_minimum_required(VERSION 3.25)
if(NOT DIR)
  message(FATAL_ERROR "lcm_harden.cmake: -DDIR=<directory of generated headers> is required")
endif()
file(GLOB_RECURSE _headers ${DIR}/*.hpp)
foreach(_h IN LISTS _headers)
  file(READ ${_h} _src)
  string(REGEX MATCHALL "\\.assign\\(" _assigns "${_src}")
  string(REGEX MATCHALL "\\.resize\\(" _resizes "${_src}")
  string(REGEX REPLACE "if\\(__([A-Za-z0-9_]+)_len__ > maxlen - pos\\) return -1;"
         "if(__\\1_len__ <= 0 || __\\1_len__ > maxlen - pos) return -1;" _src "${_src}")
  string(REGEX REPLACE "\n( *)(this->[A-Za-z0-9_]+(\\[a[0-9]+\\])*)\\.resize\\(this->([A-Za-z0-9_]+)\\);"
         "\n\\1if(this->\\4 < 0 || this->\\4 > maxlen - pos) return -1;\n\\1\\2.resize(this->\\4);"
         _src "${_src}")
  string(REGEX MATCHALL "_len__ <= 0 \\|\\| " _string_guards "${_src}")
  string(REGEX MATCHALL " < 0 \\|\\| this->[A-Za-z0-9_]+ > maxlen - pos\\) return -1" _array_guards
         "${_src}")
  list(LENGTH _assigns _na)
  list(LENGTH _string_guards _ng)
  list(LENGTH _resizes _nr)
  list(LENGTH _array_guards _nag)
  if(NOT _na EQUAL _ng OR NOT _nr EQUAL _nag)
    message(FATAL_ERROR "lcm_harden.cmake: ${_h}: ${_na} string decodes with ${_ng} guards, "
                        "${_nr} array resizes with ${_nag} guards: lcm-gen's output is not what "
                        "this script knows; update it")
  endif()
  file(WRITE ${_h} "${_src}")
endforeach()
