#include "palpate/view/foxglove_protocol.hpp"

#include <cstdio>
#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

namespace palpate::view::protocol {
namespace {

using nlohmann::json;

void put_u32_le(uint8_t* out, uint32_t value) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<uint8_t>(value >> (8 * i));
}

void put_u64_le(uint8_t* out, uint64_t value) {
  for (int i = 0; i < 8; ++i) out[i] = static_cast<uint8_t>(value >> (8 * i));
}

// Ids are u32 on the wire; JSON numbers may be negative, fractional or too large.
bool read_u32(const json& object, const char* key, uint32_t& out, std::string& error) {
  auto it = object.find(key);
  if (it == object.end()) {
    error = std::string("missing field '") + key + "'";
    return false;
  }
  if (!it->is_number_unsigned() || it->get<uint64_t>() > std::numeric_limits<uint32_t>::max()) {
    error = std::string("field '") + key + "' must be an integer in [0, 2^32)";
    return false;
  }
  out = static_cast<uint32_t>(it->get<uint64_t>());
  return true;
}

ClientRequest invalid(std::string error) {
  ClientRequest request;
  request.error = std::move(error);
  return request;
}

ClientRequest parse_subscribe(const json& message) {
  auto list = message.find("subscriptions");
  if (list == message.end() || !list->is_array()) return invalid("subscribe: 'subscriptions' must be an array");
  ClientRequest request;
  request.kind = ClientRequest::Kind::subscribe;
  for (const json& entry : *list) {
    if (!entry.is_object()) return invalid("subscribe: each subscription must be an object");
    uint32_t id = 0, channel_id = 0;
    std::string error;
    if (!read_u32(entry, "id", id, error) || !read_u32(entry, "channelId", channel_id, error)) {
      return invalid("subscribe: " + error);
    }
    request.subscriptions.emplace_back(id, channel_id);
  }
  return request;
}

ClientRequest parse_unsubscribe(const json& message) {
  auto list = message.find("subscriptionIds");
  if (list == message.end() || !list->is_array()) return invalid("unsubscribe: 'subscriptionIds' must be an array");
  ClientRequest request;
  request.kind = ClientRequest::Kind::unsubscribe;
  for (const json& entry : *list) {
    if (!entry.is_number_unsigned() || entry.get<uint64_t>() > std::numeric_limits<uint32_t>::max()) {
      return invalid("unsubscribe: subscription ids must be integers in [0, 2^32)");
    }
    request.subscription_ids.push_back(static_cast<uint32_t>(entry.get<uint64_t>()));
  }
  return request;
}

}  // namespace

void encode_message_data(uint32_t subscription_id, uint64_t timestamp_ns, const uint8_t* payload,
                         size_t payload_bytes, std::vector<uint8_t>& frame) {
  frame.resize(kMessageDataHeaderBytes + payload_bytes);
  frame[0] = kMessageDataOpcode;
  put_u32_le(&frame[1], subscription_id);
  put_u64_le(&frame[5], timestamp_ns);
  if (payload_bytes > 0) std::memcpy(&frame[kMessageDataHeaderBytes], payload, payload_bytes);
}

std::string server_info_json(const std::string& name, const std::string& session_id,
                             const std::map<std::string, std::string>& metadata) {
  json message = {{"op", "serverInfo"},
                  {"name", name},
                  {"capabilities", json::array()},
                  {"supportedEncodings", {"cdr", "json"}},
                  {"metadata", json::object()},
                  {"sessionId", session_id}};
  for (const auto& [key, value] : metadata) message["metadata"][key] = value;
  return message.dump();
}

std::string advertise_json(const std::vector<std::pair<uint32_t, ChannelSpec>>& channels) {
  json list = json::array();
  for (const auto& [id, spec] : channels) {
    list.push_back({{"id", id},
                    {"topic", spec.topic},
                    {"encoding", spec.encoding},
                    {"schemaName", spec.schema_name},
                    {"schema", spec.schema},
                    {"schemaEncoding", spec.schema_encoding}});
  }
  // Topic names and schemas come from DDS discovery: replace invalid UTF-8 rather than throw.
  return json{{"op", "advertise"}, {"channels", list}}.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string unadvertise_json(const std::vector<uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string status_json(StatusLevel level, const std::string& message) {
  return json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

ClientRequest parse_client_text(const std::string& text) {
  json message = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (message.is_discarded()) return invalid("message is not valid JSON");
  if (!message.is_object()) return invalid("message must be a JSON object");
  auto op = message.find("op");
  if (op == message.end() || !op->is_string()) return invalid("message has no string field 'op'");
  const std::string& name = op->get_ref<const std::string&>();
  if (name == "subscribe") return parse_subscribe(message);
  if (name == "unsubscribe") return parse_unsubscribe(message);
  // Advertise, parameters, services, connection graph, assets: capabilities not offered.
  // Cap the echoed name so a huge op cannot make a huge reply.
  return invalid("unsupported op '" + name.substr(0, 64) + "' (this server implements subscribe and unsubscribe)");
}

std::string describe_refused_client_binary(const uint8_t* data, size_t size) {
  if (size == 0) return "empty binary message";
  char opcode[8];
  std::snprintf(opcode, sizeof opcode, "0x%02x", data[0]);
  if (data[0] == 0x01) return std::string("client message data (opcode ") + opcode + ") refused: no clientPublish capability";
  if (data[0] == 0x02) return std::string("service call request (opcode ") + opcode + ") refused: no services capability";
  return std::string("unknown binary opcode ") + opcode;
}

}  // namespace palpate::view::protocol
