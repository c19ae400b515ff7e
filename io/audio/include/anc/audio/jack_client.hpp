// SPDX-License-Identifier: Apache-2.0
// A JACK client with planar float ports that runs a JackProcessor in its
// process callback (target anc::audio, which links libjack). Used by
// `anc plant`; the PortAudio stream (audio_stream.hpp) is the engine's side.
//
// Real-time contract of the callback: it flushes denormals, fetches each
// port's buffer (jack_port_get_buffer, no allocation) into preallocated
// pointer arrays and calls JackProcessor::process(); it allocates nothing,
// takes no lock and throws nothing. Xruns and server shutdown are counted /
// flagged through atomics. Everything else (open, ports, activate, graph
// queries and connections) is set-up or control code on a normal thread that
// may allocate and throws std::runtime_error.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "anc/dsp/realtime.hpp"

namespace anc::audio {

/// What the JACK callback runs: `in` and `out` are the registered input and
/// output ports' buffers, in registration order, `frames` samples each.
class JackProcessor {
 public:
  virtual ~JackProcessor() = default;
  ANC_REALTIME virtual void process(std::span<const float* const> in, std::span<float* const> out,
                                    std::size_t frames) noexcept = 0;
};

class JackClient {
 public:
  /// Connects to a running server (never starts one); throws if there is none.
  explicit JackClient(const std::string& name);
  ~JackClient();
  JackClient(const JackClient&) = delete;
  JackClient& operator=(const JackClient&) = delete;

  double sample_rate() const;
  std::size_t period() const;  // the server's buffer size
  std::string name() const;    // the name JACK gave the client (may differ from the requested one)

  /// Registers a port "name:port"; returns its index among the inputs or outputs.
  std::size_t add_input(const std::string& port);
  std::size_t add_output(const std::string& port);
  std::string input_name(std::size_t i) const;  // full name "client:port"
  std::string output_name(std::size_t i) const;

  /// Starts calling `p` (which must outlive deactivate()); ports are fixed from here on.
  void activate(JackProcessor& p);
  void deactivate();  // idempotent

  std::uint64_t xruns() const noexcept { return xruns_.load(std::memory_order_relaxed); }
  bool server_shut_down() const noexcept { return shutdown_.load(); }

  // Graph queries and edits (control thread).
  /// Full names of the ports matching the regular expression `pattern`.
  std::vector<std::string> find_ports(const std::string& pattern, bool inputs) const;
  bool port_exists(const std::string& port) const;
  /// Makes `src` the only source feeding input `dst` (JACK sums its sources);
  /// false if `dst` is gone.
  bool connect_only_source(const std::string& src, const std::string& dst);
  /// Makes `dst` the only destination of output `src`; false if `src` is gone.
  bool connect_only_destination(const std::string& src, const std::string& dst);

  /// The C callbacks' bodies (public for the trampolines only).
  ANC_REALTIME int on_process(std::uint32_t frames) noexcept;
  void on_xrun() noexcept { xruns_.fetch_add(1, std::memory_order_relaxed); }
  void on_shutdown() noexcept { shutdown_.store(true); }

 private:
  void* client_ = nullptr;                   // jack_client_t
  std::vector<void*> in_ports_, out_ports_;  // jack_port_t
  std::vector<const float*> in_buf_;
  std::vector<float*> out_buf_;
  JackProcessor* processor_ = nullptr;
  bool active_ = false;
  std::atomic<std::uint64_t> xruns_{0};
  std::atomic<bool> shutdown_{false};
};

}  // namespace anc::audio
