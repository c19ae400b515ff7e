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
struct Peer {
  std::uint32_t node = 0;
  bool sends_to_us = false;  // an in-neighbour
  bool we_send = false;      // an out-neighbour
  std::unique_ptr<zmq::socket_t> push;
  std::atomic<std::int64_t> last_heard{0};  // ns, 0 = never
  std::atomic<bool> hello{false}, bye{false};
  std::atomic<std::uint64_t> sent{0}, send_full{0}, dropped{0}, received{0};
  bool lost = false;  // processing thread only
  std::uint64_t lost_at = 0;
};

template <class T>
class ZmqTransport final : public Transport<T> {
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
  }

  ~ZmqTransport() override {
    if (running_) finish(true);
  }

  void start() override {
    pull_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::pull);
    pull_->set(zmq::sockopt::rcvhwm, 10000);
    pull_->set(zmq::sockopt::linger, 0);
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
    st.late = node_.stats().stale;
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
        std::uint32_t slot = 0;
        if (T* dst = node_.exchange().acquire_incoming(slot)) {
          std::copy(scratch_.begin(), scratch_.end(), dst);
          node_.exchange().deliver({slot, h.sender, h.step});
          p.received.fetch_add(1);
        }
      }
      if (!inline_) signal();
    }
  }

  void loop() {
    auto next_hb = Clock::now();
    for (;;) {
      const bool stop = stopping_.load();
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
