// SPDX-License-Identifier: Apache-2.0
// The extension module anc._anc; the package anc (python/anc) re-exports it.
#include "bindings.hpp"

#include "anc/io/config_error.hpp"

PYBIND11_MODULE(_anc, m) {
  namespace py = pybind11;
  m.doc() = "Diffusion multi-rate LMS active noise control: engines, configuration, simulator (C++ core).";
  // A configuration error names the file and the key: a ValueError.
  py::register_exception<anc::io::ConfigError>(m, "ConfigError", PyExc_ValueError);
  anc::python::bind_config(m);
  anc::python::bind_engine(m);
  anc::python::bind_sim(m);
}
