#include "cahsor/dataset/npy.hpp"

#include <fstream>
#include <iterator>
#include <stdexcept>

namespace cahsor::dataset {

std::string npy_header(const std::string& descr, const std::vector<std::uint64_t>& shape) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    dict += std::to_string(shape[i]);
    if (i + 1 < shape.size() || shape.size() == 1) dict += ",";
    if (i + 1 < shape.size()) dict += " ";
  }
  dict += "), }";
  // magic (6) + version (2) + length (2) + dict + padding + '\n' = multiple of 64.
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string h = "\x93NUMPY";
  h += '\x01';
  h += '\x00';
  const auto len = static_cast<std::uint16_t>(dict.size());
  h += static_cast<char>(len & 0xFF);
  h += static_cast<char>(len >> 8);
  return h + dict;
}

NpyArray read_npy(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(f)),
                              std::istreambuf_iterator<char>());
  auto bad = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
  if (b.size() < 10 || std::string(b.begin(), b.begin() + 6) != "\x93NUMPY")
    throw bad("not a .npy file (no \\x93NUMPY magic)");
  std::size_t hlen = 0, start = 0;
  if (b[6] == 1) {
    hlen = b[8] | (b[9] << 8);
    start = 10;
  } else if (b[6] == 2 || b[6] == 3) {
    if (b.size() < 12) throw bad("truncated header");
    hlen = b[8] | (b[9] << 8) | (static_cast<std::size_t>(b[10]) << 16) |
           (static_cast<std::size_t>(b[11]) << 24);
    start = 12;
  } else {
    throw bad("unsupported .npy version " + std::to_string(b[6]));
  }
  if (start + hlen > b.size()) throw bad("truncated header");
  const std::string h(b.begin() + static_cast<long>(start),
                      b.begin() + static_cast<long>(start + hlen));
  NpyArray a;
  const auto d = h.find("'descr': '");
  if (d == std::string::npos) throw bad("header without descr");
  a.descr = h.substr(d + 10, h.find('\'', d + 10) - (d + 10));
  if (h.find("'fortran_order': False") == std::string::npos) throw bad("not C order");
  const auto s = h.find("'shape': (");
  if (s == std::string::npos) throw bad("header without shape");
  std::size_t p = s + 10;
  while (p < h.size() && h[p] != ')') {
    while (p < h.size() && (h[p] == ' ' || h[p] == ','))
      ++p;
    if (p < h.size() && h[p] == ')') break;
    std::size_t used = 0;
    a.shape.push_back(std::stoull(h.substr(p), &used));
    p += used;
  }
  std::uint64_t count = 1;
  for (auto x : a.shape)
    count *= x;
  const std::uint64_t item = a.descr.size() >= 3 ? std::stoull(a.descr.substr(2)) : 0;
  if (item == 0) throw bad("unknown dtype '" + a.descr + "'");
  const std::size_t data = start + hlen;
  if (b.size() - data != count * item)
    throw bad("holds " + std::to_string(b.size() - data) + " data bytes, its shape needs " +
              std::to_string(count * item));
  a.data.assign(b.begin() + static_cast<long>(data), b.end());
  return a;
}

}  // namespace cahsor::dataset
