// bag.record: palpate_bag over real DDS on loopback, both vendors. Known samples published
// at 1 kHz are recorded by the other vendor; the recording must hold every sample (counts ==
// published), and the independent reader (tests/checkers/mcap_check.mjs) must decode the
// values that were published. Play must put them back on DDS at the recorded rate × --rate,
// on the remapped topic, and a truncated recording must play up to where it stops.
#include "checker.hpp"

#include <palpate/bag/bag_metadata.hpp>
#include <palpate/bag/mcap_reader.hpp>
#include <palpate/bag/mcap_writer.hpp>
#include <palpate/bag/player.hpp>
#include <palpate/bag/recorder.hpp>
#include <palpate/dds/generic.hpp>
#include <palpate/msgs.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

using namespace palpate;
using namespace palpate::bag;
namespace fs = std::filesystem;
using JointState = sensor_msgs::msg::dds_::JointState_;

namespace {

std::shared_ptr<dds::Participant> participant(dds::Backend backend, int domain, const char* name) {
  dds::ParticipantOptions o = dds::options_from_env();
  o.backend = backend;
  o.domain_id = domain;
  o.transport = dds::Transport::loopback;
  o.name = name;
  return dds::Participant::create(o);
}

template <class Pred>
bool wait_until(Pred pred, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

double position(int topic, int i, int joint) { return topic * 10.0 + i * 0.001 + joint * 0.1; }

JointState joint_state(int topic, int i) {
  JointState s;
  s.header().stamp().sec(i);
  s.header().frame_id("MTM" + std::to_string(topic));
  s.name({"outer_yaw", "outer_pitch", "outer_insertion"});
  s.position({position(topic, i, 0), position(topic, i, 1), position(topic, i, 2)});
  return s;
}

std::string fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("palpate_bag_dds_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  return dir.string();
}

dds::QosProfile loop_qos() {
  dds::QosProfile q = dds::ros2_default();
  q.name = "bag_test";
  q.depth = 1000;  // reliable and deep: nothing may be lost, so a count mismatch is the recorder's
  q.deadline_s = 0.05;
  return q;
}

struct RecordCase {
  dds::Backend publisher, recorder;
  Compression compression;
  uint64_t max_file_size_bytes;
  double max_file_duration_s;
  /// Record every topic (no list), with the last writer created after the recorder started.
  bool all_topics_late_writer;
  int domain;
};

class Record : public ::testing::TestWithParam<RecordCase> {};

}  // namespace

TEST_P(Record, EverySampleAt1kHzIsRecordedAndDecodesIndependently) {
  const RecordCase c = GetParam();
  constexpr int kTopics = 4, kSamples = 2000;
  auto pub_side = participant(c.publisher, c.domain, "bag_test_pub");
  auto rec_side = participant(c.recorder, c.domain, "bag_test_rec");
  std::vector<std::unique_ptr<dds::Publisher<JointState>>> pubs;
  std::vector<std::string> names;
  for (int k = 0; k < kTopics; ++k) names.push_back("/bag_test/MTM" + std::to_string(k) + "/measured_js");
  const int early = c.all_topics_late_writer ? kTopics - 1 : kTopics;
  for (int k = 0; k < early; ++k)
    pubs.push_back(std::make_unique<dds::Publisher<JointState>>(*pub_side, names[k], loop_qos()));
  RecorderOptions o;
  o.output_dir = fresh_dir("record_" + std::to_string(c.domain));
  if (!c.all_topics_late_writer) o.topics = names;
  o.mcap.compression = c.compression;
  o.mcap.chunk_size_bytes = c.max_file_size_bytes ? 16 * 1024 : 256 * 1024;
  o.max_file_size_bytes = c.max_file_size_bytes;
  o.max_file_duration_s = c.max_file_duration_s;
  // A writer of a type palpate does not know: recording every topic must skip it.
  dds::TypeSupport unknown = dds::type_support<std_msgs::msg::dds_::Float64_>();
  unknown.dds_name = "bag_test_msgs::msg::dds_::Unknown_";
  unknown.ros_name = "bag_test_msgs/msg/Unknown";
  dds::GenericPublisher unknown_writer(*pub_side, "/bag_test/unknown_type", unknown, loop_qos());
  Recorder recorder(rec_side, o);
  if (c.all_topics_late_writer) {
    ASSERT_TRUE(wait_until([&] { return recorder.topics().size() == size_t(early); }, 10.0));
    pubs.push_back(std::make_unique<dds::Publisher<JointState>>(*pub_side, names.back(), loop_qos()));
  }
  ASSERT_TRUE(wait_until([&] { return recorder.topics().size() == size_t(kTopics); }, 10.0));
  ASSERT_TRUE(wait_until([&] {
    for (auto& p : pubs) if (p->matched() < 1) return false;
    for (const auto& t : recorder.topics()) if (t.matched < 1) return false;  // both directions
    return true;
  }, 10.0));

  // 1 kHz on every topic, on an absolute schedule (no drift).
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kSamples; ++i) {
    std::this_thread::sleep_until(t0 + std::chrono::microseconds(1000 * i));
    for (int k = 0; k < kTopics; ++k) ASSERT_TRUE(pubs[k]->publish(joint_state(k, i)));
  }
  const double publish_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(publish_s, 2.5) << "the publisher did not keep 1 kHz: the rate claim is untested";
  wait_until([&] {
    for (const auto& t : recorder.topics()) if (t.received < uint64_t(kSamples)) return false;
    return true;
  }, 10.0);
  const RecorderReport report = recorder.stop();

