// palpate_netem: delay, jitter, duplication and reordering of a host's incoming IPv4 packets,
// in user space, for the impaired-network tests (tools/hosts.py). These machines' kernel has no
// netem qdisc ("Specified qdisc kind is unknown"), nor nftables' queue or dup statements; an
// iptables NFQUEUE rule does work, so packets are handed to this program, held, and given back
// (NF_ACCEPT) when their time comes. Loss needs no program: nftables drops at random.
//
// usage: palpate_netem --queue N [--delay-ms D] [--jitter-ms J] [--duplicate-pct P]
//                      [--reorder-pct P] [--reorder-ms X] [--seed S] [--mark M] [--rt-priority P]
//
//   delay      each packet is held D ± J ms (uniform in [D−J, D+J], never below 0). As with
//              netem, a jitter larger than the packets' spacing reorders them.
//   duplicate  P % of the unfragmented UDP datagrams are delivered a second time, right after
//              the original is let go: sent again to their destination (this host, or a
//              multicast group with TTL 0, so only this host's members get it) from a socket
//              marked M, which the iptables rule must skip. The copy comes from another source
//              port: DDS readers do not look at it.
//   reorder    P % of the packets are held X ms more, so that the ones after them overtake.
//   rt-priority  SCHED_FIFO priority of this program (default 30; 0: none) and mlockall: it
//              stands for the network, so the loop's processes must not delay the packets it
//              holds (at normal priority on 2 cores its own scheduling added tens of ms).
//
// Runs in the namespace whose iptables rule feeds queue N (`ip netns exec NS palpate_netem …`),
// a PREROUTING rule on the link's incoming side (tools/hosts.py).
// On SIGINT/SIGTERM every held packet is released at once (a packet whose verdict never comes
// is dropped when the queue closes), and the counts are printed as one JSON line on stdout.
// The libc socket headers first: linux/netfilter.h would define in_addr & co. itself.
#include <arpa/inet.h>
#include <netinet/ip.h>
#include <netinet/udp.h>

#include <libnetfilter_queue/libnetfilter_queue.h>
#include <linux/netfilter.h>
#include <poll.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <queue>
#include <random>
#include <string>
#include <vector>

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

struct Options {
  int queue = -1;
  double delay_ms = 0, jitter_ms = 0, duplicate_pct = 0, reorder_pct = 0, reorder_ms = 2;
  unsigned seed = 1;
  unsigned mark = 7;
  int rt_priority = 30;
};

struct Held {
  int64_t release_ns;
  uint32_t id;
  std::shared_ptr<std::vector<unsigned char>> copy;  // sent when the original is released
  bool operator>(const Held& o) const { return release_ns > o.release_ns; }
};

struct State {
  Options opt;
  std::mt19937_64 rng;
  std::uniform_real_distribution<double> unit{0.0, 1.0};
  std::priority_queue<Held, std::vector<Held>, std::greater<Held>> held;
  nfq_q_handle* qh = nullptr;
  int dup_fd = -1;
  uint64_t packets = 0, duplicated = 0, reordered = 0, dup_failed = 0, max_held = 0;
};

// Sends a copy of the UDP datagram in `pkt` (an IPv4 packet as the queue hands it over: not yet
// fragmented) to the same destination address and port.
void send_copy(State& s, const unsigned char* pkt, int len) {
  if (len < int(sizeof(iphdr))) return;
  const auto* ip = reinterpret_cast<const iphdr*>(pkt);
  const int ihl = ip->ihl * 4;
  if (ip->protocol != IPPROTO_UDP || len < ihl + int(sizeof(udphdr))) return;
  if (ntohs(ip->frag_off) & (IP_MF | IP_OFFMASK)) return;  // a fragment: no whole datagram to copy
  const auto* udp = reinterpret_cast<const udphdr*>(pkt + ihl);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = ip->daddr;
  to.sin_port = udp->dest;
  const int payload = len - ihl - int(sizeof(udphdr));
  if (sendto(s.dup_fd, pkt + ihl + sizeof(udphdr), payload, 0, reinterpret_cast<sockaddr*>(&to), sizeof to) == payload)
    ++s.duplicated;
  else
    ++s.dup_failed;
}

int on_packet(nfq_q_handle*, nfgenmsg*, nfq_data* nfa, void* data) {
  auto& s = *static_cast<State*>(data);
  const nfqnl_msg_packet_hdr* ph = nfq_get_msg_packet_hdr(nfa);
  if (!ph) return 0;
  const uint32_t id = ntohl(ph->packet_id);
  ++s.packets;
  double hold_ms = s.opt.delay_ms + s.opt.jitter_ms * (2.0 * s.unit(s.rng) - 1.0);
  if (s.opt.reorder_pct > 0 && 100.0 * s.unit(s.rng) < s.opt.reorder_pct) {
    hold_ms += s.opt.reorder_ms;
    ++s.reordered;
  }
  std::shared_ptr<std::vector<unsigned char>> copy;
  if (s.opt.duplicate_pct > 0 && 100.0 * s.unit(s.rng) < s.opt.duplicate_pct) {
    unsigned char* pkt = nullptr;
    const int len = nfq_get_payload(nfa, &pkt);
    if (len > 0) copy = std::make_shared<std::vector<unsigned char>>(pkt, pkt + len);
  }
  if (hold_ms <= 0) {
    nfq_set_verdict(s.qh, id, NF_ACCEPT, 0, nullptr);
    if (copy) send_copy(s, copy->data(), int(copy->size()));
    return 0;
  }
  s.held.push({now_ns() + int64_t(hold_ms * 1e6), id, std::move(copy)});
  if (s.held.size() > s.max_held) s.max_held = s.held.size();
  return 0;
}

