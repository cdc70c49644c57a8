# Models tests: kernels per backend against the scalar reference, the weight-file loader, the
# networks against PyTorch golden vectors, and the factorised query path against the plain one.
cahsor_catch_test(test_models ${CMAKE_CURRENT_SOURCE_DIR} LIBS cahsor_models)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/golden/CMakeLists.txt)
  add_subdirectory(golden)
endif()
