#include "cahsor/models/isa.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "cahsor/models/kernels.hpp"
#include "kernels_internal.hpp"

namespace cahsor::models {

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return "scalar";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
    case Isa::kNeon:
      return "neon";
  }
  return "?";
}

std::optional<Isa> parse_isa(std::string_view name) {
  for (Isa i : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512, Isa::kNeon}) {
    if (name == isa_name(i)) return i;
  }
  return std::nullopt;
}

bool isa_supported(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return true;
#if defined(__x86_64__)
    case Isa::kAvx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case Isa::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("fma");
#else
    case Isa::kAvx2:
    case Isa::kAvx512:
      return false;
#endif
    case Isa::kNeon:
#if defined(__aarch64__)
      return true;  // Advanced SIMD is mandatory in ARMv8-A.
#else
      return false;
#endif
  }
  return false;
}

std::vector<Isa> supported_isas() {
  std::vector<Isa> out;
  for (Isa i : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512, Isa::kNeon}) {
    if (isa_supported(i)) out.push_back(i);
  }
  return out;
}

Isa default_isa() {
  if (const char* env = std::getenv("CAHSOR_ISA"); env != nullptr && *env != '\0') {
    const auto isa = parse_isa(env);
    if (!isa) {
      throw std::runtime_error(std::string("CAHSOR_ISA=") + env +
                               ": unknown backend (scalar, avx2, avx512, neon)");
    }
    if (!isa_supported(*isa)) {
      throw std::runtime_error(std::string("CAHSOR_ISA=") + env +
                               ": backend not supported by this CPU or build");
    }
    return *isa;
  }
  if (isa_supported(Isa::kAvx512)) return Isa::kAvx512;
  if (isa_supported(Isa::kAvx2)) return Isa::kAvx2;
  if (isa_supported(Isa::kNeon)) return Isa::kNeon;
  return Isa::kScalar;
}

const Kernels& kernels_for(Isa isa) {
  if (!isa_supported(isa)) {
    throw std::runtime_error(std::string("kernels: backend ") + isa_name(isa) +
                             " is not supported by this CPU or build");
  }
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2:
      return avx2::kTable;
    case Isa::kAvx512:
      return avx512::kTable;
#endif
#if defined(__aarch64__)
    case Isa::kNeon:
      return neon::kTable;
#endif
    default:
      return scalar::kTable;
  }
}

const Kernels& default_kernels() {
  static const Kernels& k = kernels_for(default_isa());
  return k;
}

}  // namespace cahsor::models
