// SPDX-License-Identifier: Apache-2.0
// anc.Engine: Engine<float>, Engine<double> or EngineQ15 on (nodes, frames)
// NumPy arrays, without copies, with the GIL released while it processes.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>

#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "bindings.hpp"

namespace anc::python {
namespace {

template <class S>
const char* dtype_name() {
  if constexpr (std::is_same_v<S, float>) return "float32";
  if constexpr (std::is_same_v<S, double>) return "float64";
  return "int16";
}

/// A checked (nodes, frames) planar array: rows at a stride, frames contiguous.
/// It borrows the caller's array (alive for the call).
template <class S>
struct Planar {
  S* data = nullptr;
  std::size_t frames = 0, stride = 0;  // stride in samples
  const char* begin() const { return reinterpret_cast<const char*>(data); }
  const char* end(std::size_t nodes) const {
    return reinterpret_cast<const char*>(data + (nodes - 1) * stride + frames);
  }
};

/// Whether `obj` is a NumPy array of exactly S in native byte order. Reads the
/// array's descriptor directly: this runs four times per process() call.
template <class S>
bool is_array_of(py::handle obj) {
  if (!py::detail::npy_api::get().PyArray_Check_(obj.ptr())) return false;
  const auto* descr = py::detail::array_descriptor_proxy(py::detail::array_proxy(obj.ptr())->descr);
  return descr->type_num == py::detail::npy_format_descriptor<S>::value && descr->byteorder != '>';
}

/// Checks `obj` as the argument `name`: the kernel's dtype (TypeError), two
/// dimensions with `nodes` rows and contiguous frames (ValueError). Any row
/// stride works (a slice of columns of a bigger array is not copied).
template <class S>
Planar<S> planar(py::handle obj, const char* name, std::size_t nodes, bool writable, const char* kernel) {
  if (!is_array_of<S>(obj)) {
    const std::string got = py::isinstance<py::array>(obj)
                                ? "dtype " + std::string(py::str(py::reinterpret_borrow<py::array>(obj).dtype()))
                                : "a " + std::string(py::str(obj.get_type().attr("__name__")));
    throw py::type_error(std::string(name) + " must be a numpy array of " + dtype_name<S>() + " for kernel " + kernel +
                         ", got " + got);
  }
  const auto* a = py::detail::array_proxy(obj.ptr());
  if (a->nd != 2 || static_cast<std::size_t>(a->dimensions[0]) != nodes)
    throw py::value_error(std::string(name) + " must have shape (nodes, frames) = (" + std::to_string(nodes) +
                          ", frames), got " + std::string(py::str(obj.attr("shape"))));
  Planar<S> p;
  p.frames = static_cast<std::size_t>(a->dimensions[1]);
  const auto item = static_cast<py::ssize_t>(sizeof(S));
  if ((p.frames > 1 && a->strides[1] != item) || (nodes > 1 && (a->strides[0] < 0 || a->strides[0] % item != 0)))
    throw py::value_error(std::string(name) +
                          " must have contiguous frames (a C-contiguous array or a slice of its columns); "
                          "use numpy.ascontiguousarray");
  if (writable && !(a->flags & py::detail::npy_api::NPY_ARRAY_WRITEABLE_))
    throw py::value_error(std::string(name) + " is read-only");
  p.stride = nodes > 1 ? static_cast<std::size_t>(a->strides[0] / item) : p.frames;
  if (writable && nodes > 1 && p.stride < p.frames) throw py::value_error(std::string(name) + ": its rows overlap");
  p.data = reinterpret_cast<S*>(a->data);
  return p;
}

/// The first non-finite sample of a float block, or false.
template <class S>
bool find_nonfinite(const Planar<S>& p, std::size_t nodes, std::size_t& node, std::size_t& frame) {
  for (std::size_t k = 0; k < nodes; ++k)
    for (std::size_t i = 0; i < p.frames; ++i)
      if (!std::isfinite(p.data[k * p.stride + i])) {
        node = k;
        frame = i;
        return true;
      }
  return false;
}

/// After a block in which the watchdog fired: raises ValueError naming the
/// first NaN or Inf of x or d, if there is one (the trip was then the
/// engine's own non-finite-input handling, not a diverged node).
template <class S>
void raise_if_nonfinite(const Planar<S>& x, const Planar<S>& d, std::size_t nodes) {
  for (const auto& [p, name] : {std::pair{&x, "x"}, std::pair{&d, "d"}}) {
    std::size_t k = 0, i = 0;
    if (!find_nonfinite(*p, nodes, k, i)) continue;
    throw py::value_error(std::string(name) + "[" + std::to_string(k) + ", " + std::to_string(i) + "] is " +
                          (std::isnan(p->data[k * p->stride + i]) ? "NaN" : "infinite") +
                          " (inputs must be finite; the block was processed with it as 0 and node " +
                          std::to_string(k) + " reset, counted in watchdog_resets)");
  }
}

template <class S>
bool overlap(const Planar<S>& a, const Planar<S>& b, std::size_t nodes) {
  return a.begin() < b.end(nodes) && b.begin() < a.end(nodes);
}

/// The engine of one kernel: Engine<float>, Engine<double> or EngineQ15.
template <class S>
using EngineOf = std::conditional_t<std::is_floating_point_v<S>, Engine<S>, EngineQ15>;

class PyEngine {
 public:
  PyEngine(const Config& c, const std::optional<std::string>& kernel) : config_(c) {
    kind_ = kernel ? parse_kernel_arg(*kernel) : c.run.kernel;
    EngineConfig ec = c.run.engine;
    ec.q15_post_shift = c.run.post_shift;
    try {
      switch (kind_) {
        case io::Kernel::f32:
          engine_ = std::make_unique<Engine<float>>(ec);
          break;
        case io::Kernel::f64:
          engine_ = std::make_unique<Engine<double>>(ec);
          break;
        case io::Kernel::q15:
          engine_ = std::make_unique<EngineQ15>(ec);
          break;
      }
    } catch (const std::invalid_argument& e) {
      throw py::value_error(c.run.source + ": " + e.what());  // names the key
    }
  }

