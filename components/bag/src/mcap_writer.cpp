#include <palpate/bag/mcap_writer.hpp>

#include <palpate/bag/crc32.hpp>
#include <palpate/bag/mcap_records.hpp>

#include <cerrno>
#include <cstring>

namespace palpate::bag {

McapWriter::McapWriter(const std::string& path, const McapWriterOptions& options)
    : path_(path), options_(options), data_crc_(crc32_init()) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw McapError(McapError::Kind::io, 0, "cannot create " + path + ": " + std::strerror(errno));
  std::vector<uint8_t> out(std::begin(kMagic), std::end(kMagic));
  Encoder e(out);
  const size_t c = e.begin_record(Opcode::header);
  e.string(options_.profile);
  e.string(options_.library);
  e.end_record(c);
  write_out(out);
}

McapWriter::~McapWriter() {
  if (!file_) return;
  try {
    close();
  } catch (const McapError&) {
    // Destructors must not throw; close() reports the error to callers that ask.
  }
}

void McapWriter::write_out(const std::vector<uint8_t>& bytes) {
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    throw McapError(McapError::Kind::io, file_offset_, "cannot write " + path_ + ": " + std::strerror(errno));
  if (in_data_section_) data_crc_ = crc32_update(data_crc_, bytes.data(), bytes.size());
  file_offset_ += bytes.size();
}

uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  const auto id = static_cast<uint16_t>(schema_records_.size() + 1);
  std::vector<uint8_t> rec;
  Encoder e(rec);
  const size_t c = e.begin_record(Opcode::schema);
  e.u16(id);
  e.string(name);
  e.string(encoding);
  e.string(data);  // Bytes with a u32 length: the same layout as String
  e.end_record(c);
  write_out(rec);
  schema_records_.push_back(std::move(rec));
  return id;
}

uint16_t McapWriter::add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  const auto id = static_cast<uint16_t>(channel_records_.size() + 1);
  std::vector<uint8_t> rec;
  Encoder e(rec);
  const size_t c = e.begin_record(Opcode::channel);
  e.u16(id);
  e.u16(schema_id);
  e.string(topic);
  e.string(message_encoding);
  e.string_map(metadata);
  e.end_record(c);
  write_out(rec);
  channel_records_.push_back(std::move(rec));
  channel_counts_[id] = 0;
  return id;
}

void McapWriter::write_message(uint16_t channel_id, uint32_t sequence, uint64_t log_time_ns,
                               uint64_t publish_time_ns, const uint8_t* data, size_t length) {
  chunk_message_index_[channel_id].emplace_back(log_time_ns, chunk_.size());
  Encoder e(chunk_);
  const size_t c = e.begin_record(Opcode::message);
  e.u16(channel_id);
  e.u32(sequence);
  e.u64(log_time_ns);
  e.u64(publish_time_ns);
  e.bytes(data, length);
  e.end_record(c);
  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  start_time_ns_ = std::min(start_time_ns_, log_time_ns);
  end_time_ns_ = std::max(end_time_ns_, log_time_ns);
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= options_.chunk_size_bytes) flush_chunk();
}

void McapWriter::flush_chunk() {
  if (chunk_.empty()) return;
  compress(options_.compression, chunk_, compressed_);
  ChunkIndex index{};
  index.start_ns = chunk_start_ns_;
  index.end_ns = chunk_end_ns_;
  index.chunk_offset = file_offset_;
  index.compressed_size = compressed_.size();
  index.uncompressed_size = chunk_.size();

  scratch_.clear();
  Encoder e(scratch_);
  size_t c = e.begin_record(Opcode::chunk);
  e.u64(chunk_start_ns_);
  e.u64(chunk_end_ns_);
  e.u64(chunk_.size());
  e.u32(crc32(chunk_.data(), chunk_.size()));
  e.string(mcap_name(options_.compression));
  e.u64(compressed_.size());
  e.bytes(compressed_.data(), compressed_.size());
  e.end_record(c);
  index.chunk_length = scratch_.size();

  // Message indexes follow the chunk, one per channel in it, in channel order.
  for (const auto& [channel, entries] : chunk_message_index_) {
    index.message_index_offsets[channel] = index.chunk_offset + scratch_.size();
    c = e.begin_record(Opcode::message_index);
    e.u16(channel);
    e.u32(static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      e.u64(t);
      e.u64(off);
    }
    e.end_record(c);
  }
  index.message_index_length = scratch_.size() - index.chunk_length;
  write_out(scratch_);
  chunk_indexes_.push_back(std::move(index));
  chunk_.clear();
  chunk_message_index_.clear();
  chunk_start_ns_ = UINT64_MAX;
  chunk_end_ns_ = 0;
}

