#include <palpate/bag/recorder.hpp>

#include <palpate/bag/bag_metadata.hpp>
#include <palpate/framework/log.hpp>
#include <palpate/msgs.hpp>

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>
#include <ctime>

namespace palpate::bag {
namespace fs = std::filesystem;

namespace {

/// Samples queued by the DDS callbacks: one byte arena and an entry per sample, so a steady
/// recording reuses the same two buffers (swapped with the writer thread's) and does not
/// allocate per sample.
struct Batch {
  struct Entry {
    uint32_t topic;
    uint64_t log_time_ns, publish_time_ns;
    size_t offset, length;
  };
  std::vector<Entry> entries;
  std::vector<uint8_t> bytes;
  void clear() {
    entries.clear();
    bytes.clear();
  }
};

OfferedQos offered(const dds::QosProfile& q) {
  auto ns = [](double s) { return s > 0 ? int64_t(s * 1e9) : int64_t(-1); };
  OfferedQos o;
  o.reliability = q.reliability == dds::Reliability::reliable ? OfferedQos::reliable : OfferedQos::best_effort;
  o.durability = q.durability == dds::Durability::transient_local ? OfferedQos::transient_local : OfferedQos::volatile_;
  o.liveliness = q.liveliness == dds::Liveliness::automatic ? OfferedQos::automatic : OfferedQos::manual_by_topic;
  o.deadline_ns = ns(q.deadline_s);
  o.lifespan_ns = ns(q.lifespan_s);
  o.liveliness_lease_ns = ns(q.lease_s);
  return o;
}

/// What rosbag2 requests: reliable only if every writer offers it, transient local likewise;
/// no deadline or liveliness, so every writer matches. A deep history rides out a slow
/// listener without losing reliable samples.
dds::QosProfile request_for(const std::vector<dds::QosProfile>& writers) {
  dds::QosProfile q = dds::ros2_default();
  q.name = "palpate_bag_record";
  q.depth = 1000;
  const bool reliable = std::all_of(writers.begin(), writers.end(),
                                    [](const auto& w) { return w.reliability == dds::Reliability::reliable; });
  const bool transient = std::all_of(writers.begin(), writers.end(),
                                     [](const auto& w) { return w.durability == dds::Durability::transient_local; });
  q.reliability = reliable ? dds::Reliability::reliable : dds::Reliability::best_effort;
  q.durability = transient ? dds::Durability::transient_local : dds::Durability::volatile_;
  return q;
}

}  // namespace

struct Recorder::Impl {
  struct Topic : dds::detail::SampleSink {
    Impl* owner = nullptr;
    uint32_t index = 0;
    std::string topic, ros_type, schema, offered_qos_yaml;
    int writers = 0;
    std::atomic<uint64_t> received{0};
    std::atomic<uint64_t> written{0};  // incremented by the writer thread only
    std::unique_ptr<dds::detail::ReaderImpl> reader;
    void deliver(const uint8_t* data, size_t length, const dds::SampleInfo& info) override {
      owner->enqueue(index, data, length, info);
      received.fetch_add(1, std::memory_order_relaxed);
    }
  };

  std::shared_ptr<dds::Participant> participant;
  RecorderOptions options;
  std::string base_name;
  std::shared_ptr<spdlog::logger> log = logger("bag_record");

  mutable std::mutex topics_mutex;
  std::deque<std::unique_ptr<Topic>> topics;  // stable addresses: the readers hold them
  std::set<std::string> skipped;

  std::mutex queue_mutex;
  std::condition_variable queue_cv;
  Batch incoming;
  std::atomic<bool> stopping{false};
  std::atomic<bool> writer_done{false};
  std::exception_ptr writer_error;
  /// The writer thread stopped on an error (disk full, EIO): callbacks stop queueing, so
  /// memory does not grow with what can no longer be written.
  std::atomic<bool> writer_failed{false};
  std::atomic<uint64_t> dropped_after_failure{0};

  // Writer thread state.
  std::unique_ptr<McapWriter> writer;
  std::vector<uint16_t> channel_of_topic;  // per file: topic index -> channel id (0: none yet)
  std::vector<BagFile> files;
  uint64_t first_log_ns = UINT64_MAX, last_log_ns = 0;
  double writer_cpu_s = 0;

  std::thread discovery_thread, writer_thread;

