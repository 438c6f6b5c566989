// MCAP chunk decompression: bag::decompress, which McapReader runs on every chunk with the
// chunk's own claimed uncompressed size.
//
// Input: byte 0 picks none/zstd/lz4, bytes 1-4 the claimed uncompressed size (little-endian,
// taken modulo 1 MiB + 1: McapReader bounds it by max_chunk_bytes before it calls), the rest is
// the compressed data.
// Allowed: false. Checked: on true, exactly the claimed size came out, and compressing it again
// and decompressing gives the same bytes.
#include "fuzz_support.hpp"

#include <palpate/bag/compression.hpp>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  palpate::fuzz::Bytes in(data, size);
  const auto c = static_cast<palpate::bag::Compression>(in.u8() % 3);
  const size_t claimed = in.u32() % ((1u << 20) + 1);
  std::vector<uint8_t> out;
  try {
    if (!palpate::bag::decompress(c, in.data(), in.size(), claimed, out)) return 0;
    if (out.size() != claimed) palpate::fuzz::finding("decompress returned true with the wrong size");
    std::vector<uint8_t> packed, again;
    palpate::bag::compress(c, out, packed);
    if (!palpate::bag::decompress(c, packed.data(), packed.size(), out.size(), again) || again != out)
      palpate::fuzz::finding("compress then decompress changed the data");
  } catch (...) {
    palpate::fuzz::unexpected_exception("bag::decompress");
  }
  return 0;
}