  ASSERT_EQ(report.topics.size(), size_t(kTopics));
  for (const RecordedTopic& t : report.topics) {
    EXPECT_EQ(t.received, uint64_t(kSamples)) << t.topic;
    EXPECT_EQ(t.written, uint64_t(kSamples)) << t.topic;
    EXPECT_EQ(t.type, "sensor_msgs/msg/JointState");
  }
  std::cout << "[ bag ] " << kTopics * kSamples << " samples, " << report.files.size() << " file(s), "
            << report.bytes << " bytes, writer thread CPU " << report.writer_cpu_s << " s\n";

  // metadata.yaml: rosbag2's record of the same counts and files.
  const BagMetadata m = read_bag_metadata(o.output_dir + "/metadata.yaml");
  EXPECT_EQ(m.storage_identifier, "mcap");
  EXPECT_EQ(m.message_count, uint64_t(kTopics * kSamples));
  ASSERT_EQ(m.files.size(), report.files.size());
  const std::string base = fs::path(o.output_dir).filename().string();
  for (size_t f = 0; f < m.files.size(); ++f) EXPECT_EQ(m.files[f].path, base + "_" + std::to_string(f) + ".mcap");
  if (c.max_file_size_bytes) {
    EXPECT_GE(m.files.size(), 3u) << "split by size did not split";
  }
  if (c.max_file_duration_s > 0) {
    EXPECT_GE(m.files.size(), 3u) << "split by duration did not split";
    for (const BagFile& f : m.files) EXPECT_LT(f.duration_ns, uint64_t(c.max_file_duration_s * 1e9)) << f.path;
  }
  for (const BagTopic& t : m.topics) {
    EXPECT_EQ(t.message_count, uint64_t(kSamples));
    const auto offers = parse_offered_qos_profiles(t.offered_qos_profiles);
    ASSERT_EQ(offers.size(), 1u) << t.name;
    EXPECT_EQ(offers[0].reliability, OfferedQos::reliable);
    EXPECT_EQ(offers[0].deadline_ns, 50'000'000);  // the writer's deadline, from discovery
  }

