// SPDX-License-Identifier: Apache-2.0
#include "anc/engine/node.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "anc/dsp/kernels.hpp"
#include "anc/dsp/q15_combine.hpp"
#include "anc/engine/validate.hpp"
#include "anc/platform/denormals.hpp"
#include "engine_common.hpp"

namespace anc {
namespace {

/// Steps each neighbour's ring holds: in lockstep a neighbour runs at most
/// one step ahead (it cannot combine the next step before this node
/// publishes it), so two would do.
constexpr std::size_t kRing = 4;

template <class T>
PlanarView<T> shifted(PlanarView<T> v, std::size_t off) noexcept {
  if (v.data) v.data += off;
  return v;
}

}  // namespace

EngineConfig node_engine_config(const EngineConfig& net, std::uint32_t node) {
  if (node >= net.nodes)
    throw std::invalid_argument("node " + std::to_string(node) + " is not in the network of " +
                                std::to_string(net.nodes) + " nodes");
  if (net.strategy != Strategy::diffusion)
    throw std::invalid_argument("network.strategy: networked nodes run diffusion only");
  EngineConfig c = net;
  c.nodes = 1;
  c.combination = {};  // identity: the engine's own combine is w = φ
  c.drop_links.clear();
  c.reference = true;  // load_weights, and the summation order of the oracle
  auto row = [&](std::vector<std::vector<double>>& rows) {
    if (rows.size() > 1) rows = {rows[node]};
  };
  row(c.secondary);
  row(c.secondary_model);
  return c;
}

std::size_t combine_steps_per_block(const EngineConfig& net, std::size_t block_frames) {
  const std::size_t per_step = std::max<std::size_t>(1, net.combine_every) *
                               (net.update == Update::slow_rate ? std::max<std::size_t>(1, net.decimation) : 1);
  return block_frames / per_step + 1;
}

std::size_t exchange_slots(const EngineConfig& net, std::size_t block_frames, std::size_t delay) {
  return 2 * combine_steps_per_block(net, block_frames) + delay + 8;
}

template <class T>
struct NodeEngine<T>::State {
  static constexpr bool q15 = std::is_same_v<T, std::int16_t>;
  /// A combination weight: double, or Q15 as an int32 in [0, 2^15].
  using Weight = std::conditional_t<q15, std::int32_t, double>;

  NodeConfig cfg;
  std::uint32_t k;
  std::size_t n, m1, m2, values;
  EngineType engine;
  std::vector<std::uint32_t> in_nb, out_nb;
  std::vector<std::int32_t> index_of;   // node -> in-neighbour index, or -1
  std::vector<Weight> col;              // c_·k, lost neighbours moved to c_kk
  std::vector<Weight> step_col;         // the column of one combine
  std::vector<std::int64_t> acc;        // Q15: the exact sums of one combine
  std::vector<std::int64_t> ring_step;  // in-neighbour i, slot j: ring_step[i·kRing + j]
  std::vector<T> ring;                  // the values of those slots
  std::vector<std::int64_t> newest_step;
  std::vector<char> lost_flag;
  std::vector<T> own, wout, hout;
  std::uint64_t published = 0;
  bool pending = false;
  NodeStats stats;
  Exchange<T> ex;

  static std::size_t in_slots(const NodeConfig& c, std::size_t neighbours) {
    return c.in_slots ? c.in_slots : std::max<std::size_t>(8, c.in_slots_per_neighbour * neighbours);
  }

  explicit State(const NodeConfig& c, std::vector<std::uint32_t> in, std::vector<std::uint32_t> out)
      : cfg(c),
        k(c.node),
        n(c.network.nodes),
        m1(c.network.fast_taps),
        m2(c.network.slow_taps),
        values(m1 + m2),
        engine(node_engine_config(c.network, c.node)),
        in_nb(std::move(in)),
        out_nb(std::move(out)),
        index_of(n, -1),
        col(n, Weight{}),
        step_col(n, Weight{}),
        acc(q15 ? values : 0, 0),
        ring_step(in_nb.size() * kRing, -1),
        ring(in_nb.size() * kRing * values, T{}),
        newest_step(in_nb.size(), -1),
        lost_flag(in_nb.size(), 0),
        own(values, T{}),
        wout(m1, T{}),
        hout(m2, T{}),
        ex(values, c.out_slots, in_slots(c, in_nb.size())) {
    for (std::size_t i = 0; i < in_nb.size(); ++i) index_of[in_nb[i]] = static_cast<std::int32_t>(i);
    std::vector<double> c_k(n);
    for (std::size_t l = 0; l < n; ++l) c_k[l] = detail::combination_weight(c.network, l, k);
    if constexpr (q15) {
      if (!dsp::quantize_column_q15(c_k.data(), n, col.data()))
        throw std::invalid_argument("network: combination column " + std::to_string(k) +
                                    " must be non-negative and sum to 1");
    } else {
      col = c_k;
    }
  }

