// SPDX-License-Identifier: Apache-2.0
// The [room] of a configuration (io::RoomSettings) resolved into paths by
// the image-source model of anc::sim: primary rows p_l and the coupled
// secondary matrix s_lk (cross paths scaled by room.coupling), the model
// the plant's unless paths.secondary_model_matrix is given. Set-up only.
#pragma once

#include "anc/io/config.hpp"

namespace anc::cli {

/// Fills rc.primary and rc.engine.secondary_matrix from rc.room (no-op
/// without a room) and checks the result; a length that cuts a direct path
/// is a ConfigError naming the key, the speaker and the mic.
void resolve_room(io::RunConfig& rc);

}  // namespace anc::cli
