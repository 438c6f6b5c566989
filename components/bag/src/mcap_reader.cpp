#include <palpate/bag/mcap_reader.hpp>

#include <palpate/bag/compression.hpp>
#include <palpate/bag/crc32.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace palpate::bag {
namespace {
using Kind = McapError::Kind;

std::string opcode_text(uint8_t op) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%02X", op);
  return b;
}

uint64_t le64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= uint64_t(p[i]) << (8 * i);
  return v;
}
}  // namespace

McapReader::McapReader(const std::string& path, McapReadOptions options)
    : path_(path), options_(options), file_(path, std::ios::binary) {
  if (!file_) throw McapError(Kind::io, 0, "cannot open " + path + ": " + std::strerror(errno));
  file_.seekg(0, std::ios::end);
  file_size_ = static_cast<uint64_t>(file_.tellg());
  uint8_t magic[sizeof kMagic] = {};
  const size_t n = std::min<uint64_t>(file_size_, sizeof magic);
  read_at(0, magic, n);
  if (std::memcmp(magic, kMagic, n) != 0)
    throw McapError(Kind::not_mcap, 0, path + " does not start with the MCAP magic \\x89MCAP0\\r\\n");
  if (n < sizeof magic) throw McapError(Kind::truncated, n, path + " ends inside the leading magic");
}

void McapReader::read_at(uint64_t offset, void* into, size_t n) {
  file_.clear();
  file_.seekg(static_cast<std::streamoff>(offset));
  file_.read(static_cast<char*>(into), static_cast<std::streamsize>(n));
  if (static_cast<size_t>(file_.gcount()) != n)
    throw McapError(Kind::io, offset, "cannot read " + std::to_string(n) + " bytes of " + path_);
}

ReadStatus McapReader::read(const MessageCallback& on_message, bool tolerant) {
  ReadStatus status;
  schemas_.clear();
  channels_.clear();
  try {
    read_strict(on_message, status);
  } catch (const McapError& e) {
    if (!tolerant) throw;
    status.complete = false;
    status.error = e;
    status.stopped_at_offset = e.offset();
  }
  return status;
}

void McapReader::read_strict(const MessageCallback& on_message, ReadStatus& status) {
  uint64_t pos = sizeof kMagic;
  uint32_t data_crc = crc32_update(crc32_init(), kMagic, sizeof kMagic);
  bool first = true;
  while (true) {
    uint8_t prefix[kRecordPrefixSize];
    if (file_size_ - pos < kRecordPrefixSize)
      throw McapError(Kind::truncated, pos, "file ends before the next record (Data End and Footer missing)");
    read_at(pos, prefix, sizeof prefix);
    const uint8_t op = prefix[0];
    const uint64_t length = le64(prefix + 1);
    if (length > file_size_ - pos - kRecordPrefixSize)
      throw McapError(Kind::truncated, pos,
                      "record opcode " + opcode_text(op) + " says " + std::to_string(length) +
                          " bytes, the file has " + std::to_string(file_size_ - pos - kRecordPrefixSize) + " left");
    if (first && op != uint8_t(Opcode::header)) throw McapError(Kind::malformed, pos, "first record is not a Header");
    first = false;
    record_.resize(length);
    if (length) read_at(pos + kRecordPrefixSize, record_.data(), length);
    if (op == uint8_t(Opcode::data_end)) {
      Decoder d(record_.data(), length, pos + kRecordPrefixSize);
      const uint32_t expected = d.u32("data_section_crc");
      const uint32_t actual = crc32_final(data_crc);
      if (expected != 0 && expected != actual)
        throw McapError(Kind::bad_crc, pos,
                        "data section CRC " + std::to_string(actual) + ", Data End says " + std::to_string(expected));
      check_footer(pos + kRecordPrefixSize + length);
      return;
    }
    if (op == uint8_t(Opcode::footer))  // a file without Data End (allowed by the spec)
      return check_footer(pos);
    handle(op, record_.data(), length, pos, false, on_message, status);
    data_crc = crc32_update(data_crc, prefix, sizeof prefix);
    data_crc = crc32_update(data_crc, record_.data(), length);
    pos += kRecordPrefixSize + length;
  }
}

void McapReader::check_footer(uint64_t pos) {
  // Skip summary records up to the Footer; then the trailing magic must end the file.
  while (true) {
    uint8_t prefix[kRecordPrefixSize];
    if (file_size_ - pos < kRecordPrefixSize) throw McapError(Kind::truncated, pos, "file ends before the Footer");
    read_at(pos, prefix, sizeof prefix);
    const uint64_t length = le64(prefix + 1);
    if (length > file_size_ - pos - kRecordPrefixSize)
      throw McapError(Kind::truncated, pos, "summary record runs past the end of the file");
    if (prefix[0] == uint8_t(Opcode::footer)) {
      const uint64_t end = pos + kRecordPrefixSize + length;
      uint8_t magic[sizeof kMagic];
      if (file_size_ - end < sizeof kMagic) throw McapError(Kind::truncated, end, "trailing magic missing");
      read_at(end, magic, sizeof magic);
      if (std::memcmp(magic, kMagic, sizeof magic) != 0)
        throw McapError(Kind::malformed, end, "trailing magic is wrong");
      return;
    }
    pos += kRecordPrefixSize + length;
  }
}

