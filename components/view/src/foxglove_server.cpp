// FoxgloveServer on websocketpp 0.8.2 over standalone asio. Everything that touches a
// connection runs on the one server thread; other threads only reach Fanout (publish) or
// post work to the server thread (add/remove channel, wake-ups, shutdown).
#include "palpate/view/foxglove_server.hpp"

#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#define ASIO_STANDALONE
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "fanout.hpp"

namespace palpate::view {
namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
namespace close_code = websocketpp::close::status;
namespace http_status = websocketpp::http::status_code;

// How soon the server looks again at a client whose send queue was full.
constexpr std::chrono::milliseconds kSlowClientRetry{5};
// Control messages (advertise, status) are sent even to a full queue; past this many times
// the data limit the client is not reading at all and is closed.
constexpr size_t kHardLimitFactor = 16;
constexpr std::chrono::milliseconds kShutdownGrace{1000};
// Close code for a client past max_client_errors, from the private-use range 4000-4999.
// Not 1008 (policy violation): websocketpp treats 1008 as terminal and resets the TCP
// connection right after the close frame, so a client that is still sending loses the
// status messages and the close frame it had not yet read.
constexpr close_code::value kCloseTooManyErrors = 4001;

struct Subscription {
  std::shared_ptr<detail::Channel> channel;
  std::shared_ptr<detail::Slot> slot;
};

struct Client {
  WsServer::connection_ptr connection;
  std::string remote;
  std::map<uint32_t, Subscription> subscriptions;  // by the client's subscription id
  uint64_t errors = 0;
  // Counts of the subscriptions it has ended, so that its totals never go down.
  uint64_t sent_before = 0;
  uint64_t dropped_before = 0;
  bool closing = false;
};

std::optional<std::string> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

}  // namespace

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
  int port_ = 0;
  std::thread thread_;
};

FoxgloveServer::Impl::Impl(ServerOptions options, Callbacks callbacks)
    : options_(std::move(options)),
      callbacks_(std::move(callbacks)),
      session_id_(std::to_string(std::chrono::system_clock::now().time_since_epoch().count())) {
  // websocketpp's own loggers write to stdout/stderr; this server reports through on_log.
  ws_.clear_access_channels(websocketpp::log::alevel::all);
  ws_.clear_error_channels(websocketpp::log::elevel::all);
  ws_.init_asio(&io_);
  ws_.set_reuse_addr(true);
  ws_.set_listen_backlog(64);
  ws_.set_max_message_size(options_.max_incoming_message_bytes);
  ws_.set_max_http_body_size(options_.max_incoming_message_bytes);
  ws_.set_open_handshake_timeout(5000);
  ws_.set_close_handshake_timeout(2000);
  // A live view wants each frame on the wire now, not coalesced by Nagle.
  ws_.set_socket_init_handler([](Hdl, asio::ip::tcp::socket& socket) {
    asio::error_code ignored;
    socket.set_option(asio::ip::tcp::no_delay(true), ignored);
  });
  ws_.set_validate_handler([this](Hdl hdl) { return validate(hdl); });
  ws_.set_http_handler([this](Hdl hdl) { serve_http(hdl); });
  ws_.set_open_handler([this](Hdl hdl) { on_open(hdl); });
  ws_.set_close_handler([this](Hdl hdl) { on_gone(hdl); });
  ws_.set_fail_handler([this](Hdl hdl) { on_gone(hdl); });
  ws_.set_message_handler([this](Hdl hdl, WsServer::message_ptr message) { on_message(hdl, message); });

  const std::string where = options_.address + ":" + std::to_string(options_.port);
  asio::error_code ec;
  const asio::ip::address address = asio::ip::make_address(options_.address, ec);
  if (ec) throw std::runtime_error("palpate view server: '" + options_.address + "' is not a numeric IP address");
  if (options_.port < 0 || options_.port > 65535) throw std::runtime_error("palpate view server: bad port in " + where);
  ws_.listen(asio::ip::tcp::endpoint(address, static_cast<uint16_t>(options_.port)), ec);
  if (!ec) ws_.start_accept(ec);
  if (ec) throw std::runtime_error("palpate view server: cannot listen on " + where + ": " + ec.message());
  port_ = ws_.get_local_endpoint(ec).port();
  if (ec) throw std::runtime_error("palpate view server: no local endpoint for " + where + ": " + ec.message());
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw std::runtime_error(std::string("palpate view server: eventfd: ") + std::strerror(errno));
  wake_.assign(wake_fd_);
  wait_for_wake();
  thread_ = std::thread([this] { run(); });
}

