// SPDX-License-Identifier: Apache-2.0
// The umbrella header for library users: everything of the real-time runtime
// (anc::dsp, anc::platform, anc::engine), the simulator (anc::sim) and the
// files (anc::io). Link anc::anc to get it. The device adapters (anc::audio:
// PortAudio, JACK) are left out so that a program without audio devices needs
// no PortAudio or JACK headers; include anc/audio/... and link anc::audio for
// those.
//
// Firmware and other freestanding builds include the runtime headers they
// need directly (anc/engine/engine_q15.hpp, anc/dsp/...), not this one.
#pragma once

// Signal-processing kernels (header-only).
#include "anc/dsp/decimator.hpp"
#include "anc/dsp/design.hpp"
#include "anc/dsp/fir.hpp"
#include "anc/dsp/q15.hpp"
#include "anc/dsp/random.hpp"
#include "anc/dsp/two_rate_regressor.hpp"

// Real-time primitives.
#include "anc/platform/denormals.hpp"
#include "anc/platform/spsc_queue.hpp"

// The runtime.
#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/network.hpp"

// The simulator.
#include "anc/sim/experiment.hpp"
#include "anc/sim/path_identifier.hpp"
#include "anc/sim/room.hpp"
#include "anc/sim/scenario.hpp"
#include "anc/sim/wiener.hpp"

// Files and the offline pipeline.
#include "anc/io/config.hpp"
#include "anc/io/offline.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/io/taps_file.hpp"
