// Seeds of the phantom's random streams. Every random choice of a case derives from the
// one user seed (--seed S) and a fixed stream name, so that the streams are independent
// (changing the tree does not change the noise) and the same arguments give the same
// files bit for bit on the same machine (DESIGN.md section 4).
#pragma once

#include <cstdint>
#include <string_view>

namespace brainshift {

// splitmix64 of the seed mixed with an FNV-1a hash of the stream name.
inline std::uint64_t derive_seed(std::uint64_t seed, std::string_view stream) {
  std::uint64_t h = 1469598103934665603ull;
  for (char c : stream) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * (h | 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace brainshift