void McapWriter::close() {
  if (!file_) return;
  flush_chunk();
  std::vector<uint8_t> out;
  Encoder e(out);
  size_t c = e.begin_record(Opcode::data_end);
  e.u32(crc32_final(data_crc_));
  e.end_record(c);
  write_out(out);
  in_data_section_ = false;

  // Summary: groups by opcode, each remembered for its Summary Offset record.
  const uint64_t summary_start = file_offset_;
  out.clear();
  struct Group { Opcode op; uint64_t start, length; };
  std::vector<Group> groups;
  auto group = [&](Opcode op, auto&& write_records) {
    const uint64_t start = summary_start + out.size();
    write_records();
    if (summary_start + out.size() > start) groups.push_back({op, start, summary_start + out.size() - start});
  };
  group(Opcode::schema, [&] { for (const auto& r : schema_records_) e.bytes(r.data(), r.size()); });
  group(Opcode::channel, [&] { for (const auto& r : channel_records_) e.bytes(r.data(), r.size()); });
  group(Opcode::statistics, [&] {
    const size_t s = e.begin_record(Opcode::statistics);
    e.u64(message_count_);
    e.u16(static_cast<uint16_t>(schema_records_.size()));
    e.u32(static_cast<uint32_t>(channel_records_.size()));
    e.u32(0);  // attachments
    e.u32(0);  // metadata
    e.u32(static_cast<uint32_t>(chunk_indexes_.size()));
    e.u64(first_log_time_ns());
    e.u64(end_time_ns_);
    e.u32(static_cast<uint32_t>(channel_counts_.size() * 10));
    for (const auto& [id, n] : channel_counts_) {
      e.u16(id);
      e.u64(n);
    }
    e.end_record(s);
  });
  group(Opcode::chunk_index, [&] {
    for (const auto& ci : chunk_indexes_) {
      const size_t s = e.begin_record(Opcode::chunk_index);
      e.u64(ci.start_ns);
      e.u64(ci.end_ns);
      e.u64(ci.chunk_offset);
      e.u64(ci.chunk_length);
      e.u32(static_cast<uint32_t>(ci.message_index_offsets.size() * 10));
      for (const auto& [id, off] : ci.message_index_offsets) {
        e.u16(id);
        e.u64(off);
      }
      e.u64(ci.message_index_length);
      e.string(mcap_name(options_.compression));
      e.u64(ci.compressed_size);
      e.u64(ci.uncompressed_size);
      e.end_record(s);
    }
  });
  const uint64_t summary_offset_start = summary_start + out.size();
  for (const Group& g : groups) {
    const size_t s = e.begin_record(Opcode::summary_offset);
    e.u8(static_cast<uint8_t>(g.op));
    e.u64(g.start);
    e.u64(g.length);
    e.end_record(s);
  }
  // Footer: the summary CRC covers the summary, the offsets and the Footer up to its CRC field.
  e.u8(static_cast<uint8_t>(Opcode::footer));
  e.u64(kFooterContentSize);
  e.u64(summary_start);
  e.u64(summary_offset_start);
  e.u32(crc32(out.data(), out.size()));
  e.bytes(kMagic, sizeof kMagic);
  write_out(out);
  const bool ok = std::fflush(file_) == 0;
  std::fclose(file_);
  file_ = nullptr;
  if (!ok) throw McapError(McapError::Kind::io, file_offset_, "cannot flush " + path_ + ": " + std::strerror(errno));
}

}  // namespace palpate::bag
