// `palpate bag info`: what `ros2 bag info` prints (files, size, storage id, duration, start,
// end, message count, per topic type / count / serialization format), taken from the MCAP
// files themselves (their summary sections, or a scan where a summary is missing or bad).
#pragma once

#include <ostream>
#include <string>

namespace palpate::bag {

/// Prints the report for a bag directory or one .mcap file. Returns 0 if every file is
/// intact, 1 if one is damaged (its error and offset are printed; counts are of the intact
/// part). Throws McapError if a file is not MCAP or cannot be opened.
int print_bag_info(const std::string& path, std::ostream& out);

}  // namespace palpate::bag
