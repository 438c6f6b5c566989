// palpate_mcap on its own: files written here are read back by our reader and by the
// independent one (@mcap/core + Foxglove's ros2msg/CDR decoders via tests/checkers), and
// damaged files give named errors at the right offsets.
#include "checker.hpp"

#include <palpate/bag/bag_metadata.hpp>
#include <palpate/bag/crc32.hpp>
#include <palpate/bag/mcap_reader.hpp>
#include <palpate/bag/mcap_writer.hpp>
#include <palpate/msgs.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace palpate::bag;
namespace fs = std::filesystem;

namespace {

const std::string kJointState = "sensor_msgs/msg/JointState";
const std::string kFloat64 = "std_msgs/msg/Float64";

std::vector<uint8_t> serialize(const palpate::dds::TypeSupport& ts, const void* sample) {
  std::vector<uint8_t> b(ts.serialized_size(sample));
  size_t n = 0;
  EXPECT_TRUE(ts.serialize(sample, b.data(), b.size(), &n));
  b.resize(n);
  return b;
}

double position_of(int i, int joint) { return 0.001 * i + 0.5 * joint; }

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("palpate_bag_unit_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

struct Written {
  std::string path;
  uint64_t joint_count = 0, float_count = 0;
};

/// 2000 joint states on two channels and 500 Float64 samples, log time 1 ms apart.
Written write_sample_file(const std::string& name, Compression compression, size_t chunk_size = 64 * 1024) {
  Written w{temp_path(name)};
  McapWriterOptions options;
  options.compression = compression;
  options.chunk_size_bytes = chunk_size;
  McapWriter writer(w.path, options);
  const uint16_t js = writer.add_schema(kJointState, "ros2msg", palpate::msgs::ros2msg_schema(kJointState));
  const uint16_t f = writer.add_schema(kFloat64, "ros2msg", palpate::msgs::ros2msg_schema(kFloat64));
  const std::string qos = offered_qos_profiles_yaml({OfferedQos{}});
  const uint16_t left = writer.add_channel(js, "/MTML/measured_js", "cdr", {{"offered_qos_profiles", qos}});
  const uint16_t right = writer.add_channel(js, "/MTMR/measured_js", "cdr", {{"offered_qos_profiles", qos}});
  const uint16_t gain = writer.add_channel(f, "/gain", "cdr", {{"offered_qos_profiles", qos}});
  const uint64_t t0 = 1'700'000'000'000'000'000ull;
  for (int i = 0; i < 1000; ++i) {
    sensor_msgs::msg::dds_::JointState_ s;
    s.header().stamp().sec(i);
    s.name({"outer_yaw", "outer_pitch", "insertion"});
    s.position({position_of(i, 0), position_of(i, 1), position_of(i, 2)});
    const auto bytes = serialize(palpate::dds::type_support<sensor_msgs::msg::dds_::JointState_>(), &s);
    writer.write_message(left, uint32_t(i), t0 + i * 1'000'000ull, t0 + i * 1'000'000ull - 5000, bytes.data(), bytes.size());
    writer.write_message(right, uint32_t(i), t0 + i * 1'000'000ull + 10, t0 + i * 1'000'000ull - 4000, bytes.data(), bytes.size());
    w.joint_count += 2;
    if (i % 2 == 0) {
      std_msgs::msg::dds_::Float64_ g;
      g.data(i * 0.25);
      const auto gb = serialize(palpate::dds::type_support<std_msgs::msg::dds_::Float64_>(), &g);
      writer.write_message(gain, uint32_t(i / 2), t0 + i * 1'000'000ull + 20, t0 + i * 1'000'000ull, gb.data(), gb.size());
      ++w.float_count;
    }
  }
  writer.close();
  return w;
}

std::vector<uint8_t> slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

void dump(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

/// File offset of the first record with opcode `op` in the data section.
uint64_t first_record(const std::vector<uint8_t>& b, Opcode op) {
  uint64_t pos = 8;
  while (pos + 9 <= b.size()) {
    uint64_t n = 0;
    for (int i = 0; i < 8; ++i) n |= uint64_t(b[pos + 1 + i]) << (8 * i);
    if (b[pos] == uint8_t(op)) return pos;
    pos += 9 + n;
  }
  return 0;
}

}  // namespace

TEST(Crc32, StandardCheckValue) {
  EXPECT_EQ(crc32("123456789", 9), 0xCBF43926u);  // the CRC-32/ISO-HDLC check value
  uint32_t s = crc32_init();
  s = crc32_update(s, "12345", 5);
  s = crc32_update(s, "6789", 4);
  EXPECT_EQ(crc32_final(s), 0xCBF43926u);
}

class RoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, OurReaderAndTheIndependentReaderAgree) {
  const Written w = write_sample_file(std::string("roundtrip_") + (mcap_name(GetParam())[0] ? mcap_name(GetParam()) : "none") + ".mcap", GetParam());
  McapReader reader(w.path);
  std::map<std::string, uint64_t> counts;
  double last_left_position2 = -1;
  const ReadStatus st = reader.read(
      [&](const MessageView& m) {
        const std::string& topic = reader.channels().at(m.channel_id).topic;
        ++counts[topic];
        if (topic == "/MTML/measured_js") {
          sensor_msgs::msg::dds_::JointState_ s;
          ASSERT_TRUE(palpate::dds::type_support<sensor_msgs::msg::dds_::JointState_>().deserialize(m.data, m.length, &s));
          last_left_position2 = s.position().at(2);
        }
      },
      false);
  EXPECT_TRUE(st.complete);
  EXPECT_EQ(counts["/MTML/measured_js"], 1000u);
  EXPECT_EQ(counts["/MTMR/measured_js"], 1000u);
  EXPECT_EQ(counts["/gain"], 500u);
  EXPECT_DOUBLE_EQ(last_left_position2, position_of(999, 2));

