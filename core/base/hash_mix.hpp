#pragma once
// A 64-bit mixing function (the splitmix64 finalizer): spreads a key's bits over the whole word,
// for open-addressing hash tables and for hash-drawn random values.

#include <cstdint>

namespace terrascope {

constexpr std::uint64_t mix64(std::uint64_t k) {
  k ^= k >> 30;
  k *= 0xbf58476d1ce4e5b9ULL;
  k ^= k >> 27;
  k *= 0x94d049bb133111ebULL;
  k ^= k >> 31;
  return k;
}

}  // namespace terrascope