  const T* slot_values(std::size_t i, std::uint64_t step) const noexcept {
    const std::size_t j = i * kRing + step % kRing;
    return ring_step[j] == static_cast<std::int64_t>(step) ? ring.data() + j * values : nullptr;
  }

  void collect() noexcept {
    EstimateMsg msg;
    while (ex.next_incoming(msg)) {
      const std::int32_t i = msg.sender < n ? index_of[msg.sender] : -1;
      if (i < 0) {
        ++stats.unknown;
      } else if (lost_flag[i] || !store(static_cast<std::size_t>(i), msg)) {
        ++stats.stale;
      }
      ex.release_incoming(msg.slot);
    }
  }

  /// Keeps an arrival in neighbour i's ring; false when it is older than
  /// what the ring keeps (latest: older than the newest held).
  bool store(std::size_t i, const EstimateMsg& msg) noexcept {
    const auto step = static_cast<std::int64_t>(msg.step);
    const std::int64_t newest = newest_step[i];
    if (cfg.sync == SyncMode::latest ? step <= newest : step <= newest - static_cast<std::int64_t>(kRing)) return false;
    const std::size_t j = i * kRing + msg.step % kRing;
    ring_step[j] = step;
    std::copy_n(ex.incoming_values(msg.slot), values, ring.data() + j * values);
    newest_step[i] = std::max(newest, step);
    return true;
  }

  /// The estimate of neighbour i that the combine of `step` uses, or nullptr.
  const T* usable(std::size_t i, std::uint64_t step) const noexcept {
    if (lost_flag[i]) return nullptr;
    if (cfg.sync == SyncMode::lockstep) return slot_values(i, step);
    const std::int64_t s = newest_step[i];
    if (s < 0 || static_cast<std::int64_t>(step) - s > static_cast<std::int64_t>(cfg.max_staleness)) return nullptr;
    return slot_values(i, static_cast<std::uint64_t>(s));
  }

  /// w_k = Σ_l c_lk φ_l(m) in ascending l (the reference backend's order).
  void apply_combine() noexcept {
    const std::uint64_t step = published - 1;
    std::copy(col.begin(), col.end(), step_col.begin());
    for (std::size_t i = 0; i < in_nb.size(); ++i) {
      if (lost_flag[i] || usable(i, step)) continue;
      step_col[k] += step_col[in_nb[i]];  // absent this step: its weight to c_kk
      step_col[in_nb[i]] = Weight{};
      ++stats.missing;
    }
    if constexpr (q15) std::fill(acc.begin(), acc.end(), std::int64_t{0});
    std::fill(wout.begin(), wout.end(), T{});
    std::fill(hout.begin(), hout.end(), T{});
    for (std::size_t l = 0; l < n; ++l) {
      const Weight c = step_col[l];
      if (c == Weight{}) continue;
      const T* src = own.data();
      if (l != k) {
        src = usable(static_cast<std::size_t>(index_of[l]), step);
        ++stats.used;
      }
      if constexpr (q15) {
        for (std::size_t i = 0; i < values; ++i) acc[i] += static_cast<std::int64_t>(c) * src[i];
      } else {
        dsp::axpy(wout.data(), src, static_cast<T>(c), m1);
        dsp::axpy(hout.data(), src + m1, static_cast<T>(c), m2);
      }
    }
    if constexpr (q15) {  // dsp::combine_q15's rounding and saturation
      for (std::size_t i = 0; i < m1; ++i) wout[i] = dsp::sat16(dsp::round_shift(acc[i], 15));
      for (std::size_t i = 0; i < m2; ++i) hout[i] = dsp::sat16(dsp::round_shift(acc[m1 + i], 15));
    }
    (void)engine.load_weights(0, wout, hout);
    ++stats.combines;
    pending = false;
  }

  void publish() noexcept {
    const auto w = engine.fast_weights(0);
    const auto h = engine.slow_weights(0);
    std::copy(w.begin(), w.end(), own.begin());
    std::copy(h.begin(), h.end(), own.begin() + static_cast<std::ptrdiff_t>(m1));
    if (!out_nb.empty()) (void)ex.publish(k, published, w, h);
    ++published;
    pending = true;
  }

