#pragma once
// Which weight file and golden vectors the golden tests use: the fixed random pair that
// test/models/golden generates (seed 7), or a shipped weight file and its vectors when CTest sets
// CAHSOR_GOLDEN_WEIGHTS and CAHSOR_GOLDEN_VECTORS (models/FORMAT.md §5).
#include <cstdlib>
#include <string>

namespace cahsor::models::test {

inline std::string golden_env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}
inline std::string golden_weights_path() {
  return golden_env_or("CAHSOR_GOLDEN_WEIGHTS",
                       std::string(CAHSOR_MODELS_GOLDEN_DIR) + "/weights_seed7.cahw");
}
inline std::string golden_vectors_path() {
  return golden_env_or("CAHSOR_GOLDEN_VECTORS",
                       std::string(CAHSOR_MODELS_GOLDEN_DIR) + "/vectors_seed7.cahw");
}

}  // namespace cahsor::models::test
