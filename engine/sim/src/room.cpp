// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/room.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace anc {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

RoomNoiseSource::RoomNoiseSource(const RoomConfig& c, std::size_t k)
    : type_(c.source), rng_(c.seed, 2000 + k), file_(c.source == RoomSource::file ? &c.file_samples : nullptr) {
  const double rate = c.sample_rate;
  if (type_ == RoomSource::tonal) {
    for (std::size_t h = 1; h <= c.harmonics; ++h) {
      const double f = c.frequency * static_cast<double>(h);
      if (f >= 0.45 * rate) break;
      step_.push_back(2.0 * kPi * f / rate);
      amp_.push_back(1.0 / static_cast<double>(h));
      phase_.push_back(2.0 * kPi * rng_.uniform());
    }
    if (step_.empty()) throw std::invalid_argument("source.frequency is above the Nyquist band");
  }
  if (file_) {
    if (file_->empty()) throw std::invalid_argument("source.file: empty sound file");
    pos_ = file_->size() * k / std::max<std::size_t>(c.nodes, 1);  // each node at another point
  }
  // Scale to the configured RMS, measured on a copy of the generator.
  RoomNoiseSource probe = *this;
  double acc = 0.0;
  const std::size_t count = 1 << 16;
  for (std::size_t i = 0; i < count; ++i) {
    const double v = probe.raw();
    acc += v * v;
  }
  const double rms = std::sqrt(acc / count);
  gain_ = rms > 0 ? c.level / rms : 0.0;
}

double RoomNoiseSource::raw() noexcept {
  switch (type_) {
    case RoomSource::white:
      return rng_.gaussian();
    case RoomSource::pink: {  // Paul Kellet's refined pink filter
      const double w = rng_.gaussian();
      b_[0] = 0.99886 * b_[0] + w * 0.0555179;
      b_[1] = 0.99332 * b_[1] + w * 0.0750759;
      b_[2] = 0.96900 * b_[2] + w * 0.1538520;
      b_[3] = 0.86650 * b_[3] + w * 0.3104856;
      b_[4] = 0.55000 * b_[4] + w * 0.5329522;
      b_[5] = -0.7616 * b_[5] - w * 0.0168980;
      const double out = b_[0] + b_[1] + b_[2] + b_[3] + b_[4] + b_[5] + b_[6] + w * 0.5362;
      b_[6] = w * 0.115926;
      return out;
    }
    case RoomSource::tonal: {
      double v = 0.0;
      for (std::size_t h = 0; h < step_.size(); ++h) {
        v += amp_[h] * std::sin(phase_[h]);
        phase_[h] += step_[h];
        if (phase_[h] > 2.0 * kPi) phase_[h] -= 2.0 * kPi;
      }
      return v;
    }
    case RoomSource::file: {
      const double v = (*file_)[pos_];
      if (++pos_ == file_->size()) pos_ = 0;
      return v;
    }
  }
  return 0.0;
}

