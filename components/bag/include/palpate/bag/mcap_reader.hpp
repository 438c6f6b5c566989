// Reads MCAP files written by McapWriter (or any writer of the spec): a streaming pass over
// the data section that checks what it can (leading magic, record lengths against the file,
// each chunk's CRC and size, the Data End CRC, the Footer and trailing magic), and a summary
// read for `bag info` from the Footer's summary section (its CRC checked), falling back to a
// scan when the file has none.
//
// Failure modes: every problem is an McapError naming what (Kind) and the byte offset where
// the offending record starts. In strict mode read() throws it; in tolerant mode read() keeps
// every message before it and returns it in ReadStatus, so a truncated recording plays up to
// where it stops.
#pragma once

#include <palpate/bag/mcap_records.hpp>

#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace palpate::bag {

struct SchemaInfo {
  uint16_t id = 0;
  std::string name, encoding, data;
};

struct ChannelInfo {
  uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

/// A message as read; `data` points into the reader's buffer and is valid during the callback.
struct MessageView {
  uint16_t channel_id;
  uint32_t sequence;
  uint64_t log_time_ns, publish_time_ns;
  const uint8_t* data;
  size_t length;
};

struct ReadStatus {
  bool complete = true;                ///< reached the Footer with every check passing
  std::optional<McapError> error;      ///< tolerant mode: why it stopped
  uint64_t messages = 0;               ///< delivered to the callback
  uint64_t stopped_at_offset = 0;      ///< start of the first record not read (error offset)
};

struct McapSummary {
  std::map<uint16_t, SchemaInfo> schemas;
  std::map<uint16_t, ChannelInfo> channels;
  std::map<uint16_t, uint64_t> channel_message_counts;
  uint64_t message_count = 0, start_time_ns = 0, end_time_ns = 0, chunk_count = 0, file_size = 0;
  std::string compression;     ///< of the first chunk, "" if none
  bool from_summary = false;   ///< false: the summary was missing or bad, counts come from a scan
  std::optional<McapError> scan_error;  ///< the scan's error, if it had to scan and one occurred
};

struct McapReadOptions {
  /// Schemas must be ros2msg (what play and the node checker decode); others raise
  /// McapError{unknown_schema_encoding}.
  bool require_ros2msg = true;
  /// Largest uncompressed chunk accepted (palpate writes 1 MiB chunks; rosbag2 768 KiB); a
  /// larger one is McapError{malformed} rather than an allocation of whatever the file says.
  uint64_t max_chunk_bytes = uint64_t{256} << 20;
};

class McapReader {
 public:
  /// Opens the file and checks the leading magic; throws McapError{io | not_mcap | truncated}.
  explicit McapReader(const std::string& path, McapReadOptions options = {});

  using MessageCallback = std::function<void(const MessageView&)>;
  /// Streams the data section in file order, calling `on_message` for each message.
  /// strict: throw the first McapError; tolerant: return it in the status.
  ReadStatus read(const MessageCallback& on_message, bool tolerant);
  /// Topics, types, counts and times: from the summary section if it is intact, else a scan.
  McapSummary summarize();

  const std::map<uint16_t, SchemaInfo>& schemas() const { return schemas_; }
  const std::map<uint16_t, ChannelInfo>& channels() const { return channels_; }
  uint64_t file_size() const { return file_size_; }
  const std::string& path() const { return path_; }

 private:
  void read_strict(const MessageCallback& on_message, ReadStatus& status);
  void handle(uint8_t op, const uint8_t* content, uint64_t length, uint64_t offset, bool in_chunk,
              const MessageCallback& on_message, ReadStatus& status);
  void read_chunk(const uint8_t* content, uint64_t length, uint64_t offset, const MessageCallback& on_message,
                  ReadStatus& status);
  void check_footer(uint64_t pos);
  bool read_summary(McapSummary& out);
  void read_at(uint64_t offset, void* into, size_t n);

  std::string path_;
  McapReadOptions options_;
  std::ifstream file_;
  uint64_t file_size_ = 0;
  std::map<uint16_t, SchemaInfo> schemas_;
  std::map<uint16_t, ChannelInfo> channels_;
  std::vector<uint8_t> record_, chunk_;
};

}  // namespace palpate::bag
