#pragma once
// Declarations shared by the backend translation units (not installed).
#include <cstddef>
#include <cstring>

#include "cahsor/models/kernels.hpp"

namespace cahsor::models {

namespace internal {
// Zero the padding rows (0 and h+1) of a plane: the rows a 3×3 tap reads above and below the map.
static inline void zero_pad_rows(float* plane, int h, int w) {
  const std::size_t n = static_cast<std::size_t>(w) * sizeof(float);
  std::memset(plane + map_at(w, 0, 0), 0, n);
  std::memset(plane + map_at(w, h + 1, 0), 0, n);
}
}  // namespace internal

namespace scalar {
extern const Kernels kTable;
}
#if defined(__x86_64__)
namespace avx2 {
extern const Kernels kTable;
}
namespace avx512 {
extern const Kernels kTable;
}
#endif
#if defined(__aarch64__)
namespace neon {
extern const Kernels kTable;
}
#endif

}  // namespace cahsor::models