  py::tuple process(py::handle x, py::handle d, py::handle out) {
    switch (kind_) {
      case io::Kernel::f32:
        return process_as<float>(x, d, out);
      case io::Kernel::f64:
        return process_as<double>(x, d, out);
      case io::Kernel::q15:
        return process_as<std::int16_t>(x, d, out);
    }
    throw std::logic_error("kernel");
  }

  /// The C++ engine alone on the same blocks (the overhead benchmark's
  /// reference, python/benchmarks/overhead.py): process() over `block`-frame
  /// blocks of x, d into e, y in a C++ loop; returns the seconds it took.
  double time_blocks(py::handle x, py::handle d, py::handle e, py::handle y, std::size_t block) {
    switch (kind_) {
      case io::Kernel::f32:
        return time_blocks_as<float>(x, d, e, y, block);
      case io::Kernel::f64:
        return time_blocks_as<double>(x, d, e, y, block);
      case io::Kernel::q15:
        return time_blocks_as<std::int16_t>(x, d, e, y, block);
    }
    throw std::logic_error("kernel");
  }

  void reset() {
    Busy b(busy_);
    std::visit([](auto& e) { e->reset(); }, engine_);
  }

  py::tuple weights(std::size_t k) {
    Busy b(busy_);
    if (k >= nodes())
      throw py::index_error("node " + std::to_string(k) + " out of range (nodes = " + std::to_string(nodes()) + ")");
    return std::visit(
        [k](auto& e) {
          const auto w = e->fast_weights(k), h = e->slow_weights(k);
          using T = typename decltype(w)::value_type;
          return py::make_tuple(py::array_t<T>(w.size(), w.data()), py::array_t<T>(h.size(), h.data()));
        },
        engine_);
  }

  std::vector<std::uint32_t> watchdog_resets() const {
    std::vector<std::uint32_t> r(nodes());
    std::visit(
        [&](auto& e) {
          for (std::size_t k = 0; k < r.size(); ++k) r[k] = e->watchdog_resets(k);
        },
        engine_);
    return r;
  }
  std::uint64_t samples_processed() const {
    return std::visit([](auto& e) { return e->samples_processed(); }, engine_);
  }
  std::string kernel() const { return io::to_string(kind_); }
  std::string kernel_name() const {
    return std::visit(
        [](auto& e) -> std::string {
          if constexpr (std::is_same_v<std::decay_t<decltype(*e)>, EngineQ15>) {
            return "q15";
          } else {
            return e->kernel_name();
          }
        },
        engine_);
  }
  double weight_lsb() const {
    if (const auto* q = std::get_if<std::unique_ptr<EngineQ15>>(&engine_)) return (*q)->weight_lsb();
    return 1.0;
  }
  std::size_t nodes() const { return config_.run.engine.nodes; }
  const Config& config() const { return config_; }

