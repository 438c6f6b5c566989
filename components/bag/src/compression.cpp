#include <palpate/bag/compression.hpp>

#include <lz4frame.h>
#include <zstd.h>

#include <stdexcept>

namespace palpate::bag {

Compression parse_compression(const std::string& name) {
  if (name.empty() || name == "none") return Compression::none;
  if (name == "zstd") return Compression::zstd;
  if (name == "lz4") return Compression::lz4;
  throw std::invalid_argument("compression '" + name + "': expected none, zstd or lz4");
}

const char* mcap_name(Compression c) {
  switch (c) {
    case Compression::none: return "";
    case Compression::zstd: return "zstd";
    case Compression::lz4: return "lz4";
  }
  return "";
}

void compress(Compression c, const std::vector<uint8_t>& in, std::vector<uint8_t>& out) {
  switch (c) {
    case Compression::none:
      out = in;
      return;
    case Compression::zstd: {
      out.resize(ZSTD_compressBound(in.size()));
      // Level 3 (zstd's default): ~5x on joint states at a small fraction of one core.
      const size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3);
      if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
      out.resize(n);
      return;
    }
    case Compression::lz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = in.size();
      out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
      const size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
      if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
      out.resize(n);
      return;
    }
  }
}

bool decompress(Compression c, const uint8_t* in, size_t in_size, size_t uncompressed_size,
                std::vector<uint8_t>& out) {
  out.resize(uncompressed_size);
  switch (c) {
    case Compression::none:
      if (in_size != uncompressed_size) return false;
      std::copy(in, in + in_size, out.begin());
      return true;
    case Compression::zstd: {
      const size_t n = ZSTD_decompress(out.data(), out.size(), in, in_size);
      return !ZSTD_isError(n) && n == uncompressed_size;
    }
    case Compression::lz4: {
      LZ4F_dctx* ctx = nullptr;
      if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) return false;
      size_t produced = 0, consumed = 0;
      bool ok = true;
      while (consumed < in_size && ok) {
        size_t dst = out.size() - produced, src = in_size - consumed;
        const size_t r = LZ4F_decompress(ctx, out.data() + produced, &dst, in + consumed, &src, nullptr);
        if (LZ4F_isError(r) || (dst == 0 && src == 0)) ok = false;
        produced += dst;
        consumed += src;
        if (r == 0) break;  // frame complete
      }
      LZ4F_freeDecompressionContext(ctx);
      return ok && produced == uncompressed_size;
    }
  }
  return false;
}

}  // namespace palpate::bag
