// Writes one MCAP file the way rosbag2's MCAP storage plugin lays it out:
//
//   magic, Header(profile "ros2"), Schema and Channel records (outside chunks, each before
//   the first chunk that uses it), Chunk + its Message Index records ..., Data End (CRC of
//   every byte from the leading magic to Data End), summary (Schema, Channel, Statistics,
//   Chunk Index groups), Summary Offset records, Footer (CRC from summary start through the
//   Footer's summary_offset_start field), magic.
//
// Messages are buffered into a chunk until it holds `chunk_size_bytes` of records, then the
// chunk is compressed and written. Not thread-safe: one writer thread owns it.
//
// Failure modes: the constructor, write_message (when a chunk is flushed) and close throw
// McapError{io} naming the path when the file cannot be written.
#pragma once

#include <palpate/bag/compression.hpp>

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace palpate::bag {

struct McapWriterOptions {
  Compression compression = Compression::zstd;
  /// Uncompressed chunk size that triggers a flush; also bounds what a crash loses.
  size_t chunk_size_bytes = 1 << 20;
  std::string profile = "ros2";
  std::string library = "palpate bag";
};

class McapWriter {
 public:
  McapWriter(const std::string& path, const McapWriterOptions& options);
  /// Closes the file if close() was not called; errors are swallowed there (call close()).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Returns the schema id (1, 2, ...).
  uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  /// Returns the channel id (1, 2, ...).
  uint16_t add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                       const std::map<std::string, std::string>& metadata);
  void write_message(uint16_t channel_id, uint32_t sequence, uint64_t log_time_ns, uint64_t publish_time_ns,
                     const uint8_t* data, size_t length);
  /// Flushes the last chunk and writes Data End, the summary and the Footer.
  void close();

  const std::string& path() const { return path_; }
  /// Bytes in the file so far plus the pending chunk's uncompressed records: what splitting
  /// by size compares against.
  uint64_t size_bytes() const { return file_offset_ + chunk_.size(); }
  uint64_t message_count() const { return message_count_; }
  uint64_t first_log_time_ns() const { return message_count_ ? start_time_ns_ : 0; }
  uint64_t last_log_time_ns() const { return end_time_ns_; }

 private:
  struct ChunkIndex {
    uint64_t start_ns, end_ns, chunk_offset, chunk_length;
    std::map<uint16_t, uint64_t> message_index_offsets;
    uint64_t message_index_length, compressed_size, uncompressed_size;
  };
  void write_out(const std::vector<uint8_t>& bytes);
  void flush_chunk();

  std::string path_;
  McapWriterOptions options_;
  std::FILE* file_ = nullptr;
  uint64_t file_offset_ = 0;
  uint32_t data_crc_;
  bool in_data_section_ = true;

  std::vector<std::vector<uint8_t>> schema_records_, channel_records_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::map<uint16_t, uint64_t> channel_counts_;
  uint64_t message_count_ = 0, start_time_ns_ = UINT64_MAX, end_time_ns_ = 0;

  std::vector<uint8_t> chunk_;  ///< uncompressed records of the open chunk
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_message_index_;
  uint64_t chunk_start_ns_ = UINT64_MAX, chunk_end_ns_ = 0;
  std::vector<uint8_t> scratch_, compressed_;
};

}  // namespace palpate::bag