void McapReader::handle(uint8_t op, const uint8_t* content, uint64_t length, uint64_t offset, bool in_chunk,
                        const MessageCallback& on_message, ReadStatus& status) {
  Decoder d(content, length, offset + kRecordPrefixSize);
  switch (static_cast<Opcode>(op)) {
    case Opcode::schema: {
      SchemaInfo s;
      s.id = d.u16("schema.id");
      s.name = d.string("schema.name");
      s.encoding = d.string("schema.encoding");
      s.data = d.string("schema.data");
      if (s.id == 0) return;  // invalid by the spec; readers ignore it
      if (options_.require_ros2msg && s.encoding != "ros2msg")
        throw McapError(Kind::unknown_schema_encoding, offset,
                        "schema " + s.name + " has encoding '" + s.encoding + "', expected ros2msg");
      schemas_[s.id] = std::move(s);
      return;
    }
    case Opcode::channel: {
      ChannelInfo c;
      c.id = d.u16("channel.id");
      c.schema_id = d.u16("channel.schema_id");
      c.topic = d.string("channel.topic");
      c.message_encoding = d.string("channel.message_encoding");
      c.metadata = d.string_map("channel.metadata");
      if (c.schema_id != 0 && !schemas_.count(c.schema_id))
        throw McapError(Kind::malformed, offset, "channel " + c.topic + " names schema " +
                                                     std::to_string(c.schema_id) + " before any Schema record");
      channels_[c.id] = std::move(c);
      return;
    }
    case Opcode::message: {
      MessageView m{};
      m.channel_id = d.u16("message.channel_id");
      m.sequence = d.u32("message.sequence");
      m.log_time_ns = d.u64("message.log_time");
      m.publish_time_ns = d.u64("message.publish_time");
      m.length = d.remaining();
      m.data = d.take(m.length, "message.data");
      if (!channels_.count(m.channel_id))
        throw McapError(Kind::malformed, offset, "message on channel " + std::to_string(m.channel_id) +
                                                     " before its Channel record");
      ++status.messages;
      if (on_message) on_message(m);
      return;
    }
    case Opcode::chunk:
      if (in_chunk) throw McapError(Kind::malformed, offset, "chunk inside a chunk");
      return read_chunk(content, length, offset, on_message, status);
    case Opcode::header:
      if (in_chunk) throw McapError(Kind::malformed, offset, "header inside a chunk");
      return;
    default:
      return;  // indexes, attachments, metadata, statistics, application opcodes: not needed to play
  }
}

void McapReader::read_chunk(const uint8_t* content, uint64_t length, uint64_t offset,
                            const MessageCallback& on_message, ReadStatus& status) {
  Decoder d(content, length, offset + kRecordPrefixSize);
  d.u64("chunk.message_start_time");
  d.u64("chunk.message_end_time");
  const uint64_t uncompressed_size = d.u64("chunk.uncompressed_size");
  const uint32_t expected_crc = d.u32("chunk.uncompressed_crc");
  const std::string compression_name = d.string("chunk.compression");
  const uint64_t records_size = d.u64("chunk.records length");
  const uint8_t* records = d.take(records_size, "chunk.records");
  Compression compression;
  try {
    compression = parse_compression(compression_name);
  } catch (const std::invalid_argument&) {
    throw McapError(Kind::unknown_compression, offset, "chunk compression '" + compression_name + "'");
  }
  // Guard the allocation a file's own field asks for: a few bytes of a hostile (or broken)
  // file must not make the reader allocate gigabytes. Compression ratios alone do not bound
  // it (zstd's RLE blocks expand without limit), so the bound is absolute.
  if (compression == Compression::none && uncompressed_size != records_size)
    throw McapError(Kind::malformed, offset, "uncompressed chunk of " + std::to_string(records_size) +
                                                 " bytes says it holds " + std::to_string(uncompressed_size));
  if (uncompressed_size > options_.max_chunk_bytes)
    throw McapError(Kind::malformed, offset, "chunk uncompressed_size " + std::to_string(uncompressed_size) +
                                                 " is over the reader's limit of " +
                                                 std::to_string(options_.max_chunk_bytes) + " bytes");
  std::vector<uint8_t> chunk;
  chunk.swap(chunk_);  // the member keeps its capacity across chunks
  if (!decompress(compression, records, records_size, uncompressed_size, chunk))
    throw McapError(Kind::malformed, offset, "chunk does not decompress (" + compression_name + ") to " +
                                                 std::to_string(uncompressed_size) + " bytes");
  if (expected_crc != 0) {
    const uint32_t actual = crc32(chunk.data(), chunk.size());
    if (actual != expected_crc)
      throw McapError(Kind::bad_crc, offset, "chunk CRC " + std::to_string(actual) + ", chunk says " +
                                                 std::to_string(expected_crc));
  }
  uint64_t pos = 0;
  while (pos < chunk.size()) {
    if (chunk.size() - pos < kRecordPrefixSize)
      throw McapError(Kind::malformed, offset, "chunk ends inside a record prefix");
    const uint8_t op = chunk[pos];
    const uint64_t n = le64(&chunk[pos + 1]);
    if (n > chunk.size() - pos - kRecordPrefixSize)
      throw McapError(Kind::malformed, offset, "a record in the chunk runs past the chunk");
    handle(op, &chunk[pos + kRecordPrefixSize], n, offset, true, on_message, status);
    pos += kRecordPrefixSize + n;
  }
  chunk_.swap(chunk);
}

