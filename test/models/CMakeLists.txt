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

function(cahsor_models_test name glob labels)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${glob})
  add_executable(${name} ${_srcs})
  target_link_libraries(${name} PRIVATE cahsor_catch_main cahsor_models)
  target_include_directories(${name} PRIVATE ${CAHSOR_TEST_SUPPORT})
  target_compile_definitions(${name} PRIVATE
    CAHSOR_TEST_DATA="${CAHSOR_TEST_DATA}" CAHSOR_SHARED_DIR="${CAHSOR_SHARED_DIR}"
    CAHSOR_BINARY_DIR="${CMAKE_BINARY_DIR}" CAHSOR_MODELS_GOLDEN_DIR="${CAHSOR_MODELS_GOLDEN_DIR}")
  cahsor_target_warnings(${name})
  catch_discover_tests(${name} PROPERTIES LABELS ${labels} SKIP_REGULAR_EXPRESSION
    "CAHSOR-SKIPPED:" ${ARGN})
endfunction()

cahsor_models_test(test_models "test_*.cpp" unit)
if(CAHSOR_MODELS_GOLDEN_DIR)
  cahsor_models_test(test_models_golden "golden_*.cpp" unit FIXTURES_REQUIRED cahsor_models_golden)
  # QueryPool's threads under ThreadSanitizer (tools/test's tsan stage builds cahsor_tsan_tests).
  cahsor_models_test(test_models_tsan "tsan_*.cpp" tsan FIXTURES_REQUIRED cahsor_models_golden)
  if(TARGET cahsor_tsan_tests)
    add_dependencies(cahsor_tsan_tests test_models_tsan)
  endif()
endif()