Room::Room(RoomConfig c) : c_(std::move(c)) {
  const std::size_t n = c_.nodes;
  if (n < 1 || n > kRoomMaxNodes)
    throw std::invalid_argument("plant.nodes must be in 1.." + std::to_string(kRoomMaxNodes));
  if (!(c_.sample_rate > 0.0)) throw std::invalid_argument("plant.sample_rate must be > 0");
  const bool coupled = c_.coupled();
  if (coupled && !c_.secondary.empty())
    throw std::invalid_argument("paths.secondary_matrix and paths.secondary are both given; use one");
  for (const auto* rows : {&c_.primary, &c_.secondary, &c_.secondary_matrix}) {
    if (rows == &c_.secondary && coupled) continue;
    if (rows == &c_.secondary_matrix && !coupled) continue;
    const char* key = rows == &c_.primary     ? "paths.primary"
                      : rows == &c_.secondary ? "paths.secondary"
                                              : "paths.secondary_matrix";
    if (rows == &c_.secondary_matrix) {
      if (rows->size() != n * n)
        throw std::invalid_argument(std::string(key) + " must have N² = " + std::to_string(n * n) +
                                    " rows (row l·N + k: speaker k -> mic l), got " + std::to_string(rows->size()));
    } else if (rows->size() != 1 && rows->size() != n) {
      throw std::invalid_argument(std::string(key) + " must have 1 row or one per node (" + std::to_string(n) +
                                  "), got " + std::to_string(rows->size()));
    }
    for (const auto& r : *rows)
      if (r.empty()) throw std::invalid_argument(std::string(key) + " must not be empty");
  }
  const bool change = c_.change_at >= 0.0;
  if (change) {
    if (coupled) throw std::invalid_argument("paths.change_at: not with the coupled room");
    if (!std::isfinite(c_.change_at)) throw std::invalid_argument("paths.change_at must be finite");
    if (!std::isfinite(c_.change_gain)) throw std::invalid_argument("paths.change_gain must be finite");
    if (!c_.change_secondary.empty() && c_.change_secondary.size() != 1 && c_.change_secondary.size() != n)
      throw std::invalid_argument("paths.change_secondary must have 1 row or one per node (" + std::to_string(n) +
                                  "), got " + std::to_string(c_.change_secondary.size()));
    for (const auto& r : c_.change_secondary)
      if (r.empty()) throw std::invalid_argument("paths.change_secondary must not be empty");
    change_sample_ = static_cast<std::uint64_t>(std::llround(c_.change_at * c_.sample_rate));
  }
  // Sized once: the FIRs and delay lines point into their Path's vectors.
  primary_.resize(n);
  secondary_.resize(coupled ? n * n : n);
  if (change) changed_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    sources_.emplace_back(c_, k);
    sensor_.emplace_back(c_.seed, 3000 + k);
    make_path(primary_[k], c_.primary.size() == 1 ? c_.primary[0] : c_.primary[k], c_.primary_delay);
    if (!coupled)
      make_path(secondary_[k], c_.secondary.size() == 1 ? c_.secondary[0] : c_.secondary[k], c_.secondary_delay);
    if (!change) continue;
    const auto& rows = c_.change_secondary.empty() ? c_.secondary : c_.change_secondary;
    std::vector<double> taps = rows.size() == 1 ? rows[0] : rows[k];
    for (double& v : taps) v *= c_.change_gain;
    make_path(changed_[k], taps, c_.secondary_delay + c_.change_delay);
  }
  if (coupled)
    for (std::size_t lk = 0; lk < n * n; ++lk) make_path(secondary_[lk], c_.secondary_matrix[lk], c_.secondary_delay);
  yv_.assign(n, 0.0);
}

std::vector<double> Room::secondary_response_after(std::size_t k) const {
  if (changed_.empty()) return secondary_response(k);
  std::vector<double> out(changed_[k].d, 0.0);
  out.insert(out.end(), changed_[k].taps.begin(), changed_[k].taps.end());
  return out;
}

void Room::make_path(Path& p, const std::vector<double>& taps, std::size_t delay) {
  p.taps = taps;
  p.d = delay;
  p.fir_state.assign(dsp::Fir<double>::state_size(taps.size()), 0.0);
  p.delay_state.assign(dsp::DelayLine<double>::storage_size(delay + 1), 0.0);
  p.fir = dsp::Fir<double>(std::span<const double>(p.taps), std::span<double>(p.fir_state));
  p.delay = dsp::DelayLine<double>(std::span<double>(p.delay_state), delay + 1);
}

std::vector<double> Room::primary_response(std::size_t k) const {
  std::vector<double> out(primary_[k].d, 0.0);
  out.insert(out.end(), primary_[k].taps.begin(), primary_[k].taps.end());
  return out;
}

std::vector<double> Room::secondary_response(std::size_t k) const {
  if (c_.coupled()) return secondary_response(k, k);
  std::vector<double> out(secondary_[k].d, 0.0);
  out.insert(out.end(), secondary_[k].taps.begin(), secondary_[k].taps.end());
  return out;
}

std::vector<double> Room::secondary_response(std::size_t l, std::size_t k) const {
  if (!c_.coupled()) return l == k ? secondary_response(k) : std::vector<double>{};
  const Path& p = secondary_[l * c_.nodes + k];
  std::vector<double> out(p.d, 0.0);
  out.insert(out.end(), p.taps.begin(), p.taps.end());
  return out;
}

ANC_REALTIME void Room::process(std::span<const float* const> y, std::span<float* const> x, std::span<float* const> e,
                                std::size_t frames, RoomBlock& b) noexcept {
  b = RoomBlock{};
  b.block = block_;
  b.frames = static_cast<std::uint32_t>(frames);
  const bool inject = block_ == c_.nan_block;
  b.nan_injected = inject;
  if (c_.coupled()) {
    process_coupled(y, x, e, frames, b);
    ++block_;
    time_ += frames;
    return;
  }
  for (std::size_t k = 0; k < c_.nodes; ++k) {
    double d2 = 0, e2 = 0, y2 = 0, peak = 0;
    for (std::size_t i = 0; i < frames; ++i) {
      const double s = sources_[k].next();
      const double xv = s + (c_.sensor_noise > 0 ? c_.sensor_noise * sensor_[k].gaussian() : 0.0);
      const double d = primary_[k].step(s);
      double yv = y[k][i];
      if (!std::isfinite(yv)) {
        yv = 0.0;
        ++b.nonfinite_y;
      }
      // Both paths hear every y, so the new one has its history at the change.
      double sy = secondary_[k].step(yv);
      if (!changed_.empty()) {
        const double sy_new = changed_[k].step(yv);
        if (time_ + i >= change_sample_) sy = sy_new;
      }
      const double ev = d - sy;
      x[k][i] = inject ? NAN : static_cast<float>(xv);
      e[k][i] = inject ? NAN : static_cast<float>(ev);
      d2 += d * d;
      e2 += ev * ev;
      y2 += yv * yv;
      peak = std::max(peak, std::abs(yv));
    }
    b.y_peak[k] = peak;
    b.d2[k] = d2;
    b.e2[k] = e2;
    b.y2[k] = y2;
  }
  ++block_;
  time_ += frames;
}