  // The independent reader, file by file: counts add up, values are what was published.
  std::map<std::string, int> counts;
  std::map<std::string, nlohmann::json> first, last;
  for (const std::string& file : report.files) {
    const auto check = test::run_mcap_check(file);
    ASSERT_EQ(check.exit_code, 0) << file << ": " << check.stderr_text;
    EXPECT_EQ(check.summary["compression"], std::string(mcap_name(c.compression)));
    for (const auto& [topic, t] : check.summary["topics"].items()) {
      EXPECT_EQ(t["schema"], "sensor_msgs/msg/JointState");
      if (!counts[topic]) first[topic] = t;
      counts[topic] += t["count"].get<int>();
      last[topic] = t;
    }
  }
  for (int k = 0; k < kTopics; ++k) {
    const std::string& topic = names[k];
    EXPECT_EQ(counts[topic], kSamples) << topic;
    const auto& f = first[topic]["first"];
    EXPECT_EQ(f["header"]["stamp"]["sec"], 0);
    EXPECT_EQ(f["header"]["frame_id"], "MTM" + std::to_string(k));
    EXPECT_DOUBLE_EQ(f["position"][2].get<double>(), position(k, 0, 2));
    const auto& l = last[topic]["last"];
    EXPECT_EQ(l["header"]["stamp"]["sec"], kSamples - 1);
    EXPECT_DOUBLE_EQ(l["position"][1].get<double>(), position(k, kSamples - 1, 1));
    // log time (receipt) follows publish time (the writer's source timestamp) on one host.
    const int64_t lag_ns = first[topic]["first_log_time_ns"].get<int64_t>() -
                           first[topic]["first_publish_time_ns"].get<int64_t>();
    EXPECT_GE(lag_ns, 0);
    EXPECT_LT(lag_ns, 100'000'000);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, Record,
    ::testing::Values(RecordCase{dds::Backend::fast_dds, dds::Backend::cyclone_dds, Compression::zstd, 0, 0.6, true, 150},
                      RecordCase{dds::Backend::cyclone_dds, dds::Backend::fast_dds, Compression::lz4, 96 * 1024, 0, false, 151}),
    [](const auto& info) { return std::string(info.param.publisher == dds::Backend::fast_dds ? "FastToCyclone" : "CycloneToFast"); });

namespace {

/// A recording made by hand: `n` joint states 1 ms apart on `topic`.
std::string write_recording(const std::string& name, const std::string& topic, int n) {
  const std::string dir = fresh_dir(name);
  fs::create_directories(dir);
  const std::string path = dir + "/" + name + "_0.mcap";
  McapWriterOptions o;
  o.chunk_size_bytes = 8 * 1024;
  McapWriter w(path, o);
  const char* schema = msgs::ros2msg_schema("sensor_msgs/msg/JointState");
  const uint16_t s = w.add_schema("sensor_msgs/msg/JointState", "ros2msg", schema);
  const uint16_t ch = w.add_channel(s, topic, "cdr", {{"offered_qos_profiles", offered_qos_profiles_yaml({OfferedQos{}})}});
  const auto& ts = dds::type_support<JointState>();
  const uint64_t t0 = uint64_t(dds::now_ns());
  for (int i = 0; i < n; ++i) {
    const JointState js = joint_state(7, i);
    std::vector<uint8_t> b(ts.serialized_size(&js));
    size_t len = 0;
    EXPECT_TRUE(ts.serialize(&js, b.data(), b.size(), &len));
    w.write_message(ch, uint32_t(i), t0 + uint64_t(i) * 1'000'000, t0 + uint64_t(i) * 1'000'000, b.data(), len);
  }
  w.close();
  return path;
}

struct Received {
  std::mutex mutex;
  std::vector<int64_t> steady_ns;
  std::vector<int> stamps;
};

}  // namespace

TEST(Play, PublishesAtTheRecordedRateTimesRateOnTheRemappedTopic) {
  constexpr int kSamples = 500;  // 0.5 s recorded
  const std::string file = write_recording("play", "/bag_play/measured_js", kSamples);
  auto sub_side = participant(dds::Backend::cyclone_dds, 152, "bag_play_sub");
  auto play_side = participant(dds::Backend::fast_dds, 152, "bag_play_pub");
  Received got;
  dds::Subscription<JointState> sub(*sub_side, "/bag_play/remapped", dds::ros2_default(),
                                    [&](const JointState& s, const dds::SampleInfo& info) {
                                      std::lock_guard<std::mutex> lock(got.mutex);
                                      got.steady_ns.push_back(info.reception_steady_ns);
                                      got.stamps.push_back(s.header().stamp().sec());
                                    });
  PlayerOptions o;
  o.path = fs::path(file).parent_path().string();  // the directory, without metadata.yaml
  o.rate = 2.0;
  o.remap["/bag_play/measured_js"] = "/bag_play/remapped";
  o.delay_s = 0.2;
  o.wait_for_subscribers_s = 10;
  o.ready = [&] { return sub.matched() >= 1; };
  std::atomic<bool> stop{false};
  const PlayResult r = play(*play_side, o, stop);
  EXPECT_EQ(r.published, uint64_t(kSamples));
  EXPECT_TRUE(r.errors.empty());
  EXPECT_EQ(r.passes, 1);
  ASSERT_TRUE(wait_until([&] { std::lock_guard<std::mutex> l(got.mutex); return got.stamps.size() >= size_t(kSamples); }, 5.0))
      << got.stamps.size() << " received, first " << (got.stamps.empty() ? -1 : got.stamps.front()) << " last " << (got.stamps.empty() ? -1 : got.stamps.back());
  std::lock_guard<std::mutex> lock(got.mutex);
  ASSERT_EQ(got.stamps.size(), size_t(kSamples));
  for (int i = 0; i < kSamples; ++i) ASSERT_EQ(got.stamps[i], i) << "order or content";
  // 499 ms recorded at ×2: 0.2495 s between the first and the last sample.
  const double span_s = (got.steady_ns.back() - got.steady_ns.front()) * 1e-9;
  EXPECT_NEAR(span_s, 0.2495, 0.05);
}

TEST(Play, TruncatedRecordingPlaysWhatIsIntactAndSaysWhereItStopped) {
  const std::string file = write_recording("truncated", "/bag_trunc/measured_js", 2000);
  const auto size = fs::file_size(file);
  fs::resize_file(file, size * 2 / 3);
  const ReadStatus intact = McapReader(file).read(nullptr, true);
  ASSERT_TRUE(intact.error.has_value());
  ASSERT_GT(intact.messages, 100u);
  auto sub_side = participant(dds::Backend::fast_dds, 153, "bag_trunc_sub");
  auto play_side = participant(dds::Backend::cyclone_dds, 153, "bag_trunc_pub");
  std::atomic<int> received{0};
  dds::Subscription<JointState> sub(*sub_side, "/bag_trunc/measured_js", dds::ros2_default(),
                                    [&](const JointState&, const dds::SampleInfo&) { ++received; });
  PlayerOptions o;
  o.path = file;
  o.rate = 4.0;
  o.delay_s = 0.2;
  o.wait_for_subscribers_s = 10;
  o.ready = [&] { return sub.matched() >= 1; };
  std::atomic<bool> stop{false};
  const PlayResult r = play(*play_side, o, stop);
  EXPECT_EQ(r.published, intact.messages);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].kind(), McapError::Kind::truncated);
  EXPECT_EQ(r.errors[0].offset(), intact.stopped_at_offset);
  EXPECT_LT(r.errors[0].offset(), size * 2 / 3);
  EXPECT_TRUE(wait_until([&] { return received.load() == int(intact.messages); }, 5.0)) << received.load();
}

