#pragma once
// Which SIMD backend runs the kernels. Chosen once at run time from CPUID (x86) or the build target
// (aarch64 always has NEON); CAHSOR_ISA=scalar|avx2|avx512|neon forces one for tests and
// benchmarks.
#include <optional>
#include <string_view>
#include <vector>

namespace cahsor::models {

enum class Isa { kScalar, kAvx2, kAvx512, kNeon };

const char* isa_name(Isa isa);
std::optional<Isa> parse_isa(std::string_view name);

// Compiled into this binary and supported by this CPU.
bool isa_supported(Isa isa);
// Every supported backend, scalar first.
std::vector<Isa> supported_isas();
// CAHSOR_ISA when set (throws std::runtime_error naming the value when unknown or unsupported),
// otherwise the widest supported backend.
Isa default_isa();

}  // namespace cahsor::models
