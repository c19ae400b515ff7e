// SPDX-License-Identifier: Apache-2.0
#include "room_config.hpp"

#include <stdexcept>

#include "anc/sim/image_source.hpp"

namespace anc::cli {

void resolve_room(io::RunConfig& rc) {
  if (!rc.room) return;
  const io::RoomSettings& r = *rc.room;
  ShoeboxRoom room;
  room.size = r.size;
  room.beta = r.beta;
  room.order = r.order;
  room.sample_rate = rc.sample_rate.value_or(16000.0);
  const Point3 source = r.source.value_or(Point3{0.5 * r.size[0], 0.5 * r.size[1], 0.5 * r.size[2]});
  try {
    RoomLayout layout = default_room_layout(room, rc.graph, source);
    if (!r.speakers.empty()) layout.speakers = r.speakers;
    if (!r.mics.empty()) {
      layout.mics = r.mics;
    } else if (!r.speakers.empty()) {  // 0.1 m from each given speaker, towards the centre
      for (std::size_t k = 0; k < layout.speakers.size(); ++k) {
        Point3 m = layout.speakers[k];
        m[0] += m[0] < 0.5 * r.size[0] ? 0.1 : -0.1;
        layout.mics[k] = m;
      }
    }
    RoomPaths paths = room_paths(room, layout, r.primary_taps, r.secondary_taps, r.primary_delay, r.coupling);
    rc.primary = std::move(paths.primary);
    rc.engine.secondary_matrix = std::move(paths.secondary);
  } catch (const std::invalid_argument& e) {
    throw io::ConfigError(rc.source + ": " + e.what());
  }
  io::check_config(rc);
}

}  // namespace anc::cli
