// cahsor-dataset-check DATASET_DIR SIM_LOG [HORIZON_S [LABEL_WINDOW_S [CSV]]]: a dataset built from
// a simulator log (with its truth channel stripped) against that log's ground truth.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "truth_check.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: cahsor-dataset-check DATASET_DIR SIM_LOG [HORIZON_S [WINDOW_S [CSV]]]\n");
    return 1;
  }
  try {
    const double h = argc > 3 ? std::atof(argv[3]) : 0.4, w = argc > 4 ? std::atof(argv[4]) : 0.1;
    const auto r = cahsor::dataset::check_against_truth(argv[1], argv[2], h, w, 0.275,
                                                        argc > 5 ? argv[5] : "");
    std::fputs(r.describe().c_str(), stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cahsor-dataset-check: %s\n", e.what());
    return 1;
  }
  return 0;
}
