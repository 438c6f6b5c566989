// CRC-32 as MCAP uses it: the zlib/PNG polynomial (reflected 0xEDB88320), initial value
// and final xor 0xFFFFFFFF. Incremental, so a writer can cover a whole data section as it
// streams it: crc = crc32_final(crc32_update(crc32_init(), a) ... ).
#pragma once

#include <cstddef>
#include <cstdint>

namespace palpate::bag {

constexpr uint32_t crc32_init() { return 0xFFFFFFFFu; }
uint32_t crc32_update(uint32_t state, const void* data, size_t length);
constexpr uint32_t crc32_final(uint32_t state) { return state ^ 0xFFFFFFFFu; }
inline uint32_t crc32(const void* data, size_t length) {
  return crc32_final(crc32_update(crc32_init(), data, length));
}

}  // namespace palpate::bag
