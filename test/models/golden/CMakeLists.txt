# PyTorch side of the models tests (owner: models engineer, Python). See models/FORMAT.md §5.
# - models_golden_generate: writes the full-size golden files (fixed random weights)
#   (and eight container-valid files the model loader must refuse, FORMAT.md §5) into the build
#   tree at test time, about 110 MB; fixture cahsor_models_golden. C++ golden tests declare
#   FIXTURES_REQUIRED cahsor_models_golden and read ${CAHSOR_MODELS_GOLDEN_DIR}/weights_seed7.cahw
#   and vectors_seed7.cahw (= CAHSOR_BINARY_DIR "/models_golden/...").
# - models_golden_generate_<name>: vectors for each shipped models/weights/<name>.cahw.
# - models_python_unittest: the Python package's own tests (PSD vs scipy, export round trip,
#   BN folding, FORMAT.md reading vs the modules, damaged files, committed kernel vectors current,
#   metadata fitting and validation).
# CAHSOR_PYTHON (Debian's interpreter, for torch/scipy) comes from test/CMakeLists.txt.
set(CAHSOR_MODELS_GOLDEN_DIR ${CMAKE_BINARY_DIR}/models_golden)
set(CAHSOR_MODELS_GOLDEN_DIR ${CAHSOR_MODELS_GOLDEN_DIR} PARENT_SCOPE)
set(CAHSOR_MODELS_GOLDEN_SEED 7 PARENT_SCOPE)
set(_py_env PYTHONPATH=${CMAKE_SOURCE_DIR}/tools/train PYTHONDONTWRITEBYTECODE=1)

add_test(NAME models_golden_generate
  COMMAND ${CMAKE_COMMAND} -E env ${_py_env}
    ${CAHSOR_PYTHON} -m cahsor_nets.golden --out-dir ${CAHSOR_MODELS_GOLDEN_DIR} --seed 7)
set_tests_properties(models_golden_generate PROPERTIES
  FIXTURES_SETUP cahsor_models_golden LABELS unit TIMEOUT 300 COST 40)

# Shipped weight files (models/weights/<name>.cahw, FORMAT.md §5): vectors for each at test time;
# test/models/CMakeLists.txt runs the golden C++ tests on the pair (models_golden_<name>).
file(GLOB _shipped CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/models/weights/*.cahw)
set(CAHSOR_SHIPPED_WEIGHTS ${_shipped} PARENT_SCOPE)
foreach(_w IN LISTS _shipped)
  get_filename_component(_name ${_w} NAME_WE)
  add_test(NAME models_golden_generate_${_name}
    COMMAND ${CMAKE_COMMAND} -E env ${_py_env}
      ${CAHSOR_PYTHON} -m cahsor_nets.golden --weights ${_w}
      --out ${CAHSOR_MODELS_GOLDEN_DIR}/vectors_${_name}.cahw)
  set_tests_properties(models_golden_generate_${_name} PROPERTIES
    FIXTURES_SETUP cahsor_models_golden_${_name} LABELS "unit;shipped" TIMEOUT 300)
endforeach()

cahsor_python_unittest(models_python_unittest ${CMAKE_SOURCE_DIR}/tools/train
  TOP ${CMAKE_SOURCE_DIR}/tools/train ENV PYTHONPATH=${CMAKE_SOURCE_DIR}/tools/train
  TIMEOUT 600 COST 50)
