// SPDX-License-Identifier: Apache-2.0
// `anc devices`: PortAudio host APIs and devices (index, name, channels,
// default rate), for choosing `anc live --device`.
#include <cstdio>

#include "anc/audio/audio_stream.hpp"
#include "commands.hpp"

namespace anc::cli {

void add_devices(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("devices", "List audio host APIs and devices (PortAudio)");
  cmd->callback([] {
    audio::AudioSystem system;
    std::printf("host APIs:\n");
    for (const auto& h : system.host_apis())
      std::printf("  %d  %-28s %d device(s), default in %d, out %d\n", h.index, h.name.c_str(), h.device_count,
                  h.default_input, h.default_output);
    std::printf("devices:\n  %5s  %-40s %-28s %4s %4s %8s\n", "index", "name", "host API", "in", "out", "rate");
    for (const auto& d : system.devices())
      std::printf("  %5d  %-40s %-28s %4d %4d %8.0f\n", d.index, d.name.c_str(), d.host_api.c_str(), d.max_inputs,
                  d.max_outputs, d.default_rate);
  });
}

}  // namespace anc::cli
