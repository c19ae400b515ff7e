// SPDX-License-Identifier: Apache-2.0
// The image-source room model (anc/sim/image_source.hpp) against closed
// forms: free space is one delayed 1/(4πr) pulse, order 1 in a shoebox is
// the direct path and the six wall images at their mirror distances, the
// reverberant energy falls with beta, and the responses of a room of nodes
// are a function of the seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "anc/engine/network.hpp"
#include "anc/sim/image_source.hpp"

namespace {

using anc::ImageArrival;
using anc::Point3;
using anc::ShoeboxRoom;

double inv4pir(double r) { return 1.0 / (4.0 * std::numbers::pi * r); }

double energy(const std::vector<double>& h, std::size_t from = 0) {
  double e = 0.0;
  for (std::size_t i = from; i < h.size(); ++i) e += h[i] * h[i];
  return e;
}

// 100 samples per metre: distances of 0.01 m multiples along an axis are
// integer delays.
ShoeboxRoom metre_room() {
  ShoeboxRoom r;
  r.size = {6.0, 4.0, 3.0};
  r.sample_rate = 34300.0;
  r.sound_speed = 343.0;
  return r;
}

TEST(ImageSource, FreeSpaceIsOneDelayedPulseAtIntegerDelay) {
  ShoeboxRoom r = metre_room();
  r.beta = 0.0;  // walls absorb everything: only the direct path
  r.order = 3;
  const Point3 src{1.0, 2.0, 1.5}, rcv{2.5, 2.0, 1.5};  // 1.5 m: 150 samples
  const std::vector<double> h = anc::image_source_response(r, src, rcv, 400);
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (i == 150) {
      EXPECT_NEAR(h[i], inv4pir(1.5), 1e-15);
    } else {
      EXPECT_EQ(h[i], 0.0) << "tap " << i;
    }
  }
}

TEST(ImageSource, FreeSpaceFractionalDelayKeepsGainAndPeak) {
  ShoeboxRoom r;
  r.beta = 0.0;
  r.sample_rate = 16000.0;
  const Point3 src{1.0, 1.0, 1.0}, rcv{2.3, 1.7, 1.4};
  const double dist = std::sqrt(1.3 * 1.3 + 0.7 * 0.7 + 0.4 * 0.4);
  const double delay = dist * 16000.0 / 343.0;
  const std::vector<double> h = anc::image_source_response(r, src, rcv, 256);
  double sum = 0.0;
  for (double v : h) sum += v;
  // The windowed sinc's DC gain is 1 within its truncation: 1 %.
  EXPECT_NEAR(sum, inv4pir(dist), 0.01 * inv4pir(dist));
  const auto peak = static_cast<std::size_t>(std::max_element(h.begin(), h.end()) - h.begin());
  EXPECT_EQ(peak, static_cast<std::size_t>(std::lround(delay)));
  // Nothing outside the sinc's support.
  for (std::size_t i = 0; i < h.size(); ++i)
    if (std::abs(static_cast<double>(i) - delay) >= static_cast<double>(r.sinc_half_width)) {
      EXPECT_EQ(h[i], 0.0);
    }
}

TEST(ImageSource, OrderOneIsDirectPlusSixWallImages) {
  ShoeboxRoom r = metre_room();
  r.beta = 0.7;
  r.order = 1;
  const Point3 src{1.2, 0.9, 1.1}, rcv{4.1, 2.6, 1.7};
  const std::vector<ImageArrival> a = anc::image_arrivals(r, src, rcv);
  ASSERT_EQ(a.size(), 7u);
  // Closed form: the direct distance, and per axis the mirror in wall 0
  // (coordinate −s) and in wall L (2L − s).
  std::vector<double> want;
  const auto dist = [&](const Point3& img) {
    double s = 0.0;
    for (std::size_t i = 0; i < 3; ++i) s += (img[i] - rcv[i]) * (img[i] - rcv[i]);
    return std::sqrt(s);
  };
  want.push_back(dist(src));
  for (std::size_t ax = 0; ax < 3; ++ax) {
    Point3 lo = src, hi = src;
    lo[ax] = -src[ax];
    hi[ax] = 2.0 * r.size[ax] - src[ax];
    want.push_back(dist(lo));
    want.push_back(dist(hi));
  }
  std::sort(want.begin(), want.end());
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_NEAR(a[i].delay, want[i] * 100.0, 1e-9) << i;
    const double amp = (i == 0 ? 1.0 : r.beta) * inv4pir(want[i]);
    EXPECT_NEAR(a[i].amplitude, amp, 1e-12) << i;
    EXPECT_EQ(a[i].order, i == 0 ? 0u : 1u);
  }
  // Order 2 adds the 18 second-order images (6 double reflections on one
  // axis' two walls, 12 pairs on two axes): 25 arrivals in all.
  r.order = 2;
  EXPECT_EQ(anc::image_arrivals(r, src, rcv).size(), 25u);
}

