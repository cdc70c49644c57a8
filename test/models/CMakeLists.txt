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
  # QueryPool's threads under ThreadSanitizer (tools/test's tsan stage builds cahsor_tsan_tests).
  cahsor_catch_test(test_models_tsan ${_models_args} GLOB "tsan_*.cpp" LABELS tsan
    PROPERTIES FIXTURES_REQUIRED cahsor_models_golden)
endif()
