// SPDX-License-Identifier: Apache-2.0
// The one exception of configuration loading (io/config, io/toml_section and
// the live tools' tables). Its message starts with the file name and names
// the key, e.g. "config.toml: filter.mu_fast must be >= 0". Set-up time only.
#pragma once

#include <stdexcept>

namespace anc::io {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace anc::io