  const McapSummary summary = McapReader(w.path).summarize();
  EXPECT_TRUE(summary.from_summary);
  EXPECT_EQ(summary.message_count, 2500u);
  EXPECT_GT(summary.chunk_count, 2u);
  EXPECT_EQ(summary.compression, mcap_name(GetParam()));
  EXPECT_EQ(summary.end_time_ns - summary.start_time_ns, 999'000'010ull);  // last message: /MTMR at 999 ms + 10 ns

  const auto check = test::run_mcap_check(w.path);
  ASSERT_EQ(check.exit_code, 0) << check.stderr_text;
  const auto& topics = check.summary["topics"];
  EXPECT_EQ(check.summary["message_count"], 2500);
  EXPECT_EQ(check.summary["compression"], mcap_name(GetParam()));
  EXPECT_EQ(topics["/MTML/measured_js"]["count"], 1000);
  EXPECT_EQ(topics["/MTML/measured_js"]["schema"], kJointState);
  EXPECT_EQ(topics["/gain"]["count"], 500);
  EXPECT_EQ(topics["/gain"]["schema"], kFloat64);
  const auto& first = topics["/MTMR/measured_js"]["first"];
  EXPECT_EQ(first["name"][1], "outer_pitch");
  EXPECT_DOUBLE_EQ(first["position"][1].get<double>(), position_of(0, 1));
  EXPECT_DOUBLE_EQ(topics["/MTMR/measured_js"]["last"]["position"][2].get<double>(), position_of(999, 2));
  EXPECT_EQ(topics["/MTMR/measured_js"]["last"]["header"]["stamp"]["sec"], 999);
  EXPECT_DOUBLE_EQ(topics["/gain"]["last"]["data"].get<double>(), 998 * 0.25);
  // publish time is the writer's stamp, log time the receive time.
  EXPECT_EQ(topics["/MTML/measured_js"]["first_log_time_ns"].get<uint64_t>() -
                topics["/MTML/measured_js"]["first_publish_time_ns"].get<uint64_t>(),
            5000u);
  // The QoS string parses back into what was written.
  const auto qos = parse_offered_qos_profiles(topics["/gain"]["metadata"]["offered_qos_profiles"]);
  ASSERT_EQ(qos.size(), 1u);
  EXPECT_EQ(qos[0].reliability, OfferedQos::reliable);
  EXPECT_EQ(qos[0].deadline_ns, -1);
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTrip, ::testing::Values(Compression::none, Compression::zstd, Compression::lz4));

TEST(BadFiles, TruncatedFileYieldsWhatIsIntactAndWhereItStopped) {
  const Written w = write_sample_file("truncated.mcap", Compression::zstd, 16 * 1024);
  std::vector<uint8_t> b = slurp(w.path);
  const size_t cut = b.size() / 2;
  b.resize(cut);
  dump(w.path, b);
  McapReader reader(w.path);
  try {
    reader.read(nullptr, false);
    FAIL() << "a truncated file read without error";
  } catch (const McapError& e) {
    EXPECT_EQ(e.kind(), McapError::Kind::truncated);
    EXPECT_LT(e.offset(), cut);
    EXPECT_NE(std::string(e.what()).find("at byte " + std::to_string(e.offset())), std::string::npos);
  }
  uint64_t seen = 0;
  const ReadStatus st = McapReader(w.path).read([&](const MessageView&) { ++seen; }, true);
  EXPECT_FALSE(st.complete);
  ASSERT_TRUE(st.error.has_value());
  EXPECT_EQ(st.error->kind(), McapError::Kind::truncated);
  EXPECT_EQ(st.messages, seen);
  EXPECT_GT(seen, 500u);   // the chunks before the cut
  EXPECT_LT(seen, 2500u);
  EXPECT_LT(st.stopped_at_offset, cut);
  // info falls back to a scan and reports the intact part.
  const McapSummary s = McapReader(w.path).summarize();
  EXPECT_FALSE(s.from_summary);
  EXPECT_EQ(s.message_count, seen);
  // The independent reader rejects it too.
  EXPECT_NE(test::run_mcap_check(w.path).exit_code, 0);
}

TEST(BadFiles, ChunkWithBadCrcIsNamedWithItsOffset) {
  const Written w = write_sample_file("bad_crc.mcap", Compression::none);
  std::vector<uint8_t> b = slurp(w.path);
  const uint64_t chunk = first_record(b, Opcode::chunk);
  ASSERT_GT(chunk, 0u);
  b[chunk + 200] ^= 0x40;  // inside the first message's payload: lengths stay valid
  dump(w.path, b);
  try {
    McapReader(w.path).read(nullptr, false);
    FAIL() << "a corrupt chunk read without error";
  } catch (const McapError& e) {
    EXPECT_EQ(e.kind(), McapError::Kind::bad_crc);
    EXPECT_EQ(e.offset(), chunk);
  }
  EXPECT_NE(test::run_mcap_check(w.path).exit_code, 0);
}

TEST(BadFiles, ChunkClaimingHugeSizeIsNamedNotAllocated) {
  const Written w = write_sample_file("huge_chunk.mcap", Compression::zstd);
  std::vector<uint8_t> b = slurp(w.path);
  const uint64_t chunk = first_record(b, Opcode::chunk);
  ASSERT_GT(chunk, 0u);
  // uncompressed_size: after opcode (1), record length (8), start and end times (8 + 8).
  const uint64_t huge = uint64_t{1} << 40;
  for (int i = 0; i < 8; ++i) b[chunk + 25 + i] = static_cast<uint8_t>(huge >> (8 * i));
  dump(w.path, b);
  try {
    McapReader(w.path).read(nullptr, false);
    FAIL() << "a chunk claiming 1 TiB read without error";
  } catch (const McapError& e) {
    EXPECT_EQ(e.kind(), McapError::Kind::malformed);
    EXPECT_EQ(e.offset(), chunk);
    EXPECT_NE(std::string(e.what()).find("limit"), std::string::npos) << e.what();
  }
  const ReadStatus st = McapReader(w.path).read([](const MessageView&) {}, true);
  EXPECT_FALSE(st.complete);
  ASSERT_TRUE(st.error.has_value());
  EXPECT_EQ(st.stopped_at_offset, chunk);
}

TEST(BadFiles, UnknownSchemaEncodingIsNamed) {
  const std::string path = temp_path("protobuf.mcap");
  {
    McapWriter writer(path, {});
    const uint16_t s = writer.add_schema("pkg.Thing", "protobuf", "opaque");
    const uint16_t c = writer.add_channel(s, "/thing", "protobuf", {});
    const uint8_t data[3] = {1, 2, 3};
    writer.write_message(c, 0, 1, 1, data, 3);
  }
  try {
    McapReader(path).read(nullptr, false);
    FAIL() << "a protobuf schema was accepted";
  } catch (const McapError& e) {
    EXPECT_EQ(e.kind(), McapError::Kind::unknown_schema_encoding);
    EXPECT_EQ(e.offset(), 8u + 9u + 4u + 4u + 4u + std::string("palpate bag").size());  // right after the Header
    EXPECT_NE(std::string(e.what()).find("protobuf"), std::string::npos);
  }
}

TEST(BadFiles, NotMcapIsNamed) {
  const std::string path = temp_path("not.mcap");
  std::ofstream(path) << "rosbag2_bagfile_information:\n  version: 5\n";
  try {
    McapReader reader(path);
    FAIL() << "a YAML file opened as MCAP";
  } catch (const McapError& e) {
    EXPECT_EQ(e.kind(), McapError::Kind::not_mcap);
    EXPECT_EQ(e.offset(), 0u);
  }
  EXPECT_NE(test::run_mcap_check(path).exit_code, 0);
}

TEST(Metadata, WritesWhatRosbag2ReadsAndReadsItBack) {
  BagMetadata m;
  m.starting_time_ns = 1'700'000'000'123'456'789ull;
  m.duration_ns = 2'500'000'000ull;
  m.message_count = 30;
  OfferedQos q;
  q.reliability = OfferedQos::best_effort;
  q.deadline_ns = 5'000'000;
  m.topics.push_back({"/MTMR/measured_js", kJointState, "cdr", offered_qos_profiles_yaml({q, OfferedQos{}}), 30});
  m.files.push_back({"run_0.mcap", m.starting_time_ns, m.duration_ns, 30});
  const std::string path = temp_path("metadata.yaml");
  write_bag_metadata(path, m);
  const BagMetadata r = read_bag_metadata(path);
  EXPECT_EQ(r.version, 5);
  EXPECT_EQ(r.storage_identifier, "mcap");
  EXPECT_EQ(r.starting_time_ns, m.starting_time_ns);
  ASSERT_EQ(r.topics.size(), 1u);
  EXPECT_EQ(r.topics[0].offered_qos_profiles, m.topics[0].offered_qos_profiles);
  const auto qos = parse_offered_qos_profiles(r.topics[0].offered_qos_profiles);
  ASSERT_EQ(qos.size(), 2u);
  EXPECT_EQ(qos[0].reliability, OfferedQos::best_effort);
  EXPECT_EQ(qos[0].deadline_ns, 5'000'000);
  EXPECT_EQ(qos[1].deadline_ns, -1);
  ASSERT_EQ(r.files.size(), 1u);
  EXPECT_EQ(r.files[0].path, "run_0.mcap");
}

TEST(Metadata, ParsesRosbag2Version9NamedPolicies) {
  const auto q = parse_offered_qos_profiles(
      "- history: keep_last\n  depth: 7\n  reliability: best_effort\n  durability: transient_local\n"
      "  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 0\n    nsec: 0\n"
      "  liveliness: automatic\n  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
      "  avoid_ros_namespace_conventions: false");
  ASSERT_EQ(q.size(), 1u);
  EXPECT_EQ(q[0].history, OfferedQos::keep_last);
  EXPECT_EQ(q[0].depth, 7);
  EXPECT_EQ(q[0].reliability, OfferedQos::best_effort);
  EXPECT_EQ(q[0].durability, OfferedQos::transient_local);
  EXPECT_EQ(q[0].lifespan_ns, 0);
  EXPECT_EQ(q[0].liveliness_lease_ns, -1);  // Foxy-era Fast DDS infinity
}
