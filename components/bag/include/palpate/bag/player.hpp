// Plays a recording back onto DDS: each message is published at its recorded log time
// (relative to the first message) divided by `rate`, on the recorded topic or its remap,
// with the recorded writers' reliability and durability (the first writer's, as rosbag2
// offers when they agree). Messages are deserialized with palpate's type support and
// published through GenericPublisher, so either vendor plays any recording.
//
// `path` is a bag directory (its metadata.yaml lists the files; without one, every .mcap in
// it in name order) or one .mcap file.
//
// Failure modes: a file that cannot be opened or is not MCAP throws McapError; a damaged
// file (truncated, bad CRC, unknown schema encoding) plays up to the damage, is logged with
// its offset and returned in PlayResult::errors, and playing goes on with the next file.
// Topics of unknown types are skipped with a warning.
#pragma once

#include <palpate/bag/mcap_records.hpp>
#include <palpate/dds/participant.hpp>

#include <atomic>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace palpate::bag {

struct PlayerOptions {
  std::string path;
  double rate = 1.0;                           ///< speed factor: 2 plays twice as fast
  bool loop = false;                           ///< start over at the end, until stopped
  std::map<std::string, std::string> remap;    ///< recorded topic -> published topic
  std::vector<std::string> topics;             ///< recorded topics to play; empty: all
  double delay_s = 0;                          ///< wait before the first message (discovery)
  /// Before the delay, wait up to this long until every publisher matches a reader (0: don't):
  /// reliable volatile samples sent before matching are lost, so tests and pipelines that
  /// must see the first message wait here.
  double wait_for_subscribers_s = 0;
  /// With wait_for_subscribers_s: also wait until this returns true. For programs that know
  /// their readers (a reader matches a writer a little after the writer matches it, and a
  /// volatile reader drops what came before).
  std::function<bool()> ready;
};

struct PlayResult {
  uint64_t published = 0;
  uint64_t skipped = 0;                      ///< unknown type, filtered out or malformed
  int passes = 0;                            ///< complete passes over the recording
  std::vector<McapError> errors;             ///< damage found, with file offsets
  std::vector<std::string> damaged_files;    ///< the file of each error
};

/// The .mcap files of a bag directory or the single file `path`, in play order.
std::vector<std::string> bag_files(const std::string& path);

/// Plays until the end (or forever with `loop`) or until `stop` becomes true.
PlayResult play(dds::Participant& participant, const PlayerOptions& options, const std::atomic<bool>& stop);

/// Parses "/from:=/to"; throws std::invalid_argument otherwise.
std::pair<std::string, std::string> parse_remap(const std::string& rule);

}  // namespace palpate::bag
