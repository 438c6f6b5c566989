// The protocol's bytes and JSON, checked against the spec's layout written out by hand.
#include "palpate/view/foxglove_protocol.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace palpate::view::protocol {
namespace {

using nlohmann::json;

TEST(MessageData, LayoutIsOpcodeThenLittleEndianIdsThenPayload) {
  const uint8_t payload[] = {0x00, 0x01, 0x00, 0x00, 0xAB};
  std::vector<uint8_t> frame;
  encode_message_data(0x04030201u, 0x0C0B0A0908070605ull, payload, sizeof payload, frame);
  const std::vector<uint8_t> expected = {0x01, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08,
                                         0x09, 0x0A, 0x0B, 0x0C, 0x00, 0x01, 0x00, 0x00, 0xAB};
  EXPECT_EQ(frame, expected);
}

TEST(MessageData, ReusesTheFramesCapacity) {
  std::vector<uint8_t> frame;
  const std::vector<uint8_t> big(1000, 7), small(3, 9);
  encode_message_data(1, 2, big.data(), big.size(), frame);
  const uint8_t* storage = frame.data();
  encode_message_data(1, 2, small.data(), small.size(), frame);
  EXPECT_EQ(frame.size(), kMessageDataHeaderBytes + 3);
  EXPECT_EQ(frame.data(), storage);
  EXPECT_EQ(frame.back(), 9);
}

TEST(MessageData, EmptyPayloadIsHeaderOnly) {
  std::vector<uint8_t> frame(50, 0xFF);
  encode_message_data(0, 0, nullptr, 0, frame);
  EXPECT_EQ(frame, std::vector<uint8_t>({1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(ServerMessages, ServerInfoHasTheSpecsFields) {
  const json info = json::parse(server_info_json("palpate", "s1", {{"robot", "dvrk"}}));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "palpate");
  EXPECT_EQ(info["capabilities"], json::array());
  EXPECT_EQ(info["supportedEncodings"], json({"cdr", "json"}));
  EXPECT_EQ(info["metadata"], json({{"robot", "dvrk"}}));
  EXPECT_EQ(info["sessionId"], "s1");
}

TEST(ServerMessages, AdvertiseListsEveryChannelField) {
  const ChannelSpec spec{"/mtm/pose", "cdr", "geometry_msgs/msg/Pose", "float64 x", "ros2msg"};
  const json message = json::parse(advertise_json({{7, spec}}));
  EXPECT_EQ(message["op"], "advertise");
  ASSERT_EQ(message["channels"].size(), 1u);
  const json& channel = message["channels"][0];
  EXPECT_EQ(channel["id"], 7);
  EXPECT_EQ(channel["topic"], "/mtm/pose");
  EXPECT_EQ(channel["encoding"], "cdr");
  EXPECT_EQ(channel["schemaName"], "geometry_msgs/msg/Pose");
  EXPECT_EQ(channel["schema"], "float64 x");
  EXPECT_EQ(channel["schemaEncoding"], "ros2msg");
}

TEST(ServerMessages, InvalidUtf8InATopicDoesNotThrow) {
  const ChannelSpec spec{"/bad\xff", "json", "x", "{}", "jsonschema"};
  EXPECT_NO_THROW(json::parse(advertise_json({{1, spec}})));
}

TEST(ServerMessages, UnadvertiseAndStatus) {
  EXPECT_EQ(json::parse(unadvertise_json({3, 4})), json({{"op", "unadvertise"}, {"channelIds", {3, 4}}}));
  EXPECT_EQ(json::parse(status_json(StatusLevel::error, "boom")),
            json({{"op", "status"}, {"level", 2}, {"message", "boom"}}));
}

TEST(ClientRequests, SubscribeAndUnsubscribe) {
  auto subscribe = parse_client_text(R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":5},{"id":4294967295,"channelId":1}]})");
  ASSERT_EQ(subscribe.kind, ClientRequest::Kind::subscribe) << subscribe.error;
  EXPECT_EQ(subscribe.subscriptions, (std::vector<std::pair<uint32_t, uint32_t>>{{0, 5}, {4294967295u, 1}}));
  auto unsubscribe = parse_client_text(R"({"op":"unsubscribe","subscriptionIds":[0, 9]})");
  ASSERT_EQ(unsubscribe.kind, ClientRequest::Kind::unsubscribe) << unsubscribe.error;
  EXPECT_EQ(unsubscribe.subscription_ids, (std::vector<uint32_t>{0, 9}));
}

TEST(ClientRequests, MalformedOnesNameWhatWasWrong) {
  const std::pair<const char*, const char*> cases[] = {
      {"not json", "not valid JSON"},
      {"[1,2]", "JSON object"},
      {R"({"subscriptions":[]})", "'op'"},
      {R"({"op":"getParameters"})", "unsupported op 'getParameters'"},
      {R"({"op":"subscribe"})", "'subscriptions' must be an array"},
      {R"({"op":"subscribe","subscriptions":[{"id":1}]})", "missing field 'channelId'"},
      {R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})", "field 'id'"},
      {R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})", "field 'id'"},
      {R"({"op":"subscribe","subscriptions":[{"id":1.5,"channelId":1}]})", "field 'id'"},
      {R"({"op":"unsubscribe","subscriptionIds":["a"]})", "subscription ids must be integers"},
  };
  for (const auto& [text, reason] : cases) {
    const auto request = parse_client_text(text);
    EXPECT_EQ(request.kind, ClientRequest::Kind::invalid) << text;
    EXPECT_NE(request.error.find(reason), std::string::npos) << text << " → " << request.error;
  }
}

TEST(ClientRequests, RefusedBinaryFramesNameTheirOpcode) {
  const uint8_t publish[] = {0x01, 0, 0, 0, 0}, service[] = {0x02}, unknown[] = {0x7f};
  EXPECT_NE(describe_refused_client_binary(publish, 5).find("clientPublish"), std::string::npos);
  EXPECT_NE(describe_refused_client_binary(service, 1).find("services"), std::string::npos);
  EXPECT_NE(describe_refused_client_binary(unknown, 1).find("unknown binary opcode 0x7f"), std::string::npos);
  EXPECT_NE(describe_refused_client_binary(nullptr, 0).find("empty"), std::string::npos);
}

}  // namespace
}  // namespace palpate::view::protocol
