// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/image_source.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace anc {
namespace {

void check_room(const ShoeboxRoom& room) {
  for (double l : room.size)
    if (!(l > 0.0) || !std::isfinite(l)) throw std::invalid_argument("room.size: every length must be > 0 m");
  if (!(room.beta >= 0.0 && room.beta <= 1.0)) throw std::invalid_argument("room.beta must be in [0, 1]");
  if (!(room.sample_rate > 0.0)) throw std::invalid_argument("room: the sample rate must be > 0");
  if (!(room.sound_speed > 0.0)) throw std::invalid_argument("room: the speed of sound must be > 0");
}

void check_inside(const ShoeboxRoom& room, const Point3& p, const char* what) {
  for (std::size_t a = 0; a < 3; ++a)
    if (!(p[a] >= 0.0 && p[a] <= room.size[a]))
      throw std::invalid_argument(std::string("room: the ") + what + " is outside the room");
}

/// Hann-windowed sinc at offset t (samples) from the arrival, half-width w.
double windowed_sinc(double t, double w) {
  if (t == 0.0) return 1.0;
  if (std::abs(t) >= w) return 0.0;
  const double pt = std::numbers::pi * t;
  const double win = 0.5 * (1.0 + std::cos(pt / w));
  return win * std::sin(pt) / pt;
}

}  // namespace

std::vector<ImageArrival> image_arrivals(const ShoeboxRoom& room, const Point3& source, const Point3& receiver) {
  check_room(room);
  check_inside(room, source, "source");
  check_inside(room, receiver, "receiver");
  const auto order = static_cast<long>(room.order);
  const long nmax = (order + 1) / 2 + 1;
  std::vector<ImageArrival> out;
  const double to_samples = room.sample_rate / room.sound_speed;
  for (long nx = -nmax; nx <= nmax; ++nx)
    for (long ny = -nmax; ny <= nmax; ++ny)
      for (long nz = -nmax; nz <= nmax; ++nz)
        for (int q = 0; q < 8; ++q) {
          const long n[3] = {nx, ny, nz};
          long reflections = 0;
          double r2 = 0.0;
          for (std::size_t a = 0; a < 3; ++a) {
            const long qa = (q >> a) & 1;
            reflections += std::abs(n[a] - qa) + std::abs(n[a]);
            const double img =
                (1.0 - 2.0 * static_cast<double>(qa)) * source[a] + 2.0 * static_cast<double>(n[a]) * room.size[a];
            r2 += (img - receiver[a]) * (img - receiver[a]);
          }
          if (reflections > order) continue;
          const double r = std::max(std::sqrt(r2), 1e-3);  // a source on the receiver: 1 mm
          const double amp = std::pow(room.beta, static_cast<double>(reflections)) / (4.0 * std::numbers::pi * r);
          out.push_back({r * to_samples, amp, static_cast<std::size_t>(reflections)});
        }
  std::sort(out.begin(), out.end(), [](const ImageArrival& a, const ImageArrival& b) {
    return a.delay != b.delay ? a.delay < b.delay : a.order < b.order;
  });
  return out;
}

std::vector<double> image_source_response(const ShoeboxRoom& room, const Point3& source, const Point3& receiver,
                                          std::size_t taps, const std::string& what) {
  const std::vector<ImageArrival> arrivals = image_arrivals(room, source, receiver);
  const double w = static_cast<double>(std::max<std::size_t>(room.sinc_half_width, 1));
  // The direct path (the earliest arrival) must fit, its whole sinc included.
  const double direct = arrivals.front().delay;
  const auto needed = static_cast<std::size_t>(std::ceil(direct + w));
  if (taps < needed)
    throw std::invalid_argument(what + " = " + std::to_string(taps) + " cuts the direct path (" +
                                std::to_string(direct) + " samples away): needs at least " + std::to_string(needed));
  std::vector<double> h(taps, 0.0);
  for (const ImageArrival& a : arrivals) {
    const double frac = a.delay - std::floor(a.delay);
    if (frac == 0.0) {
      const auto i = static_cast<std::size_t>(a.delay);
      if (i < taps) h[i] += a.amplitude;
      continue;
    }
    const auto lo = static_cast<long>(std::ceil(a.delay - w));
    const auto hi = static_cast<long>(std::floor(a.delay + w));
    for (long i = std::max(lo, 0L); i <= hi && i < static_cast<long>(taps); ++i)
      h[static_cast<std::size_t>(i)] += a.amplitude * windowed_sinc(static_cast<double>(i) - a.delay, w);
  }
  return h;
}

RoomLayout default_room_layout(const ShoeboxRoom& room, const Graph& graph, const Point3& source, double height,
                               double mic_offset, double margin) {
  check_room(room);
  RoomLayout out;
  out.source = source;
  const double cx = 0.5 * room.size[0], cy = 0.5 * room.size[1];
  for (std::size_t k = 0; k < graph.nodes; ++k) {
    const auto& p = graph.positions.at(k);
    const Point3 spk{margin + p[0] * (room.size[0] - 2.0 * margin), margin + p[1] * (room.size[1] - 2.0 * margin),
                     height};
    double dx = cx - spk[0], dy = cy - spk[1];
    const double norm = std::hypot(dx, dy);
    if (norm > 1e-9) {
      dx /= norm;
      dy /= norm;
    } else {
      dx = 1.0;
      dy = 0.0;
    }
    out.speakers.push_back(spk);
    out.mics.push_back({spk[0] + mic_offset * dx, spk[1] + mic_offset * dy, height});
  }
  check_inside(room, source, "source");
  return out;
}

RoomPaths room_paths(const ShoeboxRoom& room, const RoomLayout& layout, std::size_t primary_taps,
                     std::size_t secondary_taps, std::size_t primary_delay, double coupling) {
  if (!(coupling >= 0.0 && coupling <= 1.0)) throw std::invalid_argument("room.coupling must be in [0, 1]");
  const std::size_t n = layout.mics.size();
  if (layout.speakers.size() != n) throw std::invalid_argument("room: one loudspeaker and one mic per node");
  RoomPaths out;
  for (std::size_t l = 0; l < n; ++l) {
    std::vector<double> p = image_source_response(room, layout.source, layout.mics[l], primary_taps,
                                                  "room.primary_taps (source -> mic " + std::to_string(l) + ")");
    p.insert(p.begin(), primary_delay, 0.0);
    out.primary.push_back(std::move(p));
  }
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<double> s = image_source_response(
          room, layout.speakers[k], layout.mics[l], secondary_taps,
          "room.secondary_taps (speaker " + std::to_string(k) + " -> mic " + std::to_string(l) + ")");
      if (l != k)
        for (double& v : s) v *= coupling;
      out.secondary.push_back(std::move(s));
    }
  return out;
}

}  // namespace anc
