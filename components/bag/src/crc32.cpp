#include <palpate/bag/crc32.hpp>

#include <array>

namespace palpate::bag {
namespace {

// Slicing-by-4: four tables so the writer thread checksums ~2 GB/s, not ~400 MB/s.
using Tables = std::array<std::array<uint32_t, 256>, 4>;

Tables make_tables() {
  Tables t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][i] = c;
  }
  for (uint32_t i = 0; i < 256; ++i)
    for (int s = 1; s < 4; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
  return t;
}

const Tables& tables() {
  static const Tables t = make_tables();
  return t;
}

}  // namespace

uint32_t crc32_update(uint32_t state, const void* data, size_t length) {
  const Tables& t = tables();
  const auto* p = static_cast<const uint8_t*>(data);
  while (length >= 4) {
    state ^= uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
    state = t[3][state & 0xFF] ^ t[2][(state >> 8) & 0xFF] ^ t[1][(state >> 16) & 0xFF] ^ t[0][state >> 24];
    p += 4;
    length -= 4;
  }
  while (length--) state = t[0][(state ^ *p++) & 0xFF] ^ (state >> 8);
  return state;
}

}  // namespace palpate::bag