FoxgloveServer::Impl::~Impl() {
  asio::post(io_, [this] { begin_shutdown(); });
  thread_.join();
}

void FoxgloveServer::Impl::run() {
  if (options_.thread_nice != 0) {
    // Linux nice values are per thread: this lowers only the server thread.
    const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
    errno = 0;
    const int current = ::getpriority(PRIO_PROCESS, tid);
    if ((current == -1 && errno != 0) || ::setpriority(PRIO_PROCESS, tid, current + options_.thread_nice) != 0) {
      log(LogLevel::warning, std::string("cannot nice the view server thread: ") + std::strerror(errno));
    }
  }
  for (;;) {
    try {
      io_.run();
      return;
    } catch (const std::exception& e) {
      // One bad connection or callback must not end the server for every client.
      log(LogLevel::error, std::string("view server thread: ") + e.what());
    }
  }
}

uint32_t FoxgloveServer::Impl::add_channel(const ChannelSpec& spec) {
  auto channel = fanout_.add(spec);
  asio::post(io_, [this, channel] {
    advertised_[channel->id] = channel;
    const std::string message = protocol::advertise_json({{channel->id, channel->spec}});
    for (auto& [hdl, client] : clients_) send_text(*client, message);
  });
  return channel->id;
}

void FoxgloveServer::Impl::remove_channel(uint32_t channel_id) {
  auto channel = fanout_.remove(channel_id);
  if (!channel) return;
  asio::post(io_, [this, channel] {
    advertised_.erase(channel->id);
    std::vector<uint32_t> ignored;  // removed by the owner: no on_last_unsubscriber
    const std::string message = protocol::unadvertise_json({channel->id});
    for (auto& [hdl, client] : clients_) {
      {
        std::lock_guard lock(clients_mutex_);
        for (auto it = client->subscriptions.begin(); it != client->subscriptions.end();) {
          auto next = std::next(it);
          if (it->second.channel == channel) drop_subscription(*client, it, ignored);
          it = next;
        }
      }
      send_text(*client, message);
    }
    flush();
  });
}

void FoxgloveServer::Impl::publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, size_t size) {
  if (!fanout_.publish(channel_id, timestamp_ns, data, size)) return;
  // One wake-up per flush, however many samples arrive before it runs.
  if (!wake_pending_.exchange(true)) {
    const uint64_t one = 1;
    // Cannot fail short of a closed descriptor: the eventfd counter saturates at 2^64 - 2.
    if (::write(wake_fd_, &one, sizeof one) < 0) wake_pending_.store(false);
  }
}

void FoxgloveServer::Impl::wait_for_wake() {
  wake_.async_read_some(asio::buffer(&wake_count_, sizeof wake_count_), [this](const asio::error_code& ec, size_t) {
    if (ec) return;  // cancelled: shutting down
    flush();
    wait_for_wake();
  });
}

ServerStats FoxgloveServer::Impl::stats() const {
  ServerStats stats;
  stats.channels = fanout_.channels();
  stats.refused_clients = refused_clients_.load();
  std::lock_guard lock(clients_mutex_);
  for (const auto& [hdl, client] : clients_) {
    ClientStats entry;
    entry.remote = client->remote;
    entry.subscriptions = client->subscriptions.size();
    entry.errors = client->errors;
    entry.sent_messages = client->sent_before;
    entry.dropped_messages = client->dropped_before;
    for (const auto& [id, subscription] : client->subscriptions) {
      entry.sent_messages += subscription.slot->sent.load(std::memory_order_relaxed);
      entry.dropped_messages += subscription.slot->dropped.load(std::memory_order_relaxed);
    }
    stats.clients.push_back(std::move(entry));
  }
  return stats;
}

