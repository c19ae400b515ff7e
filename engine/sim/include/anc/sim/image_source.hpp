// SPDX-License-Identifier: Apache-2.0
// The image-source model of a shoebox room (Allen & Berkley 1979), SPEC §12:
// the impulse response from a point source to a point receiver as the sum
// of the direct path and its mirror images in the six walls.
//
// An image is named per axis by (n, q), n integer and q ∈ {0, 1}: its
// coordinate is (1 − 2q)·s + 2nL for the source coordinate s and the room
// length L, and it has |n − q| + |n| reflections on that axis. Its order is
// the total over the three axes; images up to `order` are kept (order 0: the
// direct path; order 1: the direct path and the six first-order images).
// Every wall reflects with the same coefficient beta, so an image of order
// j arrives with amplitude beta^j / (4π r) at the delay r / c, r its
// distance to the receiver. Fractional delays are placed with a windowed
// sinc (Hann window, `sinc_half_width` samples either side); an arrival at
// an integer delay is a single tap. Taps before time 0 and after `taps` are
// dropped (the reverberant tail is truncated), but a response whose direct
// path does not fit is an error (std::invalid_argument), never a silent zero.
//
// The layout of a room of ANC nodes (source, loudspeakers, error mics) and
// the primary and secondary responses of SPEC §12 are built from it; the
// layout is a function of the graph's node positions (its seed), so the
// responses are deterministic for a seed. Set-up code (allocates).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "anc/engine/network.hpp"

namespace anc {

using Point3 = std::array<double, 3>;

struct ShoeboxRoom {
  Point3 size{6.0, 4.0, 3.0};  // Lx, Ly, Lz in m
  double beta = 0.5;           // wall reflection coefficient, 0 <= beta <= 1
  std::size_t order = 2;       // the largest number of reflections of an image
  double sample_rate = 16000.0;
  double sound_speed = 343.0;  // c in m/s
  std::size_t sinc_half_width = 8;
};

/// One arrival of the image-source sum: delay in samples and amplitude.
struct ImageArrival {
  double delay = 0.0;
  double amplitude = 0.0;
  std::size_t order = 0;
};

/// Every image of `room` up to its order, sorted by delay (the direct path
/// first). Throws std::invalid_argument for a point outside the room or a
/// bad room (non-positive size, beta outside [0, 1]).
std::vector<ImageArrival> image_arrivals(const ShoeboxRoom& room, const Point3& source, const Point3& receiver);

/// The impulse response (taps samples) from source to receiver. `what`
/// names the response in the error raised when `taps` cuts its direct path
/// (e.g. "room.secondary_taps (speaker 3 -> mic 5)").
std::vector<double> image_source_response(const ShoeboxRoom& room, const Point3& source, const Point3& receiver,
                                          std::size_t taps, const std::string& what = "taps");

/// The positions of an ANC room (SPEC §12): one noise source, and per node
/// a loudspeaker and an error microphone.
struct RoomLayout {
  Point3 source{};
  std::vector<Point3> speakers, mics;
};

/// The default layout: node k's loudspeaker at the graph position of k in
/// the unit square scaled to the floor plan (margin `margin` m from the
/// walls) at height `height`, its error mic `mic_offset` m from it towards
/// the centre of the floor plan, and the source at `source`.
RoomLayout default_room_layout(const ShoeboxRoom& room, const Graph& graph, const Point3& source, double height = 1.2,
                               double mic_offset = 0.1, double margin = 0.5);

/// The responses of a layout: primary[l] (`primary_delay` zero samples, then
/// the primary_taps of the response source -> mic l) and the secondary
/// matrix s_lk (speaker k -> mic l) in row-major order l, k, each
/// secondary_taps long; every cross path (l != k) scaled by `coupling`.
struct RoomPaths {
  std::vector<std::vector<double>> primary;
  std::vector<std::vector<double>> secondary;  // N² rows, row l·N + k = s_lk
};
RoomPaths room_paths(const ShoeboxRoom& room, const RoomLayout& layout, std::size_t primary_taps,
                     std::size_t secondary_taps, std::size_t primary_delay, double coupling);

}  // namespace anc
