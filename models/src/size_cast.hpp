#pragma once
// An int count or index as a size_t: shapes are ints in the weight format, sizes are size_t in
// the containers.
#include <cstddef>

namespace cahsor::models {

inline std::size_t zu(int v) {
  return static_cast<std::size_t>(v);
}

}  // namespace cahsor::models
