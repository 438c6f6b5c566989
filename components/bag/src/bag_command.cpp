#include <palpate/bag/bag_command.hpp>

#include <palpate/bag/bag_info.hpp>
#include <palpate/bag/player.hpp>
#include <palpate/bag/recorder.hpp>

#include <chrono>
#include <filesystem>
#include <csignal>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

namespace palpate::bag {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

/// rosbag2's default bag name: rosbag2_YYYY_MM_DD-HH_MM_SS.
std::string default_bag_name() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::ostringstream s;
  s << std::put_time(&tm, "rosbag2_%Y_%m_%d-%H_%M_%S");
  return s.str();
}

std::shared_ptr<dds::Participant> join(const std::string& backend, int domain_id, const char* name) {
  dds::ParticipantOptions o = dds::options_from_env();
  if (!backend.empty()) o.backend = dds::parse_backend(backend);
  if (domain_id >= 0) o.domain_id = domain_id;
  o.name = name;
  return dds::Participant::create(o);
}

}  // namespace

BagCommand::BagCommand(CLI::App& app) {
  bag_ = app.add_subcommand("bag", "record DDS topics to MCAP (rosbag2's layout), play them back, describe them");
  bag_->require_subcommand(1);
  bag_->fallthrough();

  record_ = bag_->add_subcommand("record", "record topics into a bag directory of MCAP files");
  record_->fallthrough();
  record_->add_option("TOPICS", topics_, "ROS topics to record (default: every topic with a writer)");
  record_->add_option("-o,--output", output_, "bag directory to create (default: rosbag2_YYYY_MM_DD-HH_MM_SS); DIR/NAME.mcap: that file (then NAME_1.mcap, ... if split) and metadata.yaml in DIR, which may exist");
  record_->add_option("--compression", compression_, "chunk compression: zstd | lz4 | none")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}));
  record_->add_option("--chunk-size", chunk_size_, "uncompressed bytes per chunk")->check(CLI::Range(1024, 1 << 30));
  record_->add_option("-b,--max-bag-size", max_size_, "start a new file after this many bytes (0: never)");
  record_->add_option("-d,--max-bag-duration", max_duration_s_, "start a new file after this many seconds (0: never)")
      ->check(CLI::NonNegativeNumber);
  record_->add_option("--duration", duration_s_, "stop after this many seconds (0: at Ctrl-C)")
      ->check(CLI::NonNegativeNumber);

  play_ = bag_->add_subcommand("play", "publish a recording back onto DDS at its recorded rate");
  play_->fallthrough();
  play_->add_option("BAG", path_, "bag directory or .mcap file")->required();
  play_->add_option("-r,--rate", rate_, "speed factor")->check(CLI::PositiveNumber);
  play_->add_flag("-l,--loop", loop_, "play again from the start until Ctrl-C");
  // One value per flag, so a following BAG is not taken for another rule.
  play_->add_option("--remap", remaps_, "topic remapping, /from:=/to (repeat the flag)")->allow_extra_args(false);
  play_->add_option("--topics", topics_, "a recorded topic to play (repeat the flag; default: all)")->allow_extra_args(false);
  play_->add_option("--delay", delay_s_, "seconds before the first message (discovery), after --wait-for-subscribers")
      ->check(CLI::NonNegativeNumber);
  play_->add_option("--wait-for-subscribers", wait_s_, "first wait up to this long until every topic has a reader (0: don't)")
      ->check(CLI::NonNegativeNumber);

  info_ = bag_->add_subcommand("info", "files, duration, topics, types and counts of a recording");
  info_->fallthrough();
  info_->add_option("BAG", path_, "bag directory or .mcap file")->required();
}

int BagCommand::run(const std::string& backend, int domain_id) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    if (record_->parsed()) return record(backend, domain_id);
    if (play_->parsed()) return play(backend, domain_id);
    return print_bag_info(path_, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "palpate bag: error: " << e.what() << "\n";
    return 2;
  }
}

int BagCommand::record(const std::string& backend, int domain_id) {
  RecorderOptions o;
  o.output_dir = output_.empty() ? default_bag_name() : output_;
  if (const std::filesystem::path out(o.output_dir); out.extension() == ".mcap") {
    o.file_name = out.stem().string();
    o.output_dir = out.has_parent_path() ? out.parent_path().string() : ".";
  }
  o.topics = topics_;
  o.mcap.compression = parse_compression(compression_);
  o.mcap.chunk_size_bytes = chunk_size_;
  o.max_file_size_bytes = max_size_;
  o.max_file_duration_s = max_duration_s_;
  Recorder recorder(join(backend, domain_id, "palpate_bag_record"), o);
  std::cerr << "palpate bag: recording into " << o.output_dir << " (Ctrl-C stops)\n";
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop && !recorder.failed()) {  // a write error ends the recording (stop() says why)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (duration_s_ > 0 && std::chrono::steady_clock::now() - start > std::chrono::duration<double>(duration_s_)) break;
  }
  const RecorderReport r = recorder.stop();
  for (const RecordedTopic& t : r.topics)
    std::cerr << "  " << t.topic << " [" << t.type << "]: " << t.written << " written of " << t.received
              << " received\n";
  std::cerr << "palpate bag: " << r.files.size() << " file(s), " << r.bytes << " bytes, writer thread CPU "
            << r.writer_cpu_s << " s\n";
  return 0;
}

int BagCommand::play(const std::string& backend, int domain_id) {
  PlayerOptions o;
  o.path = path_;
  o.rate = rate_;
  o.loop = loop_;
  o.topics = topics_;
  o.delay_s = delay_s_;
  o.wait_for_subscribers_s = wait_s_;
  for (const std::string& rule : remaps_) o.remap.insert(parse_remap(rule));
  auto participant = join(backend, domain_id, "palpate_bag_play");
  const PlayResult r = bag::play(*participant, o, g_stop);
  std::cerr << "palpate bag: published " << r.published << " messages, skipped " << r.skipped << ", " << r.passes
            << " complete pass(es)\n";
  for (size_t i = 0; i < r.errors.size(); ++i)
    std::cerr << "palpate bag: " << r.damaged_files[i] << ": " << r.errors[i].what() << "\n";
  return r.errors.empty() ? 0 : 1;
}

}  // namespace palpate::bag