ANC_REALTIME void Room::process_coupled(std::span<const float* const> y, std::span<float* const> x,
                                        std::span<float* const> e, std::size_t frames, RoomBlock& b) noexcept {
  const std::size_t n = c_.nodes;
  const bool inject = b.nan_injected;
  for (std::size_t i = 0; i < frames; ++i) {
    const double s = sources_[0].next();
    const double xv = s + (c_.sensor_noise > 0 ? c_.sensor_noise * sensor_[0].gaussian() : 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      double yv = y[k][i];
      if (!std::isfinite(yv)) {
        yv = 0.0;
        ++b.nonfinite_y;
      }
      yv_[k] = yv;
      b.y2[k] += yv * yv;
      b.y_peak[k] = std::max(b.y_peak[k], std::abs(yv));
    }
    for (std::size_t l = 0; l < n; ++l) {
      const double d = primary_[l].step(s);
      double sy = 0.0;
      for (std::size_t k = 0; k < n; ++k) sy += secondary_[l * n + k].step(yv_[k]);
      const double ev = d - sy;
      x[l][i] = inject ? NAN : static_cast<float>(xv);
      e[l][i] = inject ? NAN : static_cast<float>(ev);
      b.d2[l] += d * d;
      b.e2[l] += ev * ev;
    }
  }
}

RoomStatistics::RoomStatistics(std::size_t nodes, double sample_rate, double interval_seconds, double anc_off_seconds)
    : n_(nodes),
      rate_(sample_rate),
      anc_off_(anc_off_seconds),
      interval_len_(static_cast<std::uint64_t>(interval_seconds * sample_rate)),
      off_d2_(nodes, 0.0),
      y_peak_(nodes, 0.0) {
  cur_.y_peak.assign(n_, 0.0);
  cur_.d2.assign(n_, 0.0);
  cur_.e2.assign(n_, 0.0);
  cur_.y2.assign(n_, 0.0);
}

bool RoomStatistics::add(const RoomBlock& b) {
  nonfinite_y_ += b.nonfinite_y;
  nan_blocks_ += b.nan_injected;
  const double t = seconds();  // at the start of the block
  for (std::size_t k = 0; k < n_; ++k) {
    if (t < anc_off_) off_d2_[k] += b.d2[k];
    cur_.d2[k] += b.d2[k];
    cur_.e2[k] += b.e2[k];
    cur_.y2[k] += b.y2[k];
    cur_.y_peak[k] = std::max(cur_.y_peak[k], b.y_peak[k]);
    y_peak_[k] = std::max(y_peak_[k], b.y_peak[k]);
  }
  if (t < anc_off_) off_samples_ += b.frames;
  samples_ += b.frames;
  interval_samples_ += b.frames;
  if (interval_samples_ < interval_len_) return false;
  cur_.t = seconds();
  for (std::size_t k = 0; k < n_; ++k) {
    cur_.d2[k] /= static_cast<double>(interval_samples_);
    cur_.e2[k] /= static_cast<double>(interval_samples_);
    cur_.y2[k] /= static_cast<double>(interval_samples_);
  }
  timeline_.push_back(cur_);
  std::fill(cur_.d2.begin(), cur_.d2.end(), 0.0);
  std::fill(cur_.e2.begin(), cur_.e2.end(), 0.0);
  std::fill(cur_.y2.begin(), cur_.y2.end(), 0.0);
  std::fill(cur_.y_peak.begin(), cur_.y_peak.end(), 0.0);
  interval_samples_ = 0;
  return true;
}

std::vector<double> RoomStatistics::anc_off_d2() const {
  std::vector<double> out(n_, 0.0);
  if (off_samples_)
    for (std::size_t k = 0; k < n_; ++k) out[k] = off_d2_[k] / static_cast<double>(off_samples_);
  return out;
}

}  // namespace anc
