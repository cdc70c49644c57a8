#pragma once
// Declarations shared by the backend translation units (not installed).
#include <cstddef>
#include <cstring>

#include "cahsor/models/kernels.hpp"

namespace cahsor::models {

namespace internal {
// Re-zero the one-pixel border of a padded plane after a kernel wrote garbage there.
static inline void zero_border(float* plane, int h, int w) {
  const std::size_t wp = static_cast<std::size_t>(w) + 2;
  std::memset(plane, 0, wp * sizeof(float));
  std::memset(plane + static_cast<std::size_t>(h + 1) * wp, 0, wp * sizeof(float));
  for (int r = 1; r <= h; ++r) {
    plane[static_cast<std::size_t>(r) * wp] = 0.0f;
    plane[static_cast<std::size_t>(r) * wp + static_cast<std::size_t>(w) + 1] = 0.0f;
  }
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
