#pragma once
// Helpers shared by the sensor tests: hex strings, file reading, deterministic chunking.
#include <cstdint>
#include <fstream>
#include <iterator>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

namespace sensors_test {

inline std::vector<std::uint8_t> hex(const std::string& s) {
  std::vector<std::uint8_t> out;
  std::istringstream in(s);
  std::string tok;
  while (in >> tok)
    out.push_back(static_cast<std::uint8_t>(std::stoul(tok, nullptr, 16)));
  return out;
}

inline std::vector<std::uint8_t> bytes(const std::string& s) {
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

inline std::vector<std::uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in),
                                   std::istreambuf_iterator<char>());
}

// Calls feed(span) over data split into chunks: mode 0 whole, 1 one byte at a time, else
// random sizes 1..max from a seeded generator (reproducible).
template <typename Feed>
void chunked(std::span<const std::uint8_t> data, int mode, unsigned seed, Feed&& feed,
             std::size_t max = 64) {
  if (mode == 0) {
    feed(data);
    return;
  }
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> len(1, max);
  std::size_t i = 0;
  while (i < data.size()) {
    std::size_t n = mode == 1 ? 1 : std::min(len(rng), data.size() - i);
    feed(data.subspan(i, n));
    i += n;
  }
}

}  // namespace sensors_test
