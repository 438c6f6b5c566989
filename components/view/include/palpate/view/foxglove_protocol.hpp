// Foxglove WebSocket protocol v1 (subprotocol "foxglove.websocket.v1"), the part the live
// view speaks: the server's JSON messages (serverInfo, advertise, unadvertise, status), the
// binary Message Data frame, and the client's subscribe / unsubscribe requests.
// Spec: https://github.com/foxglove/ws-protocol/blob/main/docs/spec.md
//
// Pure functions, no sockets: FoxgloveServer (foxglove_server.hpp) sends what these build;
// the unit test checks them byte by byte.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace palpate::view {

inline constexpr const char* kFoxgloveSubprotocol = "foxglove.websocket.v1";

// One topic the server offers. encoding: "cdr" (payload = the DDS sample bytes including
// the 4-byte encapsulation header) or "json" (UTF-8 JSON text). schema_encoding: "ros2msg"
// (schema = the .msg text with its dependencies, as ROS 2 bags store it) or "jsonschema".
struct ChannelSpec {
  std::string topic;
  std::string encoding;
  std::string schema_name;
  std::string schema;
  std::string schema_encoding;
  // Latched: the server keeps the newest sample and sends it to each new subscription at
  // once, as DDS transient-local durability would (for samples published rarely, like a
  // scene). The new subscriber may get that sample twice if it is published meanwhile.
  bool latched = false;
};

namespace protocol {

// Status levels of the spec's "status" message.
enum class StatusLevel : int { info = 0, warning = 1, error = 2 };

// Server → client binary opcode 0x01: Message Data.
inline constexpr uint8_t kMessageDataOpcode = 0x01;
// opcode (1) + subscription id (u32 LE) + receive timestamp in ns (u64 LE).
inline constexpr size_t kMessageDataHeaderBytes = 13;

// Writes a Message Data frame into `frame`, replacing its contents; reuses its capacity,
// so a frame kept from one sample to the next does not allocate once it is large enough.
void encode_message_data(uint32_t subscription_id, uint64_t timestamp_ns, const uint8_t* payload,
                         size_t payload_bytes, std::vector<uint8_t>& frame);

std::string server_info_json(const std::string& name, const std::string& session_id,
                             const std::map<std::string, std::string>& metadata);
std::string advertise_json(const std::vector<std::pair<uint32_t, ChannelSpec>>& channels);
std::string unadvertise_json(const std::vector<uint32_t>& channel_ids);
std::string status_json(StatusLevel level, const std::string& message);

// A client's text message, parsed. kind == invalid carries the reason in `error`.
struct ClientRequest {
  enum class Kind { subscribe, unsubscribe, invalid };
  Kind kind = Kind::invalid;
  // subscribe: (client-chosen subscription id, channel id) pairs, in the client's order.
  std::vector<std::pair<uint32_t, uint32_t>> subscriptions;
  // unsubscribe: subscription ids.
  std::vector<uint32_t> subscription_ids;
  std::string error;
};

// Parses one text frame. Never throws: bad JSON, a missing or unknown op, or fields of the
// wrong type give kind == invalid and an error naming what was wrong.
ClientRequest parse_client_text(const std::string& text);

// The error for a client binary frame: this server advertises no clientPublish or services
// capability, so every client binary frame is refused; the text names its opcode.
std::string describe_refused_client_binary(const uint8_t* data, size_t size);

}  // namespace protocol
}  // namespace palpate::view
