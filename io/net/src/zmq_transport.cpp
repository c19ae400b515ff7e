// SPDX-License-Identifier: Apache-2.0
// The ZeroMQ transport (transport.hpp): a PULL socket bound on the node's
// endpoint, a PUSH socket connected to every neighbour's. In `latest` one
// network thread moves the exchange's estimates over them, so that the
// processing thread never waits. In `lockstep` the processing thread waits
// between blocks anyway, so it moves them itself, inside wait_step() and
// notify() (never inside process()): sending, receiving and heartbeats
// without a thread hop on either side; it blocks in zmq_poll, never spins.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "anc/net/transport.hpp"

namespace anc::net {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

/// One neighbour (in or out): its socket, what we heard from it, counters.
template <class T>
struct PeerOf {
  std::uint32_t node = 0;
  bool sends_to_us = false;  // an in-neighbour
  bool we_send = false;      // an out-neighbour
  std::unique_ptr<zmq::socket_t> push;
  std::atomic<std::int64_t> last_heard{0};  // ns, 0 = never
  std::atomic<bool> hello{false}, bye{false};
  std::atomic<std::uint64_t> sent{0}, send_full{0}, dropped{0}, received{0};
  bool lost = false;  // processing thread only
  std::uint64_t lost_at = 0;
  // latest: the newest estimate that found the node's pool full (network thread only)
  bool held = false;
  std::uint64_t held_step = 0;
  std::vector<T> held_values;
};

constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";

bool is_z85_key(const std::string& k) {
  if (k.size() != 40) return false;
  std::uint8_t bin[32];
  return zmq_z85_decode(bin, k.c_str()) != nullptr;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

template <class T>
class ZmqTransport final : public Transport<T> {
  using Peer = PeerOf<T>;

 public:
  ZmqTransport(NodeEngine<T>& node, const io::TransportSettings& s, std::uint64_t hash, LogFn log)
      : node_(node),
        s_(s),
        hash_(hash),
        log_(std::move(log)),
        self_(node.config().node),
        inline_(node.config().sync == SyncMode::lockstep) {
    const EngineConfig& net = node.config().network;
    std::vector<char> is_peer(net.nodes, 0);
    for (std::uint32_t l : node.in_neighbours()) is_peer[l] = 1;
    for (std::uint32_t l : node.out_neighbours()) is_peer[l] = 1;
    expect_.self = self_;
    expect_.m1 = static_cast<std::uint32_t>(net.fast_taps);
    expect_.m2 = static_cast<std::uint32_t>(net.slow_taps);
    expect_.type = sample_type_of<T>();
    expect_.sender_ok = is_peer;
    peer_of_.assign(net.nodes, -1);
    for (std::uint32_t l = 0; l < net.nodes; ++l) {
      if (!is_peer[l]) continue;
      auto p = std::make_unique<Peer>();
      p->node = l;
      peer_of_[l] = static_cast<int>(peers_.size());
      peers_.push_back(std::move(p));
    }
    for (std::uint32_t l : node.in_neighbours()) peers_[peer_of_[l]]->sends_to_us = true;
    for (std::uint32_t l : node.out_neighbours()) peers_[peer_of_[l]]->we_send = true;
    scratch_.resize(node.exchange().values());
    rng_.seed(s.seed * 1000003ull + self_);
    if (s.curve()) load_keys(net.nodes);
  }

  ~ZmqTransport() override {
    if (running_) finish(true);
    stop_zap();
  }

  void start() override {
    if (s_.curve()) start_zap();
    pull_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::pull);
    pull_->set(zmq::sockopt::rcvhwm, 10000);
    pull_->set(zmq::sockopt::linger, 0);
    if (s_.curve()) {
      pull_->set(zmq::sockopt::curve_server, 1);
      pull_->set(zmq::sockopt::curve_secretkey, secret_);
    }
    const std::string ep = s_.endpoint(self_);
    try {
      pull_->bind(ep);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("node " + std::to_string(self_) + ": cannot bind " + ep + ": " + e.what());
    }
    for (auto& p : peers_) {
      p->push = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::push);
      p->push->set(zmq::sockopt::sndhwm, 1000);
      p->push->set(zmq::sockopt::linger, 2000);
      if (s_.curve()) {
        p->push->set(zmq::sockopt::curve_serverkey, publics_[p->node]);
        p->push->set(zmq::sockopt::curve_publickey, publics_[self_]);
        p->push->set(zmq::sockopt::curve_secretkey, secret_);
      }
      p->push->connect(s_.endpoint(p->node));
    }
    const std::string wake_ep = "inproc://anc-wake-" + std::to_string(reinterpret_cast<std::uintptr_t>(this));
    wake_rx_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::pair);
    wake_rx_->bind(wake_ep);
    wake_tx_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::pair);
    wake_tx_->connect(wake_ep);
    running_ = true;
    if (!inline_) thread_ = std::thread([this] { loop(); });
    barrier();
  }

  void notify() override {
    if (inline_) {
      if (running_) pump(0);
      return;
    }
    if (wake_tx_) (void)wake_tx_->send(zmq::const_buffer("w", 1), zmq::send_flags::dontwait);
  }

  std::size_t wait_step(std::uint64_t step) override {
    notify();
    std::size_t lost_now = 0;
    const auto in = node_.in_neighbours();
    const std::int64_t timeout = static_cast<std::int64_t>(s_.timeout_ms) * 1000000;
    for (;;) {
      const std::uint64_t gen = generation_.load();
      node_.collect();
      if (node_.has_step(step)) return lost_now;
      const std::int64_t now = now_ns();
      std::int64_t next_deadline = now + timeout;
      for (std::size_t i = 0; i < in.size(); ++i) {
        if (node_.lost(i) || node_.holds(i, step)) continue;
        Peer& p = *peers_[peer_of_[in[i]]];
        const std::int64_t heard = std::max(p.last_heard.load(), waiting_since(step, now));
        if (p.bye.load() || now - heard >= timeout) {
          node_.mark_lost(i);
          p.lost = true;
          p.lost_at = step;
          ++lost_now;
          log("node " + std::to_string(self_) + ": lost neighbour " + std::to_string(p.node) + " at step " +
              std::to_string(step) +
              (p.bye.load() ? " (it said goodbye)" : " (silent for " + std::to_string(s_.timeout_ms) + " ms)"));
        } else {
          next_deadline = std::min(next_deadline, heard + timeout);
        }
      }
      if (node_.has_step(step)) return lost_now;
      if (inline_) {
        pump(std::max<std::int64_t>(next_deadline - now, 1000000));
        continue;
      }
      std::unique_lock lk(mu_);
      cv_.wait_for(lk, std::chrono::nanoseconds(std::max<std::int64_t>(next_deadline - now, 1000000)),
                   [&] { return generation_.load() != gen; });
    }
  }

  void finish(bool abrupt) override {
    if (!running_) return;
    abrupt_ = abrupt;
    stopping_ = true;
    if (inline_) {
      send_outgoing(true);
      if (!abrupt) send_control(MsgKind::bye);
    } else {
      notify();
      thread_.join();
    }
    running_ = false;
    stop_zap();
    wake_tx_.reset();
    wake_rx_.reset();
    pull_.reset();
    for (auto& p : peers_) p->push.reset();  // linger: what is queued still goes out
    ctx_.close();
  }

  TransportStats stats() const override {
    TransportStats st;
    for (const auto& p : peers_) {
      LinkStats l;
      l.node = p->node;
      l.sent = p->sent.load();
      l.send_full = p->send_full.load();
      l.dropped = p->dropped.load();
      l.received = p->received.load();
      l.lost = p->lost;
      l.lost_at_step = p->lost_at;
      st.links.push_back(l);
    }
    {
      std::lock_guard lk(stats_mu_);
      st.rejected = rejected_;
    }
    st.inbox_full = node_.exchange().in_full.load();
    st.outbox_full = node_.exchange().out_full.load();
    st.late = node_.stats().stale;
    st.auth_denied = auth_denied_.load();
    return st;
  }

 private:
  NodeEngine<T>& node_;
  io::TransportSettings s_;
  std::uint64_t hash_;
  LogFn log_;
  std::uint32_t self_;
  bool inline_;  // lockstep: no network thread, the processing thread pumps
  Clock::time_point next_hb_{};
  WireExpect expect_;
  std::vector<int> peer_of_;
  std::vector<std::unique_ptr<Peer>> peers_;
  zmq::context_t ctx_{1};
  std::unique_ptr<zmq::socket_t> pull_, wake_rx_, wake_tx_;
  std::thread thread_;
  std::atomic<bool> running_{false}, stopping_{false}, abrupt_{false};
  std::atomic<int> mismatch_{-1};
  std::atomic<std::uint64_t> mismatch_hash_{0};
  std::atomic<std::uint64_t> generation_{0};
  std::mutex mu_;
  std::condition_variable cv_;
  mutable std::mutex stats_mu_;
  RejectCounts rejected_;
  std::vector<T> scratch_;
  std::vector<unsigned char> buf_;
  std::deque<EstimateMsg> held_;  // transport.delay: estimates waiting for their send step
  std::mt19937_64 rng_;
  std::uint64_t wait_step_ = UINT64_MAX;
  std::int64_t wait_since_ = 0;
  // CURVE
  std::string secret_;                 // this node's secret key, Z85
  std::vector<std::string> publics_;   // every node's public key, Z85
  std::vector<std::string> admitted_;  // binary public key of each peer (32 bytes), or empty
  std::unique_ptr<zmq::socket_t> zap_;
  std::thread zap_thread_;
  std::atomic<bool> zap_stop_{false};
  std::atomic<std::uint64_t> auth_denied_{0};

  void load_keys(std::size_t nodes) {
    if (!curve_available())
      throw std::runtime_error("node " + std::to_string(self_) +
                               ": transport.curve_secret_key is set, but this libzmq has no CURVE support");
    const std::string file = s_.secret_key_file(self_);
    secret_ = read_key_file(file);
    publics_ = read_public_keys(s_.curve_public_keys, nodes);
    if (curve_public_key(secret_) != publics_[self_])
      throw std::runtime_error("node " + std::to_string(self_) + ": the secret key in " + file +
                               " does not belong to the public key of node " + std::to_string(self_) + " in " +
                               s_.curve_public_keys);
    admitted_.assign(nodes, std::string());
    for (const auto& p : peers_) {
      std::string bin(32, '\0');
      zmq_z85_decode(reinterpret_cast<std::uint8_t*>(bin.data()), publics_[p->node].c_str());
      admitted_[p->node] = bin;
    }
  }

  /// The ZAP handler (RFC 27) of this node's context, bound before the
  /// CURVE server socket so that no handshake passes unchecked. It admits a
  /// neighbour's public key, with the neighbour's index as the user id.
  void start_zap() {
    zap_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::rep);
    zap_->set(zmq::sockopt::linger, 0);
    zap_->bind(kZapEndpoint);
    zap_thread_ = std::thread([this] { zap_loop(); });
  }

  void stop_zap() {
    if (!zap_thread_.joinable()) return;
    zap_stop_ = true;
    zap_thread_.join();
    zap_.reset();
  }

  void zap_loop() {
    while (!zap_stop_.load()) {
      zmq::pollitem_t item{zap_->handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(50));
      if (!(item.revents & ZMQ_POLLIN)) continue;
      std::vector<zmq::message_t> req;
      for (;;) {
        zmq::message_t part;
        if (!zap_->recv(part, zmq::recv_flags::none)) break;
        const bool more = part.more();
        req.push_back(std::move(part));
        if (!more) break;
      }
      // version, request id, domain, address, identity, mechanism, credentials
      int who = -1;
      if (req.size() >= 7 && req[5].to_string() == "CURVE" && req[6].size() == 32) {
        const std::string key = req[6].to_string();
        for (std::size_t l = 0; l < admitted_.size(); ++l)
          if (!admitted_[l].empty() && admitted_[l] == key) who = static_cast<int>(l);
      }
      if (who < 0) auth_denied_.fetch_add(1);
      const std::string id = req.size() > 1 ? req[1].to_string() : std::string();
      const std::string user = who >= 0 ? std::to_string(who) : std::string();
      const std::string parts[] = {"1.0", id, who >= 0 ? "200" : "400", who >= 0 ? "OK" : "key not admitted", user, ""};
      for (std::size_t i = 0; i < 6; ++i)
        (void)zap_->send(zmq::buffer(parts[i]), i < 5 ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
  }

  /// CURVE: the neighbour whose key the connection of `msg` authenticated.
  bool sent_by_key_owner(zmq::message_t& msg, std::uint32_t sender) {
    if (!s_.curve()) return true;
    const char* uid = zmq_msg_gets(msg.handle(), "User-Id");
    return uid && std::to_string(sender) == uid;
  }

  void log(const std::string& line) {
    if (log_) log_(line);
  }

  /// When the processing thread started waiting for `step` (a neighbour is
  /// timed from then, not from its last message before a long block).
  std::int64_t waiting_since(std::uint64_t step, std::int64_t now) {
    if (wait_step_ != step) {
      wait_step_ = step;
      wait_since_ = now;
    }
    return wait_since_;
  }

  void barrier() {
    const auto deadline = Clock::now() + std::chrono::milliseconds(10ll * s_.timeout_ms);
    for (;;) {
      if (const int l = mismatch_.load(); l >= 0) {
        finish(true);
        throw std::runtime_error("node " + std::to_string(self_) + " and node " + std::to_string(l) +
                                 " have different configurations (hash " + hex(hash_) + " vs " +
                                 hex(mismatch_hash_.load()) + ")");
      }
      std::string missing;
      for (const auto& p : peers_)
        if (!p->hello.load()) missing += (missing.empty() ? "" : ", ") + std::to_string(p->node);
      if (missing.empty()) return;
      if (Clock::now() >= deadline) {
        finish(true);
        throw std::runtime_error("node " + std::to_string(self_) + ": no hello from neighbour(s) " + missing +
                                 " within " + std::to_string(10 * s_.timeout_ms) + " ms");
      }
      if (inline_) {
        pump(20000000);
        continue;
      }
      const std::uint64_t gen = generation_.load();
      std::unique_lock lk(mu_);
      cv_.wait_for(lk, std::chrono::milliseconds(20), [&] { return generation_.load() != gen; });
    }
  }

  /// Lockstep, on the processing thread: sends what is queued and a
  /// heartbeat when due, then waits up to `wait_ns` (bounded by the next
  /// heartbeat) for messages and takes every one that arrived.
  void pump(std::int64_t wait_ns) {
    send_outgoing(false);
    auto now = Clock::now();
    if (now >= next_hb_) {
      send_control(MsgKind::hello);
      next_hb_ = now + std::chrono::milliseconds(s_.heartbeat_ms);
    }
    if (wait_ns > 0) {
      const auto until_hb = std::chrono::duration_cast<std::chrono::nanoseconds>(next_hb_ - now).count();
      const std::int64_t ns = std::max<std::int64_t>(0, std::min(wait_ns, until_hb));
      zmq::pollitem_t item{pull_->handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds((ns + 999999) / 1000000));
    }
    receive();
  }

  static std::string hex(std::uint64_t v) {
    char b[20];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
    return b;
  }

  void signal() {
    {
      std::lock_guard lk(mu_);
      generation_.fetch_add(1);
    }
    cv_.notify_all();
  }

  void send_control(MsgKind kind) {
    WireHeader h;
    h.kind = kind;
    h.sender = self_;
    h.config_hash = hash_;
    encode<T>(h, nullptr, buf_);
    for (auto& p : peers_) (void)p->push->send(zmq::buffer(buf_), zmq::send_flags::dontwait);
  }

  void send_estimate(const EstimateMsg& m) {
    WireHeader h;
    h.kind = MsgKind::estimate;
    h.sender = self_;
    h.step = m.step;
    h.m1 = expect_.m1;
    h.m2 = expect_.m2;
    encode<T>(h, node_.exchange().outgoing_values(m.slot), buf_);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (auto& p : peers_) {
      if (!p->we_send) continue;
      if (s_.drop > 0.0 && u(rng_) < s_.drop) {
        p->dropped.fetch_add(1);
        continue;
      }
      if (p->push->send(zmq::buffer(buf_), zmq::send_flags::dontwait)) {
        p->sent.fetch_add(1);
      } else {
        p->send_full.fetch_add(1);
      }
    }
    node_.exchange().release_outgoing(m.slot);
  }

  void send_outgoing(bool flush) {
    EstimateMsg m;
    while (node_.exchange().next_outgoing(m)) held_.push_back(m);
    const std::uint64_t newest = held_.empty() ? 0 : held_.back().step;
    while (!held_.empty() && (flush || held_.front().step + s_.delay <= newest)) {
      send_estimate(held_.front());
      held_.pop_front();
    }
  }

  void receive() {
    zmq::message_t msg;
    while (pull_->recv(msg, zmq::recv_flags::dontwait)) {
      WireHeader h;
      const std::span<const unsigned char> bytes(static_cast<const unsigned char*>(msg.data()), msg.size());
      const Reject r = decode<T>(bytes, expect_, h, scratch_.data());
      if (r != Reject::ok) {
        std::lock_guard lk(stats_mu_);
        rejected_.add(r);
        continue;
      }
      if (!sent_by_key_owner(msg, h.sender)) {
        std::lock_guard lk(stats_mu_);
        rejected_.add(Reject::unknown_sender);
        continue;
      }
      Peer& p = *peers_[peer_of_[h.sender]];
      p.last_heard.store(now_ns());
      if (h.kind == MsgKind::hello) {
        if (h.config_hash != hash_) {
          mismatch_hash_.store(h.config_hash);
          mismatch_.store(static_cast<int>(h.sender));
        } else {
          p.hello.store(true);
        }
      } else if (h.kind == MsgKind::bye) {
        p.bye.store(true);
      } else if (p.sends_to_us) {
        p.received.fetch_add(1);
        if (!deliver(h.sender, h.step, scratch_.data()) && !inline_) hold_newest(p, h.step);
      }
      if (!inline_) signal();
    }
  }

  /// Hands an estimate to the node; false when every incoming slot is
  /// taken (counted in the exchange's in_full).
  bool deliver(std::uint32_t sender, std::uint64_t step, const T* values) {
    std::uint32_t slot = 0;
    T* dst = node_.exchange().acquire_incoming(slot);
    if (!dst) return false;
    std::copy_n(values, scratch_.size(), dst);
    node_.exchange().deliver({slot, sender, step});
    return true;
  }

  /// Latest: the node has not collected for a while and its pool is full.
  /// Only a neighbour's newest estimate matters then, so it is kept here
  /// (replacing an older one kept before) and handed over as soon as a slot
  /// is free, instead of being lost while older ones wait in the pool.
  void hold_newest(Peer& p, std::uint64_t step) {
    if (p.held && p.held_step >= step) return;
    p.held_values.assign(scratch_.begin(), scratch_.end());
    p.held_step = step;
    p.held = true;
  }

  void deliver_held() {
    for (auto& p : peers_)
      if (p->held && deliver(p->node, p->held_step, p->held_values.data())) p->held = false;
  }

  void loop() {
    auto next_hb = Clock::now();
    for (;;) {
      const bool stop = stopping_.load();
      deliver_held();
      send_outgoing(stop);
      if (stop) {
        if (!abrupt_.load()) send_control(MsgKind::bye);
        return;
      }
      const auto now = Clock::now();
      if (now >= next_hb) {
        send_control(MsgKind::hello);
        next_hb = now + std::chrono::milliseconds(s_.heartbeat_ms);
      }
      zmq::pollitem_t items[] = {{pull_->handle(), 0, ZMQ_POLLIN, 0}, {wake_rx_->handle(), 0, ZMQ_POLLIN, 0}};
      const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next_hb - Clock::now());
      zmq::poll(items, 2, std::max(wait, std::chrono::milliseconds(1)));
      if (items[1].revents & ZMQ_POLLIN) {
        zmq::message_t w;
        while (wake_rx_->recv(w, zmq::recv_flags::dontwait)) {
        }
      }
      if (items[0].revents & ZMQ_POLLIN) receive();
    }
  }
};

}  // namespace

