// MCAP's building blocks (https://mcap.dev/spec): opcodes, the typed error every reader
// failure raises, and little-endian encoders/decoders of its field types (uint, String =
// u32 length + UTF-8, Map/Array = u32 byte length + entries).
//
// Failure modes: Decoder throws McapError{malformed} naming the field and the file offset
// when a record is shorter than its fields say.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate::bag {

inline constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum class Opcode : uint8_t {
  header = 0x01,
  footer = 0x02,
  schema = 0x03,
  channel = 0x04,
  message = 0x05,
  chunk = 0x06,
  message_index = 0x07,
  chunk_index = 0x08,
  attachment = 0x09,
  attachment_index = 0x0A,
  statistics = 0x0B,
  metadata = 0x0C,
  metadata_index = 0x0D,
  summary_offset = 0x0E,
  data_end = 0x0F,
};

/// opcode (1) + content length (8).
inline constexpr size_t kRecordPrefixSize = 9;
/// Footer content: summary_start, summary_offset_start, summary_crc.
inline constexpr size_t kFooterContentSize = 8 + 8 + 4;

class McapError : public std::runtime_error {
 public:
  enum class Kind {
    not_mcap,                 ///< the leading magic is missing
    truncated,                ///< a record runs past the end of the file
    bad_crc,                  ///< a chunk, the data section or the summary fails its CRC
    unknown_schema_encoding,  ///< a schema is not ros2msg
    unknown_compression,      ///< a chunk's compression is not "", "zstd" or "lz4"
    malformed,                ///< a record's fields contradict its length or the spec
    io,                       ///< the file cannot be opened, read or written
  };
  McapError(Kind kind, uint64_t offset, const std::string& what);
  Kind kind() const { return kind_; }
  /// Byte offset in the file where the problem starts (the record's opcode, or the chunk's).
  uint64_t offset() const { return offset_; }

 private:
  Kind kind_;
  uint64_t offset_;
};

const char* to_string(McapError::Kind kind);

/// Appends MCAP fields to a byte vector.
class Encoder {
 public:
  explicit Encoder(std::vector<uint8_t>& out) : out_(out) {}
  void u8(uint8_t v) { out_.push_back(v); }
  void u16(uint16_t v) { put(v, 2); }
  void u32(uint32_t v) { put(v, 4); }
  void u64(uint64_t v) { put(v, 8); }
  void bytes(const void* data, size_t n) {
    const auto* p = static_cast<const uint8_t*>(data);
    out_.insert(out_.end(), p, p + n);
  }
  void string(const std::string& s) {
    u32(static_cast<uint32_t>(s.size()));
    bytes(s.data(), s.size());
  }
  void string_map(const std::map<std::string, std::string>& m);
  /// Starts a record; returns the position to pass to end_record (which writes its length).
  size_t begin_record(Opcode op) {
    u8(static_cast<uint8_t>(op));
    u64(0);
    return out_.size();
  }
  void end_record(size_t content_start) {
    const uint64_t n = out_.size() - content_start;
    for (int i = 0; i < 8; ++i) out_[content_start - 8 + i] = uint8_t(n >> (8 * i));
  }

 private:
  void put(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(uint8_t(v >> (8 * i)));
  }
  std::vector<uint8_t>& out_;
};

/// Reads MCAP fields from one record's content; `base_offset` is the content's file offset,
/// for error messages.
class Decoder {
 public:
  Decoder(const uint8_t* data, size_t size, uint64_t base_offset)
      : p_(data), size_(size), base_(base_offset) {}
  uint8_t u8(const char* field) { return uint8_t(get(1, field)); }
  uint16_t u16(const char* field) { return uint16_t(get(2, field)); }
  uint32_t u32(const char* field) { return uint32_t(get(4, field)); }
  uint64_t u64(const char* field) { return get(8, field); }
  std::string string(const char* field);
  std::map<std::string, std::string> string_map(const char* field);
  /// `n` raw bytes; returns a pointer into the record.
  const uint8_t* take(size_t n, const char* field);
  size_t remaining() const { return size_ - pos_; }
  uint64_t offset() const { return base_ + pos_; }

 private:
  uint64_t get(int n, const char* field) {
    const uint8_t* q = take(size_t(n), field);
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= uint64_t(q[i]) << (8 * i);
    return v;
  }
  const uint8_t* p_;
  size_t size_;
  size_t pos_ = 0;
  uint64_t base_;
};

}  // namespace palpate::bag