// The loop's rate: 10 joint-state topics at 1 kHz and a 20k-point cloud (320 KB) at 30 Hz,
// zstd, for 3 s. Nothing may be missing, and the figures (size, writer CPU) are printed.
TEST(Record, LoopRateTenTopicsAt1kHzAndPointCloudsAt30HzLosesNothing) {
  constexpr int kTopics = 10, kSamples = 3000, kCloudEvery = 33, kPoints = 20000;
  auto pub_side = participant(dds::Backend::fast_dds, 154, "bag_load_pub");
  auto rec_side = participant(dds::Backend::cyclone_dds, 154, "bag_load_rec");
  std::vector<std::unique_ptr<dds::Publisher<JointState>>> pubs;
  std::vector<std::string> names;
  for (int k = 0; k < kTopics; ++k) {
    names.push_back("/bag_load/arm" + std::to_string(k) + "/measured_js");
    pubs.push_back(std::make_unique<dds::Publisher<JointState>>(*pub_side, names.back(), loop_qos()));
  }
  dds::QosProfile cloud_qos = dds::ros2_default();
  cloud_qos.depth = 30;
  names.push_back("/bag_load/camera/points");
  dds::Publisher<sensor_msgs::msg::dds_::PointCloud2_> clouds(*pub_side, names.back(), cloud_qos);
  sensor_msgs::msg::dds_::PointCloud2_ cloud;
  cloud.height(1);
  cloud.width(kPoints);
  cloud.point_step(16);
  cloud.row_step(16 * kPoints);
  cloud.is_dense(true);
  for (const auto& [name, offset] : std::vector<std::pair<std::string, uint32_t>>{{"x", 0}, {"y", 4}, {"z", 8}}) {
    sensor_msgs::msg::dds_::PointField_ f;
    f.name(name);
    f.offset(offset);
    f.datatype(7);  // FLOAT32
    f.count(1);
    cloud.fields().push_back(f);
  }
  cloud.data().resize(16 * kPoints);

  RecorderOptions o;
  o.output_dir = fresh_dir("load");
  o.topics = names;
  Recorder recorder(rec_side, o);
  ASSERT_TRUE(wait_until([&] { return recorder.topics().size() == names.size(); }, 10.0));
  ASSERT_TRUE(wait_until([&] {
    for (auto& p : pubs) if (p->matched() < 1) return false;
    for (const auto& t : recorder.topics()) if (t.matched < 1) return false;
    return clouds.matched() >= 1;
  }, 10.0));

  int clouds_sent = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kSamples; ++i) {
    std::this_thread::sleep_until(t0 + std::chrono::microseconds(1000 * i));
    for (int k = 0; k < kTopics; ++k) ASSERT_TRUE(pubs[k]->publish(joint_state(k, i)));
    if (i % kCloudEvery == 0) {
      cloud.header().stamp().sec(clouds_sent);
      // Sensor noise does not compress: fill every byte, so zstd's cost is a real one.
      uint32_t lcg = uint32_t(clouds_sent) * 2654435761u + 1;
      for (uint8_t& b : cloud.data()) b = uint8_t((lcg = lcg * 1664525u + 1013904223u) >> 24);
      ASSERT_TRUE(clouds.publish(cloud));
      ++clouds_sent;
    }
  }
  const double publish_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  wait_until([&] {
    for (const auto& t : recorder.topics())
      if (t.received < uint64_t(t.topic == names.back() ? clouds_sent : kSamples)) return false;
    return true;
  }, 15.0);
  const RecorderReport report = recorder.stop();
  ASSERT_EQ(report.topics.size(), names.size());
  for (const RecordedTopic& t : report.topics) {
    const uint64_t sent = uint64_t(t.topic == names.back() ? clouds_sent : kSamples);
    EXPECT_EQ(t.received, sent) << t.topic;
    EXPECT_EQ(t.written, sent) << t.topic;
  }
  std::cout << "[ bag load ] published for " << publish_s << " s: " << kTopics * kSamples << " joint states + "
            << clouds_sent << " clouds of " << cloud.data().size() << " B; " << report.files.size() << " file, "
            << report.bytes << " bytes; writer thread CPU " << report.writer_cpu_s << " s\n";
  ASSERT_EQ(report.files.size(), 1u);
  const auto check = test::run_mcap_check(report.files[0]);
  ASSERT_EQ(check.exit_code, 0) << check.stderr_text;
  EXPECT_EQ(check.summary["topics"][names.back()]["count"], clouds_sent);
  EXPECT_EQ(check.summary["topics"][names.back()]["schema"], "sensor_msgs/msg/PointCloud2");
  EXPECT_EQ(check.summary["topics"][names.back()]["last"]["width"], kPoints);
  EXPECT_EQ(check.summary["topics"][names.back()]["last"]["data"]["length"], 16 * kPoints);
  EXPECT_EQ(check.summary["topics"][names[9]]["count"], kSamples);
  EXPECT_DOUBLE_EQ(check.summary["topics"][names[9]]["last"]["position"][0].get<double>(), position(9, kSamples - 1, 0));
}

TEST(Play, LoopsUntilStopped) {
  const std::string file = write_recording("loop", "/bag_loop/measured_js", 50);  // 49 ms long
  auto play_side = participant(dds::Backend::fast_dds, 155, "bag_loop_pub");
  PlayerOptions o;
  o.path = file;
  o.loop = true;
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    stop = true;
  });
  const PlayResult r = play(*play_side, o, stop);
  stopper.join();
  EXPECT_GE(r.passes, 4);  // ~8 passes of 49 ms fit in 400 ms
  EXPECT_LE(r.passes, 9);
  EXPECT_GE(r.published, uint64_t(r.passes) * 50);
  EXPECT_LT(r.published, uint64_t(r.passes + 1) * 50);
}