bool curve_available() { return zmq_has("curve") != 0; }

CurveKeyPair curve_keypair() {
  if (!curve_available()) throw std::runtime_error("this libzmq has no CURVE support (zmq_has(\"curve\") is 0)");
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0) throw std::runtime_error("zmq_curve_keypair failed");
  return {pub, sec};
}

std::string curve_public_key(const std::string& secret_z85) {
  char pub[41];
  if (!is_z85_key(secret_z85) || zmq_curve_public(pub, secret_z85.c_str()) != 0)
    throw std::runtime_error("not a CURVE secret key (40 Z85 characters)");
  return pub;
}

std::string read_key_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot read the key file");
  std::string line;
  std::getline(f, line);
  line = trim(line);
  if (!is_z85_key(line)) throw std::runtime_error(path + ": line 1 is not a CURVE key (40 Z85 characters)");
  return line;
}

std::vector<std::string> read_public_keys(const std::string& path, std::size_t nodes) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot read the public key file");
  std::vector<std::string> keys;
  std::string line;
  for (std::size_t no = 1; std::getline(f, line); ++no) {
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    if (!is_z85_key(line))
      throw std::runtime_error(path + ":" + std::to_string(no) + ": not a CURVE public key (40 Z85 characters)");
    keys.push_back(line);
  }
  if (keys.size() != nodes)
    throw std::runtime_error(path + ": " + std::to_string(keys.size()) + " public keys, the network has " +
                             std::to_string(nodes) + " nodes (one per line, node 0 first)");
  return keys;
}

template <class T>
std::unique_ptr<Transport<T>> make_zmq_transport(NodeEngine<T>& node, const io::TransportSettings& settings,
                                                 std::uint64_t config_hash, LogFn log) {
  return std::make_unique<ZmqTransport<T>>(node, settings, config_hash, std::move(log));
}

template std::unique_ptr<Transport<float>> make_zmq_transport(NodeEngine<float>&, const io::TransportSettings&,
                                                              std::uint64_t, LogFn);
template std::unique_ptr<Transport<double>> make_zmq_transport(NodeEngine<double>&, const io::TransportSettings&,
                                                               std::uint64_t, LogFn);
template std::unique_ptr<Transport<std::int16_t>> make_zmq_transport(NodeEngine<std::int16_t>&,
                                                                     const io::TransportSettings&, std::uint64_t,
                                                                     LogFn);

}  // namespace anc::net
