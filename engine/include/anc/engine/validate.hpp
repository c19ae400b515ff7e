// SPDX-License-Identifier: Apache-2.0
// The one validator of an EngineConfig, used by Engine<T>, EngineQ15 and the
// configuration parser (anc::io), so a rule and its message live in one
// place. Set-up code: allocates, never on the audio path.
#pragma once

#include <optional>
#include <string>

#include "anc/engine/engine.hpp"

namespace anc {

/// The sample format the configuration is checked for: q15 adds the limits
/// of the fixed-point engine (steps, leakage and ε that Q15 can hold, the
/// weight headroom, diffusion only).
enum class SampleFormat { floating, q15 };

/// What is wrong with a configuration: the config key (dotted, e.g.
/// "filter.mu_fast"; empty when no single key is to blame) and one line
/// that names it.
struct ConfigIssue {
  std::string key;
  std::string message;
};

/// The first issue found, or nothing when the configuration is valid.
std::optional<ConfigIssue> find_config_issue(const EngineConfig& config, SampleFormat format);

/// Throws std::invalid_argument with the issue's message, if there is one.
void validate_config(const EngineConfig& config, SampleFormat format);

}  // namespace anc