bool FoxgloveServer::Impl::validate(Hdl hdl) {
  auto connection = ws_.get_con_from_hdl(hdl);
  for (const std::string& offered : connection->get_requested_subprotocols()) {
    if (offered == kFoxgloveSubprotocol) {
      connection->select_subprotocol(kFoxgloveSubprotocol);
      return true;
    }
  }
  connection->set_status(http_status::bad_request);
  connection->set_body(std::string("this server speaks the WebSocket subprotocol ") + kFoxgloveSubprotocol + " only\n");
  log(LogLevel::info, "refused a WebSocket upgrade without " + std::string(kFoxgloveSubprotocol) + " from " +
                          connection->get_remote_endpoint());
  return false;
}

void FoxgloveServer::Impl::serve_http(Hdl hdl) {
  auto connection = ws_.get_con_from_hdl(hdl);
  const std::string& method = connection->get_request().get_method();
  if (method != "GET" && method != "HEAD") {
    connection->set_status(http_status::method_not_allowed);
    connection->append_header("Allow", "GET, HEAD");
    return;
  }
  const auto file = resolve_http_file(options_.http_mounts, connection->get_resource());
  const auto body = file ? read_file(*file) : std::nullopt;
  if (!body) {
    connection->set_status(http_status::not_found);
    connection->append_header("Content-Type", "text/plain; charset=utf-8");
    connection->set_body("not found\n");
    return;
  }
  connection->set_status(http_status::ok);
  connection->append_header("Content-Type", content_type_for(*file));
  // The page and scripts change with the checkout; a stale cached copy would mislead.
  connection->append_header("Cache-Control", "no-cache");
  if (method == "GET") connection->set_body(*body);
}

void FoxgloveServer::Impl::on_open(Hdl hdl) {
  auto connection = ws_.get_con_from_hdl(hdl);
  asio::error_code ignored;
  if (stopping_) {
    connection->close(close_code::going_away, "server shutting down", ignored);
    return;
  }
  if (clients_.size() >= options_.max_clients) {
    refused_clients_.fetch_add(1);
    connection->close(close_code::try_again_later,
                      "too many clients (limit " + std::to_string(options_.max_clients) + ")", ignored);
    log(LogLevel::warning, "refused client " + connection->get_remote_endpoint() + ": too many clients");
    return;
  }
  auto client = std::make_shared<Client>();
  client->connection = connection;
  client->remote = connection->get_remote_endpoint();
  {
    std::lock_guard lock(clients_mutex_);
    clients_.emplace(hdl, client);
  }
  log(LogLevel::info, "client " + client->remote + " connected");
  send_text(*client, protocol::server_info_json(options_.name, session_id_, options_.metadata));
  if (!advertised_.empty()) {
    std::vector<std::pair<uint32_t, ChannelSpec>> channels;
    for (const auto& [id, channel] : advertised_) channels.emplace_back(id, channel->spec);
    send_text(*client, protocol::advertise_json(channels));
  }
}

void FoxgloveServer::Impl::on_gone(Hdl hdl) {
  auto it = clients_.find(hdl);
  if (it == clients_.end()) return;  // refused, or never opened
  std::shared_ptr<Client> client = it->second;
  std::vector<uint32_t> now_idle;
  {
    std::lock_guard lock(clients_mutex_);
    for (auto sub = client->subscriptions.begin(); sub != client->subscriptions.end();) {
      auto next = std::next(sub);
      drop_subscription(*client, sub, now_idle);
      sub = next;
    }
    clients_.erase(it);
  }
  log(LogLevel::info, "client " + client->remote + " disconnected");
  flush();
  notify_idle(now_idle);
}