 private:
  /// process(), weights() and reset() from two threads at once would race on
  /// the engine's state: the second one raises instead.
  struct Busy {
    explicit Busy(std::atomic<bool>& f) : flag(f) {
      if (flag.exchange(true)) throw std::runtime_error("anc.Engine is in use by another thread (process())");
    }
    ~Busy() { flag.store(false); }
    std::atomic<bool>& flag;
  };

  template <class E>
  std::uint64_t total_resets(const E& engine) const {
    std::uint64_t t = 0;
    for (std::size_t k = 0; k < nodes(); ++k) t += engine.watchdog_resets(k);
    return t;
  }

  static io::Kernel parse_kernel_arg(const std::string& name) {
    try {
      return io::parse_kernel(name);
    } catch (const std::invalid_argument&) {
      throw py::value_error("kernel must be one of f32, f64, q15, got '" + name + "'");
    }
  }

  template <class S>
  py::tuple process_as(py::handle x_obj, py::handle d_obj, py::handle out) {
    const std::size_t n = nodes();
    const char* kname = io::to_string(kind_);
    const Planar<S> x = planar<S>(x_obj, "x", n, false, kname);
    const Planar<S> d = planar<S>(d_obj, "d", n, false, kname);
    if (d.frames != x.frames)
      throw py::value_error("x and d must have the same number of frames, got " + std::to_string(x.frames) + " and " +
                            std::to_string(d.frames));
    py::tuple result;  // out itself, or a new (e, y)
    if (out.is_none()) {
      result = py::make_tuple(py::array_t<S>({n, x.frames}), py::array_t<S>({n, x.frames}));
    } else {
      if (!PyTuple_Check(out.ptr()) || PyTuple_GET_SIZE(out.ptr()) != 2)
        throw py::type_error("out must be a tuple (e, y) of two arrays");
      result = py::reinterpret_borrow<py::tuple>(out);
    }
    const py::handle e_obj = PyTuple_GET_ITEM(result.ptr(), 0), y_obj = PyTuple_GET_ITEM(result.ptr(), 1);
    const Planar<S> e = planar<S>(e_obj, "out[0] (e)", n, true, kname);
    const Planar<S> y = planar<S>(y_obj, "out[1] (y)", n, true, kname);
    if (e.frames != x.frames || y.frames != x.frames)
      throw py::value_error("out arrays must have shape (" + std::to_string(n) + ", " + std::to_string(x.frames) + ")");
    if (x.frames > 0 &&
        (overlap(e, y, n) || overlap(e, x, n) || overlap(e, d, n) || overlap(y, x, n) || overlap(y, d, n)))
      throw py::value_error("out arrays must not overlap each other or the inputs");

    BlockIo<S> io;
    io.frames = x.frames;
    io.x = {x.data, x.stride};
    io.d = {d.data, d.stride};
    io.e = {e.data, e.stride};
    io.y = {y.data, y.stride};
    auto& engine = *std::get<std::unique_ptr<EngineOf<S>>>(engine_);
    // A NaN or Inf input is found by the engine itself as it copies the
    // block into its histories (it takes the sample as 0 and resets the
    // node, a watchdog trip): no second pass over x and d here. Only when a
    // trip happened are the inputs searched for the sample to name. The
    // counters only move inside process(), so the last call's total is the
    // total before this one.
    {
      Busy b(busy_);
      py::gil_scoped_release release;
      if (io.frames > 0) engine.process(io);
    }
    const std::uint64_t trips = total_resets(engine);
    if (trips != resets_seen_) {
      resets_seen_ = trips;
      if constexpr (std::is_floating_point_v<S>) raise_if_nonfinite(x, d, n);
    }
    return result;
  }

