#pragma once
// NumPy .npy files, format version 1.0 (numpy.lib.format): the magic "\x93NUMPY", version 1.0, a
// little-endian u16 header length, an ASCII dict {'descr', 'fortran_order', 'shape'} padded with
// spaces and a newline so the data starts at a multiple of 64 bytes, then the data, C order,
// little-endian. numpy.load(path, mmap_mode='r') reads them without copying.

#include <cstdint>
#include <string>
#include <vector>

namespace cahsor::dataset {

// The header for an array of `descr` ('<f4', '|u1', '<u4', '<f8', '<i8', '<u2') and `shape`.
std::string npy_header(const std::string& descr, const std::vector<std::uint64_t>& shape);

struct NpyArray {
  std::string descr;
  std::vector<std::uint64_t> shape;
  std::vector<std::uint8_t> data;  // raw little-endian bytes
};
// Reads a file this writer (or numpy) wrote in version 1.0/2.0, C order. Throws
// std::runtime_error naming the file and what is wrong.
NpyArray read_npy(const std::string& path);

}  // namespace cahsor::dataset
