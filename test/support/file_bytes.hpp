#pragma once
// A whole file in one read: tests copy and damage the 20 MB weight files, and a byte-at-a-time
// istreambuf_iterator copy of one took seconds in the unoptimised sanitizer build.
#include <catch2/catch.hpp>

#include <fstream>
#include <string>
#include <vector>

namespace cahsor::test {

template <typename Byte = char>
std::vector<Byte> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  REQUIRE(f.good());
  std::vector<Byte> b(static_cast<std::size_t>(f.tellg()));
  f.seekg(0);
  f.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(b.size()));
  REQUIRE(f.good());
  return b;
}

}  // namespace cahsor::test