  void process(const BlockIo<T>& io) noexcept {
    platform::ScopedNoDenormals no_denormals;
    collect();
    std::size_t done = 0;
    while (done < io.frames) {
      if (pending) apply_combine();
      const std::size_t due = engine.frames_to_combine();
      const std::size_t seg = std::min(io.frames - done, due);
      BlockIo<T> sub;
      sub.frames = seg;
      sub.x = shifted(io.x, done);
      sub.d = shifted(io.d, done);
      sub.slow = shifted(io.slow, done);
      sub.e = shifted(io.e, done);
      sub.y = shifted(io.y, done);
      engine.process(sub);
      done += seg;
      if (seg == due) {
        publish();
        if (done < io.frames) collect();
      }
    }
  }
};

template <class T>
NodeEngine<T>::NodeEngine(const NodeConfig& config) {
  validate_config(config.network, std::is_same_v<T, std::int16_t> ? SampleFormat::q15 : SampleFormat::floating);
  const EngineConfig& net = config.network;
  if (config.node >= net.nodes)
    throw std::invalid_argument("--node " + std::to_string(config.node) + " is not in the network of " +
                                std::to_string(net.nodes) + " nodes");
  std::vector<std::uint32_t> in, out;
  for (std::uint32_t l = 0; l < net.nodes; ++l) {
    if (l == config.node) continue;
    if (detail::combination_weight(net, l, config.node) != 0.0) in.push_back(l);
    if (detail::combination_weight(net, config.node, l) != 0.0) out.push_back(l);
  }
  s_ = std::make_unique<State>(config, std::move(in), std::move(out));
}

template <class T>
NodeEngine<T>::~NodeEngine() = default;

template <class T>
ANC_REALTIME void NodeEngine<T>::process(const BlockIo<T>& io) noexcept {
  s_->process(io);
}
template <class T>
std::size_t NodeEngine<T>::frames_to_combine() const noexcept {
  return s_->engine.frames_to_combine();
}
template <class T>
std::uint64_t NodeEngine<T>::published() const noexcept {
  return s_->published;
}
template <class T>
bool NodeEngine<T>::combine_pending() const noexcept {
  return s_->pending;
}
template <class T>
ANC_REALTIME void NodeEngine<T>::collect() noexcept {
  s_->collect();
}
template <class T>
ANC_REALTIME void NodeEngine<T>::apply_combine() noexcept {
  s_->collect();
  if (s_->pending) s_->apply_combine();
}
template <class T>
bool NodeEngine<T>::holds(std::size_t l, std::uint64_t step) const noexcept {
  return s_->slot_values(l, step) != nullptr;
}
template <class T>
bool NodeEngine<T>::has_step(std::uint64_t step) const noexcept {
  for (std::size_t i = 0; i < s_->in_nb.size(); ++i)
    if (!s_->lost_flag[i] && !holds(i, step)) return false;
  return true;
}
template <class T>
void NodeEngine<T>::mark_lost(std::size_t l) noexcept {
  State& st = *s_;
  if (l >= st.in_nb.size() || st.lost_flag[l]) return;
  st.lost_flag[l] = 1;
  st.col[st.k] += st.col[st.in_nb[l]];
  st.col[st.in_nb[l]] = {};
  ++st.stats.lost;
}
template <class T>
bool NodeEngine<T>::lost(std::size_t l) const noexcept {
  return s_->lost_flag[l] != 0;
}
template <class T>
std::int64_t NodeEngine<T>::newest(std::size_t l) const noexcept {
  return s_->newest_step[l];
}
template <class T>
std::span<const std::uint32_t> NodeEngine<T>::in_neighbours() const noexcept {
  return s_->in_nb;
}
template <class T>
std::span<const std::uint32_t> NodeEngine<T>::out_neighbours() const noexcept {
  return s_->out_nb;
}
template <class T>
Exchange<T>& NodeEngine<T>::exchange() noexcept {
  return s_->ex;
}
template <class T>
typename NodeEngine<T>::EngineType& NodeEngine<T>::engine() noexcept {
  return s_->engine;
}
template <class T>
const NodeConfig& NodeEngine<T>::config() const noexcept {
  return s_->cfg;
}
template <class T>
NodeStats NodeEngine<T>::stats() const noexcept {
  return s_->stats;
}

template class NodeEngine<float>;
template class NodeEngine<double>;
template class NodeEngine<std::int16_t>;

}  // namespace anc
