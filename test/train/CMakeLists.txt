# The training pipeline end to end, tiny (tools/train-all --quick): a short simulator recording
# per world set -> cahsor-dataset -> every variant of the study for a step or two -> the TRON
# weight file -> golden vectors for it from PyTorch -> test_models_golden on that pair (the C++
# loader accepts the file and every network, the factorised query path and the novelty scores
# agree with PyTorch). No result thresholds: the results belong on tools/train/RESULTS.md.
# The Python unit tests of tools/train/cahsor_train run in models_python_unittest.
if(NOT TARGET hunter-sim OR NOT TARGET cahsor-dataset OR NOT TARGET test_models_golden)
  return()
endif()
add_test(NAME train_all_quick
  COMMAND ${CMAKE_SOURCE_DIR}/tools/train-all --quick --no-build --jobs 2
    --build ${CMAKE_BINARY_DIR} --work ${CMAKE_BINARY_DIR}/train_quick
    --sim-tool $<TARGET_FILE:hunter-sim> --dataset-tool $<TARGET_FILE:cahsor-dataset>
    --golden-test $<TARGET_FILE:test_models_golden>)
set_tests_properties(train_all_quick PROPERTIES FIXTURES_REQUIRED cahsor_models_golden
  LABELS integration TIMEOUT 900 COST 300)
