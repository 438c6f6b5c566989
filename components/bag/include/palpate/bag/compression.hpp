// Chunk compression as MCAP names it: "" (none), "zstd" (a zstd frame, Debian's libzstd),
// "lz4" (an LZ4 frame, Debian's liblz4; not the raw block format).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace palpate::bag {

enum class Compression { none, zstd, lz4 };

/// "" | "none" | "zstd" | "lz4"; throws std::invalid_argument on anything else.
Compression parse_compression(const std::string& name);
/// The name MCAP records carry: "", "zstd", "lz4".
const char* mcap_name(Compression c);

/// Compresses `in` into `out` (replacing its contents). Throws std::runtime_error if the
/// library fails.
void compress(Compression c, const std::vector<uint8_t>& in, std::vector<uint8_t>& out);
/// Decompresses exactly `uncompressed_size` bytes; false if the data do not decode to that size.
bool decompress(Compression c, const uint8_t* in, size_t in_size, size_t uncompressed_size,
                std::vector<uint8_t>& out);

}  // namespace palpate::bag
