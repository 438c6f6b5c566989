// FoxgloveServer's implementation, shared by foxglove_server.cpp (lifecycle, channels,
// publishing, sending) and client_sessions.cpp (what each connection asks for). Everything
// that touches a connection runs on the one server thread; other threads only reach Fanout
// (publish) or post work to the server thread (add/remove channel, shutdown) or wake it.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#define ASIO_STANDALONE
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "fanout.hpp"
#include "palpate/view/foxglove_server.hpp"

namespace palpate::view {
namespace detail {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
namespace close_code = websocketpp::close::status;

// How soon the server looks again at a client whose send queue was full.
inline constexpr std::chrono::milliseconds kSlowClientRetry{5};
// Control messages (advertise, status) are sent even to a full queue; past this many times
// the data limit the client is not reading at all and is closed.
inline constexpr size_t kHardLimitFactor = 16;
inline constexpr std::chrono::milliseconds kShutdownGrace{1000};
// Close code for a client past max_client_errors, from the private-use range 4000-4999.
// Not 1008 (policy violation): websocketpp treats 1008 as terminal and resets the TCP
// connection right after the close frame, so a client that is still sending loses the
// status messages and the close frame it had not yet read.
inline constexpr close_code::value kCloseTooManyErrors = 4001;

struct Subscription {
  std::shared_ptr<Channel> channel;
  std::shared_ptr<Slot> slot;
};

struct Client {
  WsServer::connection_ptr connection;
  std::string remote;
  std::map<uint32_t, Subscription> subscriptions;  // by the client's subscription id
  uint64_t errors = 0;
  // Counts of the subscriptions it has ended, so that its totals never go down.
  uint64_t sent_before = 0;
  uint64_t dropped_before = 0;
  uint32_t resume_from = 0;  // the subscription id the next flush serves first
  bool closing = false;
};

}  // namespace detail

// This header is private to the two files that implement the server.
using detail::Client;
using detail::Hdl;
using detail::Subscription;
using detail::WsServer;
namespace close_code = websocketpp::close::status;

class FoxgloveServer::Impl {
 public:
  Impl(ServerOptions options, Callbacks callbacks);
  ~Impl();

  int port() const { return port_; }
  uint32_t add_channel(const ChannelSpec& spec);
  void remove_channel(uint32_t channel_id);
  void publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, size_t size);
  bool has_subscribers(uint32_t channel_id) const { return fanout_.has_subscribers(channel_id); }
  ServerStats stats() const;

 private:
  void log(LogLevel level, const std::string& text) const {
    if (callbacks_.on_log) callbacks_.on_log(level, text);
  }
  void run();
  bool validate(Hdl hdl);
  void serve_http(Hdl hdl);
  void on_open(Hdl hdl);
  void on_gone(Hdl hdl);
  void on_message(Hdl hdl, WsServer::message_ptr message);
  void subscribe(Client& client, const protocol::ClientRequest& request);
  void unsubscribe(Client& client, const protocol::ClientRequest& request);
  void drop_subscription(Client& client, std::map<uint32_t, Subscription>::iterator it, std::vector<uint32_t>& now_idle);
  void notify_idle(const std::vector<uint32_t>& channel_ids);
  void send_latched(Client& client, Subscription& subscription);
  void send_text(Client& client, const std::string& text);
  void report_error(Client& client, const std::string& text);
  void close_client(Client& client, close_code::value code, const std::string& reason);
  void wait_for_wake();
  void flush();
  void release_retired_slots();
  void begin_shutdown();
  void finish_shutdown_when_idle(std::chrono::steady_clock::time_point deadline);

  const ServerOptions options_;
  const Callbacks callbacks_;
  const std::string session_id_;
  detail::Fanout fanout_{options_.max_clients};
  // Declared before ws_ and clients_ so that it outlives the connections.
  asio::io_context io_;
  WsServer ws_;
  asio::steady_timer retry_timer_{io_};
  asio::steady_timer shutdown_timer_{io_};
  // publish() wakes the server thread through an eventfd: a write(2) that neither blocks nor
  // allocates, where asio::post from a foreign thread would allocate its handler.
  asio::posix::stream_descriptor wake_{io_};
  int wake_fd_ = -1;  // owned by wake_
  uint64_t wake_count_ = 0;
  bool retry_armed_ = false;
  bool stopping_ = false;
  std::atomic<bool> wake_pending_{false};
  std::atomic<uint64_t> refused_clients_{0};
  // Server thread only, except that stats() reads clients_ under clients_mutex_, which the
  // server thread holds while it changes the map or a client's subscriptions.
  mutable std::mutex clients_mutex_;
  std::map<Hdl, std::shared_ptr<Client>, std::owner_less<Hdl>> clients_;
  std::map<uint32_t, std::shared_ptr<detail::Channel>> advertised_;  // server thread only
  // Detached slots a publisher may still be writing (server thread only; see Fanout::quiescent).
  std::vector<Subscription> retired_;
  std::vector<uint8_t> latch_frame_;  // server thread: a latched frame being re-addressed
  int port_ = 0;
  std::thread thread_;
};


}  // namespace palpate::view
