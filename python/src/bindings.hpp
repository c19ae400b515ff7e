// SPDX-License-Identifier: Apache-2.0
// The pieces of the Python module _anc (python/src), bound in module.cpp.
// Thin: each binds a C++ API of anc::io, anc::engine or anc::sim onto
// NumPy arrays and Python dicts; the package python/anc re-exports them.
#pragma once

#include <pybind11/pybind11.h>

#include <toml++/toml.h>
#include <string>

#include "anc/io/config.hpp"

namespace anc::python {

namespace py = pybind11;

/// anc.Config: a parsed configuration and the TOML table it came from (kept
/// for to_toml / to_dict, as written: relative file keys stay relative to
/// the original file's folder).
struct Config {
  io::RunConfig run;
  toml::table table;
};

/// Parses `table` with io's parser (the same keys, defaults and errors as a
/// file); `name` prefixes the messages.
Config config_from_table(toml::table table, const std::string& name);

void bind_config(py::module_& m);
void bind_engine(py::module_& m);
void bind_sim(py::module_& m);

}  // namespace anc::python
