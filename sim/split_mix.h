#pragma once
// SplitMix64 (Steele, Lea and Flood 2014): the mixing function every socnav seed derivation uses,
// so that streams derived from one run seed (worlds, actors, evaluation episodes) stay distinct.

#include <cstdint>

namespace socnav::sim {

// One SplitMix64 step of `x`: a well-mixed 64-bit value, distinct for distinct inputs.
inline uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace socnav::sim
