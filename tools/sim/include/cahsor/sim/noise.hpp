#pragma once
// Deterministic procedural noise: identical on every platform for a seed (integer hashing, no
// std:: distributions), so a seed reproduces a world bit for bit.

#include <cstdint>

namespace cahsor::sim {

std::uint64_t hash64(std::uint64_t x);
// Uniform 0..1 from a hash.
double unit_hash(std::uint64_t x);
// Value noise in 0..1: hashed lattice corners, smoothstep interpolation. Its standard deviation
// over the plane is kValueNoiseSd.
double value_noise(double x, double y, std::uint64_t seed);
// Sum of `octaves` value noises, each at 2.03x the frequency and half the amplitude of the last,
// normalised to 0..1.
double fbm(double x, double y, std::uint64_t seed, int octaves);

// sd of value_noise: lattice values uniform (var 1/12), bilinear smoothstep weights average
// E[sum w^2] = (26/35)^2 over a lattice cell -> sqrt((26/35)^2 / 12) = 0.2144.
constexpr double kValueNoiseSd = 0.21444;

}  // namespace cahsor::sim