TEST(ImageSource, ResponseHasItsArrivalsAtTheRightDelays) {
  ShoeboxRoom r = metre_room();
  r.beta = 0.6;
  r.order = 1;
  r.sinc_half_width = 4;
  const Point3 src{1.2, 0.9, 1.1}, rcv{4.1, 2.6, 1.7};
  const std::vector<double> h = anc::image_source_response(r, src, rcv, 1200);
  for (const ImageArrival& a : anc::image_arrivals(r, src, rcv)) {
    const auto i = static_cast<std::size_t>(std::lround(a.delay));
    ASSERT_LT(i + 1, h.size());
    // Each arrival is a local maximum of the response (they are far apart
    // compared with the sinc at 100 samples per metre).
    EXPECT_GT(h[i], h[i - 1]) << a.delay;
    EXPECT_GT(h[i], h[i + 1]) << a.delay;
    EXPECT_NEAR(h[i], a.amplitude, 0.4 * a.amplitude) << a.delay;
  }
}

TEST(ImageSource, ReverberantEnergyFallsWithBeta) {
  ShoeboxRoom r;
  r.order = 4;
  r.sample_rate = 16000.0;
  const Point3 src{1.0, 1.5, 1.2}, rcv{4.5, 2.5, 1.6};
  const std::vector<double> direct = [&] {
    ShoeboxRoom f = r;
    f.beta = 0.0;
    return anc::image_source_response(f, src, rcv, 2048);
  }();
  double last = 1e300;
  for (double beta : {0.9, 0.7, 0.5, 0.3, 0.1}) {
    r.beta = beta;
    std::vector<double> h = anc::image_source_response(r, src, rcv, 2048);
    for (std::size_t i = 0; i < h.size(); ++i) h[i] -= direct[i];
    const double e = energy(h);
    EXPECT_LT(e, last) << "beta " << beta;
    EXPECT_GT(e, 0.0);
    last = e;
  }
}

TEST(ImageSource, TapsThatCutTheDirectPathAreAnError) {
  ShoeboxRoom r;
  r.sample_rate = 16000.0;
  const Point3 src{0.5, 0.5, 1.2}, rcv{5.5, 3.5, 1.2};  // 6.4 m: 299 samples
  try {
    (void)anc::image_source_response(r, src, rcv, 256, "room.secondary_taps");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("room.secondary_taps"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW((void)anc::image_source_response(r, src, rcv, 320));
  EXPECT_THROW((void)anc::image_arrivals(r, {7.0, 1.0, 1.0}, rcv), std::invalid_argument);
}

TEST(ImageSource, RoomPathsAreDeterministicForASeedAndScaleCrossPaths) {
  ShoeboxRoom r;
  r.sample_rate = 8000.0;
  const auto paths = [&](std::uint64_t seed, double coupling) {
    const anc::Graph g = anc::make_geometric(5, 0.5, seed);
    const anc::RoomLayout lay = anc::default_room_layout(r, g, {3.0, 2.0, 1.5});
    return anc::room_paths(r, lay, 256, 256, 10, coupling);
  };
  const anc::RoomPaths a = paths(7, 1.0), b = paths(7, 1.0), c = paths(8, 1.0), half = paths(7, 0.5);
  EXPECT_EQ(a.primary, b.primary);
  EXPECT_EQ(a.secondary, b.secondary);
  EXPECT_NE(a.secondary, c.secondary);
  ASSERT_EQ(a.secondary.size(), 25u);
  ASSERT_EQ(a.primary.size(), 5u);
  for (std::size_t l = 0; l < 5; ++l) {
    EXPECT_EQ(a.primary[l].size(), 266u);
    for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(a.primary[l][i], 0.0);
    for (std::size_t k = 0; k < 5; ++k) {
      const auto& full = a.secondary[l * 5 + k];
      const auto& h = half.secondary[l * 5 + k];
      for (std::size_t i = 0; i < full.size(); ++i) EXPECT_EQ(h[i], l == k ? full[i] : 0.5 * full[i]);
    }
    // The own path (mic 0.1 m from its speaker) is the loudest.
    for (std::size_t k = 0; k < 5; ++k)
      if (k != l) {
        EXPECT_GT(energy(a.secondary[l * 5 + l]), energy(a.secondary[l * 5 + k]));
      }
  }
}

}  // namespace