  void enqueue(uint32_t topic, const uint8_t* data, size_t length, const dds::SampleInfo& info) {
    if (writer_failed.load(std::memory_order_relaxed)) {
      dropped_after_failure.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    std::lock_guard<std::mutex> lock(queue_mutex);
    incoming.entries.push_back({topic, uint64_t(dds::now_ns()), uint64_t(std::max<int64_t>(info.source_timestamp_ns, 0)),
                                incoming.bytes.size(), length});
    incoming.bytes.insert(incoming.bytes.end(), data, data + length);
  }

  bool wanted(const std::string& topic) const {
    if (topic.empty() || topic[0] != '/') return false;  // not a ROS topic ("rt/" prefix)
    return options.topics.empty() ||
           std::find(options.topics.begin(), options.topics.end(), topic) != options.topics.end();
  }

  void discover_once() {
    struct Found { std::string type; std::vector<dds::QosProfile> qos; };
    std::map<std::string, Found> found;
    for (const auto& e : participant->endpoints()) {
      if (e.local || e.kind != dds::EndpointInfo::Kind::writer || !wanted(e.topic)) continue;
      Found& f = found[e.topic];
      f.type = e.type_name;
      f.qos.push_back(e.qos);
    }
    for (auto& [name, f] : found) {
      {
        std::lock_guard<std::mutex> lock(topics_mutex);
        if (skipped.count(name) ||
            std::any_of(topics.begin(), topics.end(), [&](const auto& t) { return t->topic == name; }))
          continue;
      }
      const dds::TypeEntry* entry = msgs::find_type(f.type);
      const char* schema = entry ? msgs::ros2msg_schema(f.type) : nullptr;
      if (!entry || !schema) {
        log->warn("not recording {}: type {} is not one of palpate's IDL types", name, f.type);
        std::lock_guard<std::mutex> lock(topics_mutex);
        skipped.insert(name);
        continue;
      }
      auto t = std::make_unique<Topic>();
      t->owner = this;
      t->topic = name;
      t->ros_type = entry->support->ros_name;
      t->schema = schema;
      t->writers = int(f.qos.size());
      std::vector<OfferedQos> offers;
      for (const auto& q : f.qos) offers.push_back(offered(q));
      t->offered_qos_yaml = offered_qos_profiles_yaml(offers);
      {
        std::lock_guard<std::mutex> lock(topics_mutex);
        t->index = uint32_t(topics.size());
        topics.push_back(std::move(t));
      }
      Topic& added = *topics.back();
      auto reader = participant->create_reader(name, *entry->support, request_for(f.qos), &added);
      {
        std::lock_guard<std::mutex> lock(topics_mutex);  // topics() reads it
        added.reader = std::move(reader);
      }
      log->info("recording {} [{}] from {} writer(s)", name, added.ros_type, added.writers);
    }
  }

  void discovery_loop() {
    while (!stopping) {
      try {
        discover_once();
      } catch (const std::exception& e) {
        log->error("discovery: {}", e.what());
      }
      const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.discovery_period_s);
      while (!stopping && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  std::string file_path(size_t k) const {
    if (!options.file_name.empty())
      return (fs::path(options.output_dir) / (base_name + (k ? "_" + std::to_string(k) : "") + ".mcap")).string();
    return (fs::path(options.output_dir) / (base_name + "_" + std::to_string(k) + ".mcap")).string();
  }

  void open_file() {
    writer = std::make_unique<McapWriter>(file_path(files.size()), options.mcap);
    channel_of_topic.clear();
  }

  void close_file() {
    if (!writer) return;
    writer->close();
    BagFile f;
    f.path = fs::path(writer->path()).filename().string();
    f.message_count = writer->message_count();
    f.starting_time_ns = writer->first_log_time_ns();
    f.duration_ns = writer->message_count() ? writer->last_log_time_ns() - writer->first_log_time_ns() : 0;
    files.push_back(f);
    writer.reset();
  }

  uint16_t channel_for(uint32_t topic) {
    if (channel_of_topic.size() <= topic) channel_of_topic.resize(topic + 1, 0);
    if (channel_of_topic[topic] == 0) {
      std::lock_guard<std::mutex> lock(topics_mutex);
      const Topic& t = *topics[topic];
      const uint16_t schema = writer->add_schema(t.ros_type, "ros2msg", t.schema);
      channel_of_topic[topic] =
          writer->add_channel(schema, t.topic, "cdr", {{"offered_qos_profiles", t.offered_qos_yaml}});
    }
    return channel_of_topic[topic];
  }

  bool split_due(uint64_t log_time_ns) const {
    if (writer->message_count() == 0) return false;
    if (options.max_file_size_bytes && writer->size_bytes() >= options.max_file_size_bytes) return true;
    return options.max_file_duration_s > 0 &&
           double(log_time_ns - writer->first_log_time_ns()) * 1e-9 >= options.max_file_duration_s;
  }

  void write_batch(const Batch& batch) {
    for (const Batch::Entry& e : batch.entries) {
      if (split_due(e.log_time_ns)) {
        close_file();
        open_file();
      }
      Topic* t;
      {
        std::lock_guard<std::mutex> lock(topics_mutex);
        t = topics[e.topic].get();
      }
      const uint16_t channel = channel_for(e.topic);
      writer->write_message(channel, uint32_t(t->written.load()), e.log_time_ns, e.publish_time_ns,
                            batch.bytes.data() + e.offset, e.length);
      ++t->written;
      first_log_ns = std::min(first_log_ns, e.log_time_ns);
      last_log_ns = std::max(last_log_ns, e.log_time_ns);
    }
  }

  void writer_loop() {
    Batch mine;
    try {
      while (true) {
        {
          std::unique_lock<std::mutex> lock(queue_mutex);
          queue_cv.wait_for(lock, std::chrono::milliseconds(20));
          std::swap(mine, incoming);
        }
        write_batch(mine);
        mine.clear();
        if (writer_done) {
          std::lock_guard<std::mutex> lock(queue_mutex);
          if (incoming.entries.empty()) break;
        }
      }
      close_file();
    } catch (...) {
      writer_error = std::current_exception();
      writer_failed = true;
      std::lock_guard<std::mutex> lock(queue_mutex);
      incoming.clear();
    }
    timespec cpu{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu);
    writer_cpu_s = double(cpu.tv_sec) + cpu.tv_nsec * 1e-9;
  }

  void write_metadata() {
    BagMetadata m;
    for (const BagFile& f : files) m.message_count += f.message_count;
    m.starting_time_ns = m.message_count ? first_log_ns : 0;
    m.duration_ns = m.message_count ? last_log_ns - first_log_ns : 0;
    m.files = files;
    std::lock_guard<std::mutex> lock(topics_mutex);
    for (const auto& t : topics) m.topics.push_back({t->topic, t->ros_type, "cdr", t->offered_qos_yaml, t->written.load()});
    write_bag_metadata((fs::path(options.output_dir) / "metadata.yaml").string(), m);
  }
};

Recorder::Recorder(std::shared_ptr<dds::Participant> participant, RecorderOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& i = *impl_;
  i.participant = std::move(participant);
  i.options = std::move(options);
  const fs::path dir(i.options.output_dir);
  if (i.options.file_name.empty()) {
    if (fs::exists(dir)) throw std::runtime_error("output directory " + dir.string() + " already exists");
    i.base_name = fs::absolute(dir).lexically_normal().filename().string();
    if (i.base_name.empty()) i.base_name = fs::absolute(dir).parent_path().filename().string();
  } else {
    // One named file in a folder that may exist (a run folder): never over an earlier bag.
    for (const fs::path& taken : {dir / "metadata.yaml", dir / (i.options.file_name + ".mcap")})
      if (fs::exists(taken)) throw std::runtime_error(taken.string() + " already exists");
    i.base_name = i.options.file_name;
  }
  fs::create_directories(dir);
  i.open_file();
  i.writer_thread = std::thread([&i] { i.writer_loop(); });
  i.discovery_thread = std::thread([&i] { i.discovery_loop(); });
}

bool Recorder::failed() const { return impl_ && impl_->writer_failed.load(); }

Recorder::~Recorder() {
  if (!impl_) return;
  try {
    stop();
  } catch (const std::exception& e) {
    impl_->log->error("stopping: {}", e.what());
  }
}

std::vector<RecordedTopic> Recorder::topics() const {
  std::vector<RecordedTopic> out;
  if (!impl_) return out;
  std::lock_guard<std::mutex> lock(impl_->topics_mutex);
  for (const auto& t : impl_->topics)
    out.push_back({t->topic, t->ros_type, t->received.load(), t->written.load(), t->writers,
                   t->reader ? t->reader->status().matched : 0});
  return out;
}

RecorderReport Recorder::stop() {
  RecorderReport report;
  if (!impl_) return report;
  Impl& i = *impl_;
  i.stopping = true;
  if (i.discovery_thread.joinable()) i.discovery_thread.join();
  // Readers first: once they are gone no callback can enqueue, so the drain below is complete.
  std::vector<std::unique_ptr<dds::detail::ReaderImpl>> readers;
  {
    std::lock_guard<std::mutex> lock(i.topics_mutex);
    for (auto& t : i.topics) readers.push_back(std::move(t->reader));
  }
  readers.clear();  // outside the lock: deleting a reader waits for its running callback
  i.writer_done = true;
  i.queue_cv.notify_all();
  if (i.writer_thread.joinable()) i.writer_thread.join();
  report.topics = topics();
  for (const BagFile& f : i.files) {
    const std::string p = (fs::path(i.options.output_dir) / f.path).string();
    report.files.push_back(p);
    report.bytes += fs::file_size(p);
  }
  report.writer_cpu_s = i.writer_cpu_s;
  std::exception_ptr error = i.writer_error;
  if (!error) i.write_metadata();
  impl_.reset();
  if (error) std::rethrow_exception(error);
  return report;
}

}  // namespace palpate::bag