void FoxgloveServer::Impl::on_message(Hdl hdl, WsServer::message_ptr message) {
  auto it = clients_.find(hdl);
  if (it == clients_.end() || it->second->closing) return;
  const std::shared_ptr<Client> held = it->second;  // alive even if a handler below erases it
  Client& client = *held;
  const std::string& payload = message->get_payload();
  if (message->get_opcode() != websocketpp::frame::opcode::text) {
    report_error(client, protocol::describe_refused_client_binary(reinterpret_cast<const uint8_t*>(payload.data()),
                                                                   payload.size()));
    return;
  }
  const protocol::ClientRequest request = protocol::parse_client_text(payload);
  switch (request.kind) {
    case protocol::ClientRequest::Kind::subscribe: subscribe(client, request); break;
    case protocol::ClientRequest::Kind::unsubscribe: unsubscribe(client, request); break;
    case protocol::ClientRequest::Kind::invalid: report_error(client, request.error); break;
  }
}

void FoxgloveServer::Impl::subscribe(Client& client, const protocol::ClientRequest& request) {
  std::string errors;
  std::vector<uint32_t> now_busy;
  {
    std::lock_guard lock(clients_mutex_);
    for (const auto& [subscription_id, channel_id] : request.subscriptions) {
      const std::string which = "subscription " + std::to_string(subscription_id) + ": ";
      auto channel = advertised_.find(channel_id);
      bool channel_taken = false;
      for (const auto& [id, existing] : client.subscriptions) channel_taken |= existing.channel->id == channel_id;
      if (client.subscriptions.count(subscription_id) != 0) {
        errors += which + "id already in use; ";
      } else if (channel == advertised_.end()) {
        errors += which + "unknown channel " + std::to_string(channel_id) + "; ";
      } else if (channel_taken) {
        errors += which + "channel " + std::to_string(channel_id) + " already subscribed by this client; ";
      } else {
        auto slot = std::make_shared<detail::Slot>(subscription_id);
        if (!detail::Fanout::attach(*channel->second, slot.get())) {
          errors += which + "channel " + std::to_string(channel_id) + " has no free subscription slot; ";
          continue;
        }
        if (channel->second->subscriber_count.load() == 1) now_busy.push_back(channel_id);
        client.subscriptions.emplace(subscription_id, Subscription{channel->second, slot});
      }
    }
  }
  if (!errors.empty()) report_error(client, "subscribe: " + errors.substr(0, errors.size() - 2));
  if (callbacks_.on_first_subscriber) {
    for (uint32_t channel_id : now_busy) callbacks_.on_first_subscriber(channel_id);
  }
}

void FoxgloveServer::Impl::unsubscribe(Client& client, const protocol::ClientRequest& request) {
  std::string errors;
  std::vector<uint32_t> now_idle;
  {
    std::lock_guard lock(clients_mutex_);
    for (uint32_t subscription_id : request.subscription_ids) {
      auto it = client.subscriptions.find(subscription_id);
      if (it == client.subscriptions.end()) {
        errors += std::to_string(subscription_id) + ", ";
      } else {
        drop_subscription(client, it, now_idle);
      }
    }
  }
  if (!errors.empty()) report_error(client, "unsubscribe: unknown subscription id " + errors.substr(0, errors.size() - 2));
  flush();
  notify_idle(now_idle);
}

// Called with clients_mutex_ held.
void FoxgloveServer::Impl::drop_subscription(Client& client, std::map<uint32_t, Subscription>::iterator it,
                                             std::vector<uint32_t>& now_idle) {
  detail::Channel& channel = *it->second.channel;
  detail::Fanout::detach(channel, it->second.slot.get());
  if (channel.subscriber_count.load() == 0 && advertised_.count(channel.id) != 0) now_idle.push_back(channel.id);
  client.sent_before += it->second.slot->sent.load(std::memory_order_relaxed);
  client.dropped_before += it->second.slot->dropped.load(std::memory_order_relaxed);
  retired_.push_back(std::move(it->second));
  client.subscriptions.erase(it);
}

void FoxgloveServer::Impl::release_retired_slots() {
  retired_.erase(std::remove_if(retired_.begin(), retired_.end(),
                                [](const Subscription& s) { return detail::Fanout::quiescent(*s.channel); }),
                 retired_.end());
}

void FoxgloveServer::Impl::notify_idle(const std::vector<uint32_t>& channel_ids) {
  if (!callbacks_.on_last_unsubscriber) return;
  for (uint32_t channel_id : channel_ids) callbacks_.on_last_unsubscriber(channel_id);
}

