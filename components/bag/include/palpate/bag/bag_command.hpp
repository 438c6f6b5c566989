// `palpate bag record | play | info`, registered on the palpate program's CLI11 app:
//
//   palpate bag record [TOPIC...] [-o DIR] [--compression zstd|lz4|none] [--chunk-size B]
//                      [--max-bag-size B] [--max-bag-duration S] [--duration S]
//   palpate bag play BAG [-r RATE] [-l] [--remap /a:=/b]... [--topics T]... [--delay S]
//                        [--wait-for-subscribers S]
//   palpate bag info BAG
// `--backend` and `--domain` are the program's global options.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace palpate::bag {

class BagCommand {
 public:
  explicit BagCommand(CLI::App& app);
  /// True when the command line chose `bag ...`.
  bool selected() const { return bag_->parsed(); }
  /// Runs the chosen subcommand; `backend` empty and `domain_id` < 0 mean "from the
  /// environment". Returns the exit status (errors are printed, not thrown).
  int run(const std::string& backend, int domain_id);

 private:
  int record(const std::string& backend, int domain_id);
  int play(const std::string& backend, int domain_id);

  CLI::App* bag_;
  CLI::App* record_;
  CLI::App* play_;
  CLI::App* info_;
  std::vector<std::string> topics_, remaps_;
  std::string output_, compression_ = "zstd", path_;
  uint64_t chunk_size_ = 1 << 20, max_size_ = 0;
  double max_duration_s_ = 0, duration_s_ = 0, rate_ = 1.0, delay_s_ = 1.0, wait_s_ = 0;
  bool loop_ = false;
};

}  // namespace palpate::bag
