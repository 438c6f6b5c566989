// FoxgloveServer's connections: the upgrade check, plain HTTP, the greeting, client
// requests (subscribe, unsubscribe), errors and closing.
#include <fstream>
#include <optional>
#include <sstream>

#include "server_impl.hpp"

namespace palpate::view {

using detail::kCloseTooManyErrors;
using detail::kHardLimitFactor;
namespace http_status = websocketpp::http::status_code;

namespace {

std::optional<std::string> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

}  // namespace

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
  std::vector<Subscription*> latched;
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
        auto added = client.subscriptions.emplace(subscription_id, Subscription{channel->second, slot}).first;
        if (channel->second->latch) latched.push_back(&added->second);
      }
    }
  }
  for (Subscription* subscription : latched) send_latched(client, *subscription);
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

void FoxgloveServer::Impl::send_latched(Client& client, Subscription& subscription) {
  const std::vector<uint8_t>* latest = subscription.channel->latch->latest();
  if (latest == nullptr || client.closing) return;
  // The same bounds as every other send: a client that never reads but keeps subscribing to
  // a latched channel must not queue copy after copy of a scene.
  const size_t buffered = client.connection->get_buffered_amount();
  if (buffered > kHardLimitFactor * options_.client_send_buffer_bytes) {
    close_client(client, close_code::policy_violation, "client does not read");
    return;
  }
  if (buffered > options_.client_send_buffer_bytes) {
    subscription.slot->dropped.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  // The latch's frame carries subscription id 0; this subscriber's id goes in bytes 1..4.
  latch_frame_ = *latest;
  const uint32_t id = subscription.slot->subscription_id();
  for (int i = 0; i < 4; ++i) latch_frame_[1 + i] = static_cast<uint8_t>(id >> (8 * i));
  if (!client.connection->send(latch_frame_.data(), latch_frame_.size(), websocketpp::frame::opcode::binary)) {
    subscription.slot->sent.fetch_add(1, std::memory_order_relaxed);
  }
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


}  // namespace palpate::view