void FoxgloveServer::Impl::send_text(Client& client, const std::string& text) {
  if (client.closing) return;
  if (client.connection->get_buffered_amount() > kHardLimitFactor * options_.client_send_buffer_bytes) {
    close_client(client, close_code::policy_violation, "client does not read");
    return;
  }
  client.connection->send(text, websocketpp::frame::opcode::text);
}

void FoxgloveServer::Impl::report_error(Client& client, const std::string& text) {
  {
    std::lock_guard lock(clients_mutex_);
    ++client.errors;
  }
  log(LogLevel::warning, "client " + client.remote + ": " + text);
  send_text(client, protocol::status_json(protocol::StatusLevel::error, text));
  if (client.errors >= options_.max_client_errors) {
    close_client(client, kCloseTooManyErrors, "too many protocol errors");
  }
}

void FoxgloveServer::Impl::close_client(Client& client, close_code::value code, const std::string& reason) {
  if (client.closing) return;
  client.closing = true;
  log(LogLevel::warning, "closing client " + client.remote + ": " + reason);
  asio::error_code ignored;
  client.connection->close(code, reason, ignored);
}

void FoxgloveServer::Impl::flush() {
  // Cleared before the scan: a sample published after this line wakes another flush. The
  // store and the publisher's exchange pair with the slots' seq_cst middle exchange / load
  // (a store-then-load on each side, so nothing weaker than seq_cst would do).
  wake_pending_.store(false);
  bool some_client_full = false;
  for (auto& [hdl, client] : clients_) {
    if (client->closing) continue;
    for (auto& [id, subscription] : client->subscriptions) {
      if (client->connection->get_buffered_amount() >= options_.client_send_buffer_bytes) {
        // Left in its slot: a newer sample replaces it until the client catches up.
        some_client_full = true;
        break;
      }
      const std::vector<uint8_t>* frame = subscription.slot->take();
      if (frame == nullptr) continue;
      if (!client->connection->send(frame->data(), frame->size(), websocketpp::frame::opcode::binary)) {
        subscription.slot->sent.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }
  release_retired_slots();
  if ((some_client_full || !retired_.empty()) && !retry_armed_ && !stopping_) {
    retry_armed_ = true;
    retry_timer_.expires_after(kSlowClientRetry);
    retry_timer_.async_wait([this](const asio::error_code& ec) {
      retry_armed_ = false;
      if (!ec) flush();
    });
  }
}

void FoxgloveServer::Impl::begin_shutdown() {
  stopping_ = true;
  asio::error_code ignored;
  ws_.stop_listening(ignored);
  retry_timer_.cancel();
  wake_.cancel(ignored);
  for (auto& [hdl, client] : clients_) close_client(*client, close_code::going_away, "server shutting down");
  finish_shutdown_when_idle(std::chrono::steady_clock::now() + kShutdownGrace);
}

void FoxgloveServer::Impl::finish_shutdown_when_idle(std::chrono::steady_clock::time_point deadline) {
  if (clients_.empty() || std::chrono::steady_clock::now() >= deadline) {
    io_.stop();
    return;
  }
  shutdown_timer_.expires_after(std::chrono::milliseconds(10));
  shutdown_timer_.async_wait([this, deadline](const asio::error_code&) { finish_shutdown_when_idle(deadline); });
}

FoxgloveServer::FoxgloveServer(ServerOptions options, Callbacks callbacks)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(callbacks))) {}
FoxgloveServer::~FoxgloveServer() = default;
int FoxgloveServer::port() const { return impl_->port(); }
uint32_t FoxgloveServer::add_channel(const ChannelSpec& spec) { return impl_->add_channel(spec); }
void FoxgloveServer::remove_channel(uint32_t channel_id) { impl_->remove_channel(channel_id); }
void FoxgloveServer::publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, size_t size) {
  impl_->publish(channel_id, timestamp_ns, data, size);
}
bool FoxgloveServer::has_subscribers(uint32_t channel_id) const { return impl_->has_subscribers(channel_id); }
ServerStats FoxgloveServer::stats() const { return impl_->stats(); }

}  // namespace palpate::view
