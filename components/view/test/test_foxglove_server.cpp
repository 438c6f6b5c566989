// FoxgloveServer end to end with a websocketpp client in the test: frames as the spec lays
// them out, callbacks on the server thread, publish() without allocation, bind errors.
// (tests/checkers/foxglove_ws_check.mjs covers the same server with Foxglove's own client.)
#include "palpate/view/foxglove_server.hpp"

#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#define ASIO_STANDALONE
#include <nlohmann/json.hpp>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include "alloc_counter.hpp"

namespace palpate::view {
namespace {

using namespace std::chrono_literals;
using WsClient = websocketpp::client<websocketpp::config::asio_client>;

class TestClient {
 public:
  explicit TestClient(int port) {
    client_.clear_access_channels(websocketpp::log::alevel::all);
    client_.clear_error_channels(websocketpp::log::elevel::all);
    client_.init_asio(&io_);
    client_.set_message_handler([this](websocketpp::connection_hdl, WsClient::message_ptr message) {
      std::lock_guard lock(mutex_);
      auto& list = message->get_opcode() == websocketpp::frame::opcode::text ? texts_ : binaries_;
      list.push_back(message->get_payload());
      changed_.notify_all();
    });
    asio::error_code ec;
    auto connection = client_.get_connection("ws://127.0.0.1:" + std::to_string(port) + "/", ec);
    if (ec) throw std::runtime_error(ec.message());
    connection->add_subprotocol(kFoxgloveSubprotocol);
    hdl_ = connection->get_handle();
    client_.connect(connection);
    thread_ = std::thread([this] { io_.run(); });
  }
  ~TestClient() {
    asio::post(io_, [this] {
      asio::error_code ignored;
      client_.close(hdl_, websocketpp::close::status::normal, "", ignored);
    });
    std::this_thread::sleep_for(50ms);
    io_.stop();
    thread_.join();
  }
  void send(const std::string& text) {
    asio::post(io_, [this, text] {
      asio::error_code ignored;
      client_.send(hdl_, text, websocketpp::frame::opcode::text, ignored);
    });
  }
  template <typename Predicate>
  bool wait(Predicate done) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, 5s, [&] { return done(texts_, binaries_); });
  }

 private:
  asio::io_context io_;
  WsClient client_;
  websocketpp::connection_hdl hdl_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::string> texts_, binaries_;
};

using Messages = std::vector<std::string>;

ServerOptions ephemeral() {
  ServerOptions options;
  options.port = 0;
  return options;
}

std::string expected_frame(uint32_t subscription_id, uint64_t stamp_ns, const std::string& payload) {
  std::string frame(1, '\x01');
  for (int i = 0; i < 4; ++i) frame.push_back(static_cast<char>(subscription_id >> (8 * i)));
  for (int i = 0; i < 8; ++i) frame.push_back(static_cast<char>(stamp_ns >> (8 * i)));
  return frame + payload;
}

