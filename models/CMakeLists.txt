# cahsor_models: the learned part. Kernels (scalar reference + SIMD backends chosen at run time),
# networks, the weight-file loader. Depends on nothing else in the project.
cahsor_glob_library(cahsor_models ${CMAKE_CURRENT_SOURCE_DIR}/src
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)
