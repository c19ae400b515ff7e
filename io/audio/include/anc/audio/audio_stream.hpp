// SPDX-License-Identifier: Apache-2.0
// PortAudio duplex stream that runs a block processor in the audio callback.
// Target anc::audio (links PortAudio). It knows nothing of the engine: the
// caller hands it a BlockProcessor (tools/anc/engine_processor.hpp adapts the
// engine to it).
//
// Real-time contract of the callback: it flushes denormals
// (ScopedNoDenormals), deinterleaves the device's input into preallocated
// planar buffers, calls BlockProcessor::process(), interleaves the output,
// measures its own duration with the monotonic clock (a vDSO read) and pushes
// one CallbackRecord to a lock-free SPSC queue. It allocates nothing, takes no
// lock, logs nothing and throws nothing; xruns are counted from PortAudio's
// status flags. Everything else (device lookup, open, start, stop) is set-up
// code that may allocate and throws std::runtime_error with PortAudio's
// message.
//
// Deadlines: PortAudio's stop (and close) wait on the JACK server without
// one, so a lost server would block them for good. stop() runs PortAudio's
// stop on a helper thread and waits for it at most its timeout; when that
// passes, or after abandon() (the caller knows the server is gone), the
// stream is abandoned: PortAudio is never called for it again, and neither
// the stream's nor the AudioSystem's destructor calls into PortAudio, so the
// process can write its results and exit.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "anc/dsp/realtime.hpp"
#include "anc/platform/spsc_queue.hpp"

namespace anc::audio {

struct HostApiInfo {
  int index = 0;
  std::string name;
  int device_count = 0;
  int default_input = -1;  // global device index, -1 = none
  int default_output = -1;
};

struct DeviceInfo {
  int index = 0;
  std::string name;
  std::string host_api;
  int max_inputs = 0;
  int max_outputs = 0;
  double default_rate = 0.0;
};

/// PortAudio's lifetime (Pa_Initialize / Pa_Terminate). One per process.
class AudioSystem {
 public:
  /// `client_name` names the JACK client ("anc_live" → ports anc_live:in_1…).
  explicit AudioSystem(const std::string& client_name = "anc");
  ~AudioSystem();
  AudioSystem(const AudioSystem&) = delete;
  AudioSystem& operator=(const AudioSystem&) = delete;

  std::vector<HostApiInfo> host_apis() const;
  std::vector<DeviceInfo> devices() const;

  /// Resolves --device: "" = the default input device if it is duplex with
  /// enough channels, else the first device that has them; a number = that
  /// index; otherwise an exact name, then a unique name substring. Throws
  /// std::runtime_error naming the device and what is missing.
  int find_device(const std::string& spec, int inputs, int outputs) const;
};

/// Planar channels: channel k starts at data + k·stride.
struct PlanarIn {
  const float* data = nullptr;
  std::size_t stride = 0;
};
struct PlanarOut {
  float* data = nullptr;
  std::size_t stride = 0;
};

/// What the callback runs. process() must obey the real-time contract above.
class BlockProcessor {
 public:
  virtual ~BlockProcessor() = default;
  ANC_REALTIME virtual void process(PlanarIn in, PlanarOut out, std::size_t frames) noexcept = 0;
};

/// One record per callback, for the non-real-time side.
struct CallbackRecord {
  std::uint64_t index = 0;  // callback number
  std::uint32_t frames = 0;
  std::uint32_t status = 0;  // PortAudio status flags of this callback
  float us = 0.f;            // duration of the callback body
};

struct StreamOptions {
  int device = -1;  // from AudioSystem::find_device
  double sample_rate = 16000.0;
  int inputs = 2;
  int outputs = 1;
  std::size_t frames_per_block = 0;  // 0 = the host's own period (JACK: its buffer size)
  std::size_t max_frames = 8192;     // planar buffer size; larger callbacks output silence
  std::size_t record_capacity = 8192;
};

class DuplexStream {
 public:
  DuplexStream(const AudioSystem& system, const StreamOptions& options, BlockProcessor& processor);
  ~DuplexStream();
  DuplexStream(const DuplexStream&) = delete;
  DuplexStream& operator=(const DuplexStream&) = delete;

  void start();
  /// Stops the stream (idempotent), waiting at most `timeout_s` seconds for
  /// PortAudio; false when it did not return in time (the stream is then
  /// abandoned). Throws on a PortAudio error.
  bool stop(double timeout_s = 2.0);
  /// Gives the stream up without calling PortAudio (the server is gone).
  void abandon() noexcept;
  bool abandoned() const noexcept { return abandoned_; }
  /// The stream is running (false once it stopped by itself or was abandoned).
  bool active() const;

  platform::SpscQueue<CallbackRecord>& records() noexcept { return records_; }
  std::uint64_t callbacks() const noexcept { return callbacks_.load(std::memory_order_relaxed); }
  std::uint64_t xruns() const noexcept { return xruns_.load(std::memory_order_relaxed); }
  std::uint64_t oversize() const noexcept { return oversize_.load(std::memory_order_relaxed); }
  std::uint64_t dropped_records() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  double sample_rate() const noexcept { return options_.sample_rate; }
  double input_latency() const noexcept { return input_latency_; }
  double output_latency() const noexcept { return output_latency_; }

  /// The C callback's body (public for the trampoline only).
  ANC_REALTIME int callback(const float* in, float* out, unsigned long frames, unsigned long status) noexcept;

 private:
  StreamOptions options_;
  BlockProcessor& processor_;
  std::vector<float> in_planar_, out_planar_;
  platform::SpscQueue<CallbackRecord> records_;
  std::atomic<std::uint64_t> callbacks_{0}, xruns_{0}, oversize_{0}, dropped_{0};
  void* stream_ = nullptr;
  bool abandoned_ = false;
  double input_latency_ = 0.0, output_latency_ = 0.0;
};

}  // namespace anc::audio