TEST(FoxgloveServer, SendsSubscribedSamplesAndCallsBackOnTheServerThread) {
  std::mutex events_mutex;
  std::vector<std::pair<std::string, uint32_t>> events;
  std::thread::id callback_thread;
  Callbacks callbacks;
  callbacks.on_first_subscriber = [&](uint32_t id) {
    std::lock_guard lock(events_mutex);
    events.emplace_back("first", id);
    callback_thread = std::this_thread::get_id();
  };
  callbacks.on_last_unsubscriber = [&](uint32_t id) {
    std::lock_guard lock(events_mutex);
    events.emplace_back("last", id);
  };
  FoxgloveServer server(ephemeral(), callbacks);
  const uint32_t channel = server.add_channel({"/point", "cdr", "test/msg/P", "float64 x\n", "ros2msg"});
  TestClient client(server.port());
  ASSERT_TRUE(client.wait([](const Messages& texts, const Messages&) { return texts.size() >= 2; }));
  client.send(R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":)" + std::to_string(channel) + "}]}");
  for (int i = 0; i < 500 && !server.has_subscribers(channel); ++i) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(server.has_subscribers(channel));

  const std::string payload("\x00\x01\x00\x00\x01\x02\x03\x04\x05\x06\x07\x08", 12);
  server.publish(channel, 0x0102030405060708ull, reinterpret_cast<const uint8_t*>(payload.data()), payload.size());
  ASSERT_TRUE(client.wait([](const Messages&, const Messages& binaries) { return !binaries.empty(); }));
  client.wait([&](const Messages&, const Messages& binaries) {
    EXPECT_EQ(binaries.front(), expected_frame(7, 0x0102030405060708ull, payload));
    return true;
  });

  // Steady state: the slot and the server's buffer fit the sample, the wake-up is a write(2).
  for (uint64_t n = 0; n < 10; ++n) server.publish(channel, n, reinterpret_cast<const uint8_t*>(payload.data()), payload.size());
  size_t allocations = 0;
  {
    palpate::test::CountAllocations counting;
    for (uint64_t n = 100; n <= 1000; ++n) {
      server.publish(channel, n, reinterpret_cast<const uint8_t*>(payload.data()), payload.size());
    }
    allocations = counting.count();
  }
  EXPECT_EQ(allocations, 0u) << "publish() allocated";
  // Whatever was dropped on the way, the newest sample arrives.
  EXPECT_TRUE(client.wait([&](const Messages&, const Messages& binaries) {
    return binaries.back() == expected_frame(7, 1000, payload);
  }));

  client.send(R"({"op":"unsubscribe","subscriptionIds":[7]})");
  for (int i = 0; i < 500 && server.has_subscribers(channel); ++i) std::this_thread::sleep_for(10ms);
  EXPECT_FALSE(server.has_subscribers(channel));
  std::this_thread::sleep_for(50ms);
  std::lock_guard lock(events_mutex);
  EXPECT_EQ(events, (std::vector<std::pair<std::string, uint32_t>>{{"first", channel}, {"last", channel}}));
  EXPECT_NE(callback_thread, std::this_thread::get_id());
}

TEST(FoxgloveServer, GreetsWithServerInfoThenAdvertise) {
  ServerOptions options = ephemeral();
  options.name = "greeter";
  FoxgloveServer server(options);
  const uint32_t channel = server.add_channel({"/state", "json", "test/State", R"({"type":"object"})", "jsonschema"});
  TestClient client(server.port());
  ASSERT_TRUE(client.wait([](const Messages& texts, const Messages&) { return texts.size() >= 2; }));
  client.wait([&](const Messages& texts, const Messages&) {
    const auto info = nlohmann::json::parse(texts[0]);
    EXPECT_EQ(info["op"], "serverInfo");
    EXPECT_EQ(info["name"], "greeter");
    const auto advertise = nlohmann::json::parse(texts[1]);
    EXPECT_EQ(advertise["op"], "advertise");
    EXPECT_EQ(advertise["channels"][0]["id"], channel);
    EXPECT_EQ(advertise["channels"][0]["topic"], "/state");
    return true;
  });
  const ServerStats stats = server.stats();
  ASSERT_EQ(stats.clients.size(), 1u);
  EXPECT_EQ(stats.channels.size(), 1u);
}

TEST(FoxgloveServer, BindFailuresNameTheAddressAndPort) {
  FoxgloveServer first(ephemeral());
  ServerOptions same = ephemeral();
  same.port = first.port();
  try {
    FoxgloveServer second(same);
    ADD_FAILURE() << "a second server bound port " << same.port;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(same.port)), std::string::npos) << e.what();
  }
  ServerOptions named = ephemeral();
  named.address = "localhost";
  EXPECT_THROW(FoxgloveServer{named}, std::runtime_error);
}

}  // namespace
}  // namespace palpate::view