  template <class S>
  double time_blocks_as(py::handle x_obj, py::handle d_obj, py::handle e_obj, py::handle y_obj, std::size_t block) {
    const std::size_t n = nodes();
    const char* kname = io::to_string(kind_);
    const Planar<S> x = planar<S>(x_obj, "x", n, false, kname), d = planar<S>(d_obj, "d", n, false, kname);
    const Planar<S> e = planar<S>(e_obj, "e", n, true, kname), y = planar<S>(y_obj, "y", n, true, kname);
    if (block < 1 || d.frames != x.frames || e.frames != x.frames || y.frames != x.frames)
      throw py::value_error("time_blocks: x, d, e, y of one shape and block >= 1");
    auto& engine = *std::get<std::unique_ptr<EngineOf<S>>>(engine_);
    Busy b(busy_);
    py::gil_scoped_release release;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i + block <= x.frames; i += block) {
      BlockIo<S> io;
      io.frames = block;
      io.x = {x.data + i, x.stride};
      io.d = {d.data + i, d.stride};
      io.e = {e.data + i, e.stride};
      io.y = {y.data + i, y.stride};
      engine.process(io);
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  Config config_;
  io::Kernel kind_ = io::Kernel::f32;
  std::variant<std::unique_ptr<Engine<float>>, std::unique_ptr<Engine<double>>, std::unique_ptr<EngineQ15>> engine_;
  std::atomic<bool> busy_{false};
  std::uint64_t resets_seen_ = 0;  // the watchdog resets of all nodes after the last process()
};

}  // namespace

void bind_engine(py::module_& m) {
  py::class_<PyEngine>(m, "Engine", R"(The network engine of a configuration: N nodes of two-rate FxDMLMS
(mode anc_offline: e = d − s ∗ y with the plant paths.secondary).

Engine(config, kernel=None): the kernel is config.kernel unless `kernel`
('f32', 'f64', 'q15') overrides it. Arrays are float32, float64 or int16
(Q15) to match the kernel.)")
      .def(py::init<const Config&, const std::optional<std::string>&>(), py::arg("config"),
           py::arg("kernel") = py::none())
      .def("process", &PyEngine::process, py::arg("x"), py::arg("d"), py::arg("out") = py::none(),
           R"(Processes one block: x (references) and d (primary noise at the error
microphones), each (nodes, frames) of the kernel's dtype. Returns (e, y): the
residual and the controller output, new arrays, or the arrays of
out = (e, y) filled in place. The state carries over between calls, so any
split of a signal into blocks gives the same output as one call.
Inputs are not copied (C-contiguous, or a slice of columns of one). The GIL
is released while the engine runs.
Raises TypeError for a wrong dtype, ValueError for a wrong shape,
non-contiguous frames or a read-only or overlapping out array (nothing is
processed then); RuntimeError if another thread is inside process() of the
same engine. A NaN or Inf input raises ValueError naming the first one after
the block is processed: the engine takes such a sample as 0 and resets the
node (counted in watchdog_resets); the outputs are finite.)")
      .def("_time_blocks", &PyEngine::time_blocks, py::arg("x"), py::arg("d"), py::arg("e"), py::arg("y"),
           py::arg("block"), "Benchmark reference: the C++ engine alone on the same blocks; returns seconds.")
      .def("reset", &PyEngine::reset, "Clears every node's weights and histories (and the simulated plant).")
      .def("weights", &PyEngine::weights, py::arg("k"),
           "(w, h): node k's fast and slow weights (copies; q15: int16 in units of weight_lsb).")
      .def_property_readonly("watchdog_resets", &PyEngine::watchdog_resets,
                             "Watchdog resets per node so far (a node whose output or weights diverged).")
      .def_property_readonly("samples_processed", &PyEngine::samples_processed, "Frames processed since creation.")
      .def_property_readonly("nodes", &PyEngine::nodes, "N")
      .def_property_readonly("kernel", &PyEngine::kernel, "'f32', 'f64' or 'q15'")
      .def_property_readonly("kernel_name", &PyEngine::kernel_name,
                             "The backend the engine runs, e.g. 'soa-avx2' (float) or 'q15'.")
      .def_property_readonly("weight_lsb", &PyEngine::weight_lsb,
                             "q15: the value of one weight unit, 2^(post_shift − 15); float kernels: 1.0")
      .def_property_readonly("config", &PyEngine::config, "The anc.Config it was built from.");
}

}  // namespace anc::python
