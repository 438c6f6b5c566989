#include <palpate/bag/mcap_records.hpp>

namespace palpate::bag {

McapError::McapError(Kind kind, uint64_t offset, const std::string& what)
    : std::runtime_error(std::string(to_string(kind)) + " at byte " + std::to_string(offset) + ": " + what),
      kind_(kind),
      offset_(offset) {}

const char* to_string(McapError::Kind kind) {
  switch (kind) {
    case McapError::Kind::not_mcap: return "not an MCAP file";
    case McapError::Kind::truncated: return "truncated";
    case McapError::Kind::bad_crc: return "CRC mismatch";
    case McapError::Kind::unknown_schema_encoding: return "unknown schema encoding";
    case McapError::Kind::unknown_compression: return "unknown compression";
    case McapError::Kind::malformed: return "malformed record";
    case McapError::Kind::io: return "I/O error";
  }
  return "?";
}

void Encoder::string_map(const std::map<std::string, std::string>& m) {
  uint32_t n = 0;
  for (const auto& [k, v] : m) n += uint32_t(8 + k.size() + v.size());
  u32(n);
  for (const auto& [k, v] : m) {
    string(k);
    string(v);
  }
}

const uint8_t* Decoder::take(size_t n, const char* field) {
  if (n > size_ - pos_)
    throw McapError(McapError::Kind::malformed, base_ + pos_,
                    std::string("field ") + field + " needs " + std::to_string(n) + " bytes, record has " +
                        std::to_string(size_ - pos_) + " left");
  const uint8_t* q = p_ + pos_;
  pos_ += n;
  return q;
}

std::string Decoder::string(const char* field) {
  const uint32_t n = u32(field);
  const uint8_t* q = take(n, field);
  return std::string(reinterpret_cast<const char*>(q), n);
}

std::map<std::string, std::string> Decoder::string_map(const char* field) {
  const uint32_t n = u32(field);
  Decoder inner(take(n, field), n, offset() - n);
  std::map<std::string, std::string> m;
  while (inner.remaining() > 0) {
    std::string k = inner.string(field);
    m[k] = inner.string(field);
  }
  return m;
}

}  // namespace palpate::bag