void release_due(State& s, int64_t until_ns) {
  while (!s.held.empty() && s.held.top().release_ns <= until_ns) {
    const Held& h = s.held.top();
    nfq_set_verdict(s.qh, h.id, NF_ACCEPT, 0, nullptr);
    if (h.copy) send_copy(s, h.copy->data(), int(h.copy->size()));
    s.held.pop();
  }
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return false;
    const char* v = argv[++i];
    char* end = nullptr;
    const double x = std::strtod(v, &end);
    if (*end != '\0' || !(x >= 0) || x > 1e6) {
      std::fprintf(stderr, "palpate_netem: %s: '%s' is not a number in [0, 1e6]\n", a.c_str(), v);
      return false;
    }
    if (a == "--queue") o.queue = int(x);
    else if (a == "--delay-ms") o.delay_ms = x;
    else if (a == "--jitter-ms") o.jitter_ms = x;
    else if (a == "--duplicate-pct") o.duplicate_pct = x;
    else if (a == "--reorder-pct") o.reorder_pct = x;
    else if (a == "--reorder-ms") o.reorder_ms = x;
    else if (a == "--seed") o.seed = unsigned(x);
    else if (a == "--mark") o.mark = unsigned(x);
    else if (a == "--rt-priority") o.rt_priority = int(x);
    else {
      std::fprintf(stderr, "palpate_netem: unknown option %s\n", a.c_str());
      return false;
    }
  }
  if (o.queue < 0 || o.queue > 65535) {
    std::fprintf(stderr, "palpate_netem: --queue N (0..65535) is required\n");
    return false;
  }
  if (o.jitter_ms > o.delay_ms) {
    std::fprintf(stderr, "palpate_netem: --jitter-ms %.3g exceeds --delay-ms %.3g\n", o.jitter_ms, o.delay_ms);
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  State s;
  if (!parse(argc, argv, s.opt)) {
    std::fprintf(stderr,
                 "usage: palpate_netem --queue N [--delay-ms D] [--jitter-ms J] [--duplicate-pct P] "
                 "[--reorder-pct P] [--reorder-ms X] [--seed S] [--mark M] [--rt-priority P]\n");
    return 2;
  }
  s.rng.seed(s.opt.seed);
  if (s.opt.rt_priority > 0) {
    sched_param sp{};
    sp.sched_priority = std::min(s.opt.rt_priority, 99);
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0 || mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
      std::fprintf(stderr, "palpate_netem: SCHED_FIFO/mlockall refused (%s): packet times will carry this "
                           "program's scheduling delays\n", std::strerror(errno));
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  nfq_handle* h = nfq_open();
  if (!h) {
    std::perror("palpate_netem: nfq_open");
    return 1;
  }
  nfq_bind_pf(h, AF_INET);
  s.qh = nfq_create_queue(h, uint16_t(s.opt.queue), &on_packet, &s);
  if (!s.qh) {
    std::fprintf(stderr, "palpate_netem: cannot bind queue %d (another program has it?)\n", s.opt.queue);
    nfq_close(h);
    return 1;
  }
  // The whole packet only when copies are made; else the header (the id) is enough.
  nfq_set_mode(s.qh, s.opt.duplicate_pct > 0 ? NFQNL_COPY_PACKET : NFQNL_COPY_META, 0xffff);
  nfq_set_queue_maxlen(s.qh, 8192);
  if (s.opt.duplicate_pct > 0) {
    s.dup_fd = socket(AF_INET, SOCK_DGRAM, 0);
    const unsigned char ttl = 0;  // a multicast copy reaches this host's members only
    if (s.dup_fd < 0 || setsockopt(s.dup_fd, SOL_SOCKET, SO_MARK, &s.opt.mark, sizeof s.opt.mark) != 0 ||
        setsockopt(s.dup_fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0) {
      std::perror("palpate_netem: duplicate socket (SO_MARK)");
      return 1;
    }
  }
  const int fd = nfq_fd(h);
  std::fprintf(stderr, "palpate_netem: queue %d ready\n", s.opt.queue);
  std::vector<char> buf(1 << 17);
  while (!g_stop) {
    int64_t wait_ns = 50000000;
    if (!s.held.empty()) wait_ns = std::max<int64_t>(0, s.held.top().release_ns - now_ns());
    const timespec timeout{time_t(wait_ns / 1000000000), long(wait_ns % 1000000000)};  // ns, not poll's ms
    pollfd p{fd, POLLIN, 0};
    const int r = ppoll(&p, 1, &timeout, nullptr);
    if (r > 0 && (p.revents & POLLIN)) {
      const ssize_t n = recv(fd, buf.data(), buf.size(), MSG_DONTWAIT);
      if (n > 0) nfq_handle_packet(h, buf.data(), int(n));
      else if (n < 0 && errno == ENOBUFS) std::fprintf(stderr, "palpate_netem: queue overflow (packets lost)\n");
    }
    release_due(s, now_ns());
  }
  release_due(s, INT64_MAX);
  nfq_destroy_queue(s.qh);
  nfq_close(h);
  std::printf("{\"packets\": %llu, \"duplicated\": %llu, \"duplicate_failed\": %llu, \"reordered\": %llu, "
              "\"max_held\": %llu}\n",
              (unsigned long long)s.packets, (unsigned long long)s.duplicated, (unsigned long long)s.dup_failed,
              (unsigned long long)s.reordered, (unsigned long long)s.max_held);
  return 0;
}
