// FoxgloveServer on websocketpp 0.8.2 over standalone asio: the server thread, channels,
// publish() and the flush that hands each client its newest samples.
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "server_impl.hpp"

namespace palpate::view {

using detail::kShutdownGrace;
using detail::kSlowClientRetry;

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
    // wake_pending_ leaves at most one write unread, so the counter stays far below the
    // limit where a non-blocking write would fail with EAGAIN.
    if (::write(wake_fd_, &one, sizeof one) < 0) wake_pending_.store(false);
  }
}

void FoxgloveServer::Impl::wait_for_wake() {
  wake_.async_read_some(asio::buffer(&wake_count_, sizeof wake_count_), [this](const asio::error_code& ec, size_t) {
    if (ec) {
      if (ec != asio::error::operation_aborted) log(LogLevel::error, "view server wake-up failed: " + ec.message());
      return;  // operation_aborted: shutting down
    }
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


void FoxgloveServer::Impl::flush() {
  // Cleared before the scan: a sample published after this line wakes another flush. The
  // store and the publisher's exchange pair with the slots' seq_cst middle exchange / load
  // (a store-then-load on each side, so nothing weaker than seq_cst would do).
  wake_pending_.store(false);
  bool some_client_full = false;
  for (auto& [hdl, client] : clients_) {
    if (client->closing) continue;
    auto& subscriptions = client->subscriptions;
    // Sends one subscription's frame; false once the client's queue is full. The newest
    // sample then waits in its slot and the next flush starts with it, so that one busy
    // subscription cannot starve the ones after it.
    auto serve = [&](uint32_t id, Subscription& subscription) {
      if (client->connection->get_buffered_amount() >= options_.client_send_buffer_bytes) {
        client->resume_from = id;
        return false;
      }
      const std::vector<uint8_t>* frame = subscription.slot->take();
      if (frame != nullptr &&
          !client->connection->send(frame->data(), frame->size(), websocketpp::frame::opcode::binary)) {
        subscription.slot->sent.fetch_add(1, std::memory_order_relaxed);
      }
      return true;
    };
    const auto start = subscriptions.lower_bound(client->resume_from);
    bool full = false;
    for (auto it = start; it != subscriptions.end() && !full; ++it) full = !serve(it->first, it->second);
    for (auto it = subscriptions.begin(); it != start && !full; ++it) full = !serve(it->first, it->second);
    some_client_full |= full;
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
