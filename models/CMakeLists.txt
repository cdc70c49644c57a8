# cahsor_models: the learned part. Kernels (scalar reference + SIMD backends chosen at run time),
# networks, the weight-file loader. Depends on nothing else in the project.
#
# Each SIMD backend is its own translation unit compiled with its own flags, so the rest of the
# library stays baseline x86-64 / ARMv8-A and runs on any CPU of the family.
file(GLOB _models_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
set(_isa_srcs "")
# -O3 for the shipped kernels; -O1 in sanitizer and fuzzing trees, which test correctness, not
# speed: the instrumented -O3 build of one backend takes ten times as long to compile (about
# 150 s against 15 s for kernels_avx512.cpp under ASan + UBSan), the longest step of CI's build.
set(_isa_opt "-O3")
if(CAHSOR_SANITIZE OR CAHSOR_FUZZ)
  set(_isa_opt "-O1")
endif()
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set(_avx2 ${CMAKE_CURRENT_SOURCE_DIR}/src/x86/kernels_avx2.cpp)
  set(_avx512 ${CMAKE_CURRENT_SOURCE_DIR}/src/x86/kernels_avx512.cpp)
  set_source_files_properties(${_avx2} PROPERTIES COMPILE_OPTIONS "${_isa_opt};-mavx2;-mfma")
  set_source_files_properties(${_avx512} PROPERTIES COMPILE_OPTIONS
    "${_isa_opt};-mavx512f;-mavx512dq;-mavx512bw;-mavx512vl;-mfma;-mavx2;-mprefer-vector-width=512")
  list(APPEND _isa_srcs ${_avx2} ${_avx512})
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  set(_neon ${CMAKE_CURRENT_SOURCE_DIR}/src/arm/kernels_neon.cpp)
  set_source_files_properties(${_neon} PROPERTIES COMPILE_OPTIONS "${_isa_opt}")
  list(APPEND _isa_srcs ${_neon})
endif()

add_library(cahsor_models STATIC ${_models_srcs} ${_isa_srcs})
target_include_directories(cahsor_models PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(cahsor_models PUBLIC Threads::Threads)
# The kernels are the hot path of every build type; keep them optimised even in Debug trees
# (sanitizers still instrument them).
target_compile_options(cahsor_models PRIVATE $<$<CONFIG:Debug>:-O1>)
cahsor_target_warnings(cahsor_models)

if(CAHSOR_BENCH AND NOT CMAKE_CROSSCOMPILING AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

# cahsor_features: the feature pipeline the daemon and the dataset builder (tools/dataset) share:
# the attitude-aware ground camera, patch cutting and the paper's labels. It needs the bridge's
# camera calibration and OpenCV, so a models-only (cross) build has no feature library.
if(NOT CAHSOR_MODELS_ONLY)
  cahsor_glob_library(cahsor_features ${CMAKE_CURRENT_SOURCE_DIR}/features/src
    INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/features/include
    DEPS cahsor_bridge_camera Eigen3::Eigen)
endif()