bool McapReader::read_summary(McapSummary& out) {
  constexpr uint64_t footer_size = kRecordPrefixSize + kFooterContentSize;
  if (file_size_ < 2 * sizeof kMagic + footer_size) return false;
  std::vector<uint8_t> tail(footer_size + sizeof kMagic);
  const uint64_t footer_pos = file_size_ - tail.size();
  read_at(footer_pos, tail.data(), tail.size());
  if (tail[0] != uint8_t(Opcode::footer) || std::memcmp(&tail[footer_size], kMagic, sizeof kMagic) != 0) return false;
  const uint64_t summary_start = le64(&tail[9]);
  const uint32_t summary_crc = uint32_t(le64(&tail[25]) & 0xFFFFFFFFu);
  if (summary_start == 0 || summary_start > footer_pos) return false;
  std::vector<uint8_t> summary(footer_pos - summary_start);
  read_at(summary_start, summary.data(), summary.size());
  if (summary_crc != 0) {
    uint32_t crc = crc32_update(crc32_init(), summary.data(), summary.size());
    crc = crc32_final(crc32_update(crc, tail.data(), 1 + 8 + 8 + 8));
    if (crc != summary_crc) throw McapError(Kind::bad_crc, summary_start, "summary CRC does not match the Footer");
  }
  uint64_t pos = 0;
  bool have_statistics = false;
  ReadStatus ignored;
  while (pos + kRecordPrefixSize <= summary.size()) {
    const uint8_t op = summary[pos];
    const uint64_t n = le64(&summary[pos + 1]);
    if (n > summary.size() - pos - kRecordPrefixSize)
      throw McapError(Kind::malformed, summary_start + pos, "summary record runs past the Footer");
    const uint8_t* content = &summary[pos + kRecordPrefixSize];
    Decoder d(content, n, summary_start + pos + kRecordPrefixSize);
    if (op == uint8_t(Opcode::schema) || op == uint8_t(Opcode::channel)) {
      handle(op, content, n, summary_start + pos, false, nullptr, ignored);
    } else if (op == uint8_t(Opcode::statistics)) {
      have_statistics = true;
      out.message_count = d.u64("statistics.message_count");
      d.u16("statistics.schema_count");
      d.u32("statistics.channel_count");
      d.u32("statistics.attachment_count");
      d.u32("statistics.metadata_count");
      out.chunk_count = d.u32("statistics.chunk_count");
      out.start_time_ns = d.u64("statistics.message_start_time");
      out.end_time_ns = d.u64("statistics.message_end_time");
      const uint32_t map_length = d.u32("statistics.channel_message_counts");
      Decoder counts(d.take(map_length, "statistics.channel_message_counts"), map_length, d.offset() - map_length);
      while (counts.remaining() > 0) {
        const uint16_t id = counts.u16("statistics.channel_message_counts");
        out.channel_message_counts[id] = counts.u64("statistics.channel_message_counts");
      }
    } else if (op == uint8_t(Opcode::chunk_index) && out.compression.empty()) {
      for (int i = 0; i < 4; ++i) d.u64("chunk_index");
      d.take(d.u32("chunk_index.message_index_offsets"), "chunk_index.message_index_offsets");
      d.u64("chunk_index.message_index_length");
      out.compression = d.string("chunk_index.compression");
    }
    pos += kRecordPrefixSize + n;
  }
  out.schemas = schemas_;
  out.channels = channels_;
  return have_statistics;
}

McapSummary McapReader::summarize() {
  McapSummary out;
  out.file_size = file_size_;
  schemas_.clear();
  channels_.clear();
  try {
    out.from_summary = read_summary(out);
  } catch (const McapError&) {
    out.from_summary = false;
  }
  if (out.from_summary) return out;
  McapSummary scanned;
  scanned.file_size = file_size_;
  scanned.start_time_ns = UINT64_MAX;
  const ReadStatus st = read(
      [&](const MessageView& m) {
        ++scanned.channel_message_counts[m.channel_id];
        ++scanned.message_count;
        scanned.start_time_ns = std::min(scanned.start_time_ns, m.log_time_ns);
        scanned.end_time_ns = std::max(scanned.end_time_ns, m.log_time_ns);
      },
      true);
  if (scanned.message_count == 0) scanned.start_time_ns = 0;
  scanned.scan_error = st.error;
  scanned.schemas = schemas_;
  scanned.channels = channels_;
  return scanned;
}

}  // namespace palpate::bag
