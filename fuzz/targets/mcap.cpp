// MCAP recordings: bag::McapReader as `palpate bag play` and `palpate bag info` use it — the
// leading magic, the streaming read of the data section (record lengths against the file,
// Schema/Channel/Message records, chunks: compression none/zstd/lz4, their size bound and CRC,
// records inside chunks, Data End's CRC, the Footer, the trailing magic), tolerant and strict,
// and summarize() (the Footer's summary section: Statistics, Chunk Index; else a scan).
//
// Input: the file.
// Allowed: bag::McapError. Checked: every message delivered lies inside the reader's buffer
// (ASan) and names a channel the reader knows; tolerant and strict reads agree on how many
// messages precede the first error.
#include "fuzz_support.hpp"

#include <palpate/bag/mcap_reader.hpp>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = palpate::fuzz::write_scratch("bag.mcap", data, size);
  try {
    palpate::bag::McapReader reader(path);
    uint64_t sum = 0;
    const auto on_message = [&](const palpate::bag::MessageView& m) {
      if (!reader.channels().count(m.channel_id)) palpate::fuzz::finding("a message on an unknown channel was delivered");
      for (size_t i = 0; i < m.length; ++i) sum += m.data[i];  // every byte readable
    };
    const palpate::bag::ReadStatus tolerant = reader.read(on_message, true);
    if (tolerant.complete == tolerant.error.has_value()) palpate::fuzz::finding("ReadStatus: complete and error disagree");
    uint64_t strict_messages = 0;
    try {
      strict_messages = reader.read([&](const palpate::bag::MessageView& m) { ++strict_messages, on_message(m); }, false).messages;
      if (!tolerant.complete) palpate::fuzz::finding("the strict read passed where the tolerant one stopped");
    } catch (const palpate::bag::McapError& e) {
      if (tolerant.complete) palpate::fuzz::finding(std::string("the strict read failed where the tolerant one passed: ") + e.what());
    }
    if (strict_messages != tolerant.messages)
      palpate::fuzz::finding("strict and tolerant reads delivered " + std::to_string(strict_messages) + " and " +
                             std::to_string(tolerant.messages) + " messages");
    reader.summarize();
  } catch (const palpate::bag::McapError&) {
    return 0;
  } catch (...) {
    palpate::fuzz::unexpected_exception("bag::McapReader");
  }
  return 0;
}
