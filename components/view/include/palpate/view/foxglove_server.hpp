// FoxgloveServer: the live view's server core. A Foxglove WebSocket protocol v1 server
// (foxglove_protocol.hpp) plus static files over plain HTTP (http_files.hpp), on one port.
// No DDS: the owner (palpate_view) adds channels, publishes samples and learns through
// callbacks when a channel gains its first or loses its last subscriber.
//
// Inputs:  add_channel / remove_channel (any thread, rare), publish (any thread, up to
//          ~1 kHz per channel on ~15 channels).
// Outputs: per WebSocket client: serverInfo, advertise / unadvertise, status (errors),
//          Message Data frames for its subscriptions; HTTP GET files from the mounts.
// Threads: one server thread (asio + websocketpp), niced to options.thread_nice so the
//          haptic loop elsewhere on the machine is never slowed by it.
//
// publish() never blocks on a client, nor on the server thread: it writes the sample into
// one latest-value mailbox per subscription (a triple buffer; src/fanout.hpp) and wakes the
// server thread with an eventfd write. The only locks it takes are shared with other
// publishers of the same channel and with add_channel / remove_channel. Each mailbox holds
// only the newest unsent sample: a slow client gets the newest sample of each subscription
// (drop to newest) and the overwritten ones are counted as dropped. The server hands a
// client new data only while websocketpp holds less than options.client_send_buffer_bytes
// queued for it, so memory per client is bounded (three sample buffers per subscription
// plus that queue). Once the buffers are as large as the samples, publish() does not
// allocate. Cost: a few µs per call with a subscriber (the copy of the sample), less without.
//
// Misbehaving clients get a status message (level 2, error) naming what was wrong: bad
// JSON, unknown or unsupported op, subscribe to an unknown channel, duplicate subscription
// id, unsubscribe of an unknown subscription id, any client binary frame (no clientPublish
// or services capability is offered). After options.max_client_errors such errors the
// connection is closed with code 4001 (private use: with 1008 websocketpp would reset the
// connection before the client has read why). Frame-level garbage makes websocketpp close
// it at once. A client whose queue passes 16 × client_send_buffer_bytes (it does not even
// read control messages) is closed with 1008. Connections beyond options.max_clients are
// closed (1013, try again later) with a reason; WebSocket upgrades that do not offer
// "foxglove.websocket.v1" are refused with HTTP 400.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "palpate/view/foxglove_protocol.hpp"
#include "palpate/view/http_files.hpp"

namespace palpate::view {

struct ServerOptions {
  std::string address = "127.0.0.1";  // numeric IPv4 or IPv6 address to listen on
  int port = 8765;                    // 0: an ephemeral port; port() tells which
  std::string name = "palpate";       // serverInfo name
  std::map<std::string, std::string> metadata;  // serverInfo metadata
  std::vector<HttpMount> http_mounts;  // e.g. {{"/", ".../share/palpate/view"}, {"/three", "/usr/share/javascript/three"}}
  size_t max_clients = 16;             // concurrent WebSocket clients
  size_t max_client_errors = 16;       // protocol errors before a client is closed
  size_t client_send_buffer_bytes = 1 << 20;  // data queued per client before it counts as slow
  size_t max_incoming_message_bytes = 1 << 16;  // clients only send small JSON requests
  int thread_nice = 10;                // nice increment of the server thread (0: leave it)
};

struct ClientStats {
  std::string remote;            // "address:port" of the peer
  size_t subscriptions = 0;
  uint64_t sent_messages = 0;    // Message Data frames handed to the socket
  uint64_t dropped_messages = 0;  // samples overwritten by a newer one before they were sent
  uint64_t errors = 0;           // status errors sent to it
};

struct ServerStats {
  std::vector<ClientStats> clients;
  std::vector<std::pair<uint32_t, ChannelSpec>> channels;  // currently added, by id
  uint64_t refused_clients = 0;  // closed for max_clients
};

enum class LogLevel { debug, info, warning, error };

// All callbacks run on the server thread, never inside publish() and never while the server
// holds a lock, so they may call any FoxgloveServer method. They must return quickly: the
// server thread serves every client. on_first_subscriber / on_last_unsubscriber bracket the
// time a channel has at least one subscription; a channel removed while subscribed gets no
// on_last_unsubscriber. Because add/remove race with clients' subscribe requests, the owner
// should ignore ids it has already removed.
struct Callbacks {
  std::function<void(uint32_t channel_id)> on_first_subscriber;
  std::function<void(uint32_t channel_id)> on_last_unsubscriber;
  std::function<void(LogLevel, const std::string&)> on_log;  // none: silent
};

class FoxgloveServer {
 public:
  // Binds and starts the server thread. Throws std::runtime_error naming address and port
  // if the address is not numeric or cannot be bound (e.g. port in use).
  explicit FoxgloveServer(ServerOptions options, Callbacks callbacks = {});
  // Closes all connections (1001, going away; at most ~1 s for their close handshakes),
  // stops and joins the server thread. No other method may run concurrently with it.
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  int port() const;  // the bound port (the ephemeral one when options.port == 0)

  // Any thread. Ids start at 1 and are never reused. Every client is sent advertise /
  // unadvertise; remove_channel ends its subscriptions.
  uint32_t add_channel(const ChannelSpec& spec);
  void remove_channel(uint32_t channel_id);

  // Any thread, never blocks on a client. Unknown (or removed) channel ids are ignored.
  // data: for cdr the whole serialized sample including its encapsulation header.
  void publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, size_t size);
  bool has_subscribers(uint32_t channel_id) const;

  ServerStats stats() const;  // any thread; a consistent-enough snapshot for monitoring

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace palpate::view
