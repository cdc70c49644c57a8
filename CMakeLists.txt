cmake_minimum_required(VERSION 3.25)
project(cahsord VERSION 0.1.0 LANGUAGES C CXX)

# ---------------------------------------------------------------------------------------------
# Options. One build tree per configuration: tools/test builds several of them side by side.
# ---------------------------------------------------------------------------------------------
option(CAHSOR_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
set(CAHSOR_SANITIZE "" CACHE STRING
    "Comma-separated sanitizers for every target: address,undefined | thread | empty")
option(CAHSOR_FUZZ "Build the libFuzzer harnesses (needs clang)" OFF)
option(CAHSOR_BENCH "Build the benchmark programs" ON)
option(CAHSOR_TESTS "Build the tests" ON)
option(CAHSOR_SIM "Build the MuJoCo simulator (needs libmujoco-dev)" ON)
# Test-only fault hooks (CAHSOR_TEST_STALL, mailbox contention): compiled into test builds only,
# never into a binary that ships. tools/test turns them on; an install build leaves them off.
option(CAHSOR_TEST_HOOKS "Compile test-only fault hooks into cahsord and the libraries" OFF)
# A cross build (e.g. aarch64 under qemu) only builds what runs on the vehicle's model path.
option(CAHSOR_MODELS_ONLY "Build only the models library and its tests (cross/NEON builds)" OFF)

# The product compiles in unity batches unless told otherwise: about 40 % less build time on two
# cores, and every tree (CI's and a user's) compiles the same units. The tests opt out
# (test/CMakeLists.txt). -DCMAKE_UNITY_BUILD=OFF for file-by-file rebuilds while editing.
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON CACHE BOOL "Compile the product in unity batches")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/tools/cmake)
include(GNUInstallDirs)
include(CahsorWarnings)

# ---------------------------------------------------------------------------------------------
# Sanitizers apply to everything built in this tree (libraries, tests, tools).
# ---------------------------------------------------------------------------------------------
if(CAHSOR_SANITIZE)
  string(REPLACE "," ";" _san_list "${CAHSOR_SANITIZE}")
  set(_san_flags "")
  foreach(_s IN LISTS _san_list)
    list(APPEND _san_flags "-fsanitize=${_s}")
  endforeach()
  list(APPEND _san_flags -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_compile_options(${_san_flags})
  add_link_options(${_san_flags})
  add_compile_definitions(CAHSOR_SANITIZED=1)
endif()

if(CAHSOR_TEST_HOOKS)
  add_compile_definitions(CAHSOR_TEST_HOOKS=1)
endif()

if(CAHSOR_FUZZ)
  # Coverage instrumentation for every library; the harnesses add -fsanitize=fuzzer themselves.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

if(CAHSOR_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  include(Catch)
endif()

add_subdirectory(models)
if(NOT CAHSOR_MODELS_ONLY)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
  pkg_check_modules(LIBSERIAL REQUIRED IMPORTED_TARGET libserial)
  pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
  find_package(yaml-cpp REQUIRED)
  include(FindCahsorOpenCV)
  find_program(LCM_GEN lcm-gen REQUIRED)
  include(CahsorLcm)

  add_subdirectory(firmware_bridge)
  add_subdirectory(daemon)
  add_subdirectory(tools)
  add_subdirectory(config)
  add_subdirectory(systemd)
endif()
if(CAHSOR_TESTS OR CAHSOR_FUZZ)
  add_subdirectory(test)
endif()
cahsor_known_false_positives()
