#include <palpate/bag/bag_info.hpp>

#include <palpate/bag/mcap_reader.hpp>
#include <palpate/bag/player.hpp>

#include <ctime>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

namespace palpate::bag {
namespace fs = std::filesystem;

namespace {

std::string human_size(uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double v = double(bytes);
  int u = 0;
  while (v >= 1024 && u < 4) {
    v /= 1024;
    ++u;
  }
  std::ostringstream s;
  s << std::fixed << std::setprecision(u ? 1 : 0) << v << " " << units[u];
  return s.str();
}

std::string stamp(uint64_t ns) {
  const std::time_t sec = std::time_t(ns / 1000000000ull);
  std::tm tm{};
  localtime_r(&sec, &tm);
  std::ostringstream s;
  s << std::put_time(&tm, "%b %e %Y %H:%M:%S") << "." << std::setw(9) << std::setfill('0') << ns % 1000000000ull
    << " (" << ns / 1000000000ull << "." << std::setw(9) << ns % 1000000000ull << ")";
  return s.str();
}

}  // namespace

int print_bag_info(const std::string& path, std::ostream& out) {
  struct Row { std::string type; uint64_t count = 0; };
  std::map<std::string, Row> topics;
  uint64_t bytes = 0, messages = 0, start = UINT64_MAX, end = 0;
  std::vector<std::string> names, damage;
  for (const std::string& file : bag_files(path)) {
    McapReader reader(file);
    const McapSummary s = reader.summarize();
    names.push_back(fs::path(file).filename().string());
    bytes += s.file_size;
    messages += s.message_count;
    if (s.message_count) {
      start = std::min(start, s.start_time_ns);
      end = std::max(end, s.end_time_ns);
    }
    for (const auto& [id, channel] : s.channels) {
      Row& r = topics[channel.topic];
      const auto schema = s.schemas.find(channel.schema_id);
      if (schema != s.schemas.end()) r.type = schema->second.name;
      const auto n = s.channel_message_counts.find(id);
      if (n != s.channel_message_counts.end()) r.count += n->second;
    }
    if (s.scan_error) damage.push_back(names.back() + ": " + s.scan_error->what());
  }
  const auto field = [&](const char* name) -> std::ostream& { return out << std::left << std::setw(19) << name; };
  field("Files:");
  for (size_t i = 0; i < names.size(); ++i) out << (i ? std::string(19, ' ') : "") << names[i] << "\n";
  field("Bag size:") << human_size(bytes) << "\n";
  field("Storage id:") << "mcap\n";
  const uint64_t duration_ns = messages ? end - start : 0;
  field("Duration:") << duration_ns / 1000000000ull << "." << std::setw(9) << std::setfill('0')
                     << duration_ns % 1000000000ull << std::setfill(' ') << "s\n";
  if (messages) {
    field("Start:") << stamp(start) << "\n";
    field("End:") << stamp(end) << "\n";
  }
  field("Messages:") << messages << "\n";
  field("Topic information:");
  bool first = true;
  for (const auto& [topic, r] : topics) {
    out << (first ? "" : std::string(19, ' ')) << "Topic: " << topic << " | Type: " << r.type
        << " | Count: " << r.count << " | Serialization Format: cdr\n";
    first = false;
  }
  if (first) out << "\n";
  for (const std::string& d : damage) out << "Damaged: " << d << " (counts are of the intact part)\n";
  return damage.empty() ? 0 : 1;
}

}  // namespace palpate::bag
