# Models tests.
#   test_models        (test_*.cpp): kernels per backend against the scalar reference, the weight
#                      loader on damaged files, the factorised query path against the plain one.
#                      Self-contained (weights are random, written by the test itself).
#   test_models_golden (golden_*.cpp): every network on every backend against the PyTorch golden
#                      vectors that test/models/golden generates at test time (CTest fixture).
#   test_models_tsan   (tsan_*.cpp, label tsan): the query thread pool, run under TSan by tools/test.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/golden/CMakeLists.txt)
  add_subdirectory(golden)
endif()

set(_models_args ${CMAKE_CURRENT_SOURCE_DIR} LIBS cahsor_models
  DEFINES CAHSOR_MODELS_GOLDEN_DIR="${CAHSOR_MODELS_GOLDEN_DIR}")
cahsor_catch_test(test_models ${_models_args} GLOB "test_*.cpp" LABELS unit)
if(CAHSOR_MODELS_GOLDEN_DIR)
  cahsor_catch_test(test_models_golden ${_models_args} GLOB "golden_*.cpp" LABELS unit
    PROPERTIES FIXTURES_REQUIRED cahsor_models_golden)
  # The golden tests again on each shipped weight file and its vectors (FORMAT.md §5), with the
  # hidden [.shipped] checks of a trained file.
  foreach(_w IN LISTS CAHSOR_SHIPPED_WEIGHTS)
    get_filename_component(_name ${_w} NAME_WE)
    add_test(NAME models_golden_${_name}
      COMMAND test_models_golden "[golden],[factorised],[.shipped]")
    set_tests_properties(models_golden_${_name} PROPERTIES
      ENVIRONMENT "CAHSOR_GOLDEN_WEIGHTS=${_w};CAHSOR_GOLDEN_VECTORS=${CAHSOR_MODELS_GOLDEN_DIR}/vectors_${_name}.cahw"
      FIXTURES_REQUIRED cahsor_models_golden_${_name} LABELS "unit;shipped" TIMEOUT 900)
  endforeach()
  # QueryPool's threads under ThreadSanitizer (tools/test's tsan stage builds cahsor_tsan_tests).
  cahsor_catch_test(test_models_tsan ${_models_args} GLOB "tsan_*.cpp" LABELS tsan
    PROPERTIES FIXTURES_REQUIRED cahsor_models_golden)
endif()
