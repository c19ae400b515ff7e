// SPDX-License-Identifier: Apache-2.0
#include "anc/audio/audio_stream.hpp"

#include <portaudio.h>
#if __has_include(<pa_jack.h>)
#  include <pa_jack.h>
#  define ANC_HAVE_PA_JACK 1
#endif

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "anc/platform/denormals.hpp"
#include "anc/platform/rt_check.hpp"

namespace anc::audio {
namespace {

// Set once a stream was abandoned: PortAudio's state may then be blocked on a
// lost server, so Pa_Terminate is not called.
std::atomic<bool> g_abandoned{false};

void check(PaError err, const std::string& what) {
  if (err != paNoError) throw std::runtime_error(what + ": " + Pa_GetErrorText(err));
}

int trampoline(const void* in, void* out, unsigned long frames, const PaStreamCallbackTimeInfo*,
               PaStreamCallbackFlags status, void* user) {
  return static_cast<DuplexStream*>(user)->callback(static_cast<const float*>(in), static_cast<float*>(out), frames,
                                                    status);
}

}  // namespace

AudioSystem::AudioSystem(const std::string& client_name) {
#ifdef ANC_HAVE_PA_JACK
  // PortAudio keeps the pointer: the string must outlive Pa_Initialize.
  static std::string name;
  name = client_name;
  PaJack_SetClientName(name.c_str());
#else
  (void)client_name;
#endif
  // PortAudio probes every ALSA device and ALSA prints each failure on
  // stderr; keep that noise out of the tools' one-line error convention.
  std::fflush(stderr);
  const int saved = dup(STDERR_FILENO);
  const int null = open("/dev/null", O_WRONLY);
  if (saved >= 0 && null >= 0) dup2(null, STDERR_FILENO);
  const PaError err = Pa_Initialize();
  if (saved >= 0) {
    dup2(saved, STDERR_FILENO);
    close(saved);
  }
  if (null >= 0) close(null);
  check(err, "PortAudio initialisation");
}

AudioSystem::~AudioSystem() {
  if (!g_abandoned.load()) Pa_Terminate();
}

std::vector<HostApiInfo> AudioSystem::host_apis() const {
  std::vector<HostApiInfo> out;
  const PaHostApiIndex n = Pa_GetHostApiCount();
  for (PaHostApiIndex i = 0; i < n; ++i) {
    const PaHostApiInfo* h = Pa_GetHostApiInfo(i);
    if (!h) continue;
    out.push_back({i, h->name, h->deviceCount, h->defaultInputDevice, h->defaultOutputDevice});
  }
  return out;
}

std::vector<DeviceInfo> AudioSystem::devices() const {
  std::vector<DeviceInfo> out;
  const PaDeviceIndex n = Pa_GetDeviceCount();
  for (PaDeviceIndex i = 0; i < n; ++i) {
    const PaDeviceInfo* d = Pa_GetDeviceInfo(i);
    if (!d) continue;
    const PaHostApiInfo* h = Pa_GetHostApiInfo(d->hostApi);
    out.push_back({i, d->name, h ? h->name : "?", d->maxInputChannels, d->maxOutputChannels, d->defaultSampleRate});
  }
  return out;
}

int AudioSystem::find_device(const std::string& spec, int inputs, int outputs) const {
  const auto devs = devices();
  const auto fits = [&](const DeviceInfo& d) { return d.max_inputs >= inputs && d.max_outputs >= outputs; };
  const auto need = [&](const DeviceInfo& d) {
    return "device " + std::to_string(d.index) + " \"" + d.name + "\" has " + std::to_string(d.max_inputs) +
           " inputs and " + std::to_string(d.max_outputs) + " outputs; " + std::to_string(inputs) + " and " +
           std::to_string(outputs) + " are needed";
  };
  const DeviceInfo* found = nullptr;
  if (spec.empty()) {
    const PaDeviceIndex def = Pa_GetDefaultInputDevice();
    for (const auto& d : devs)
      if (d.index == def && fits(d)) return d.index;
    for (const auto& d : devs)
      if (fits(d)) return d.index;
    throw std::runtime_error("no audio device has " + std::to_string(inputs) + " inputs and " +
                             std::to_string(outputs) + " outputs (see `anc devices`)");
  }
  char* end = nullptr;
  const long idx = std::strtol(spec.c_str(), &end, 10);
  if (end && *end == '\0') {
    for (const auto& d : devs)
      if (d.index == idx) found = &d;
    if (!found) throw std::runtime_error("--device " + spec + ": no device with that index (see `anc devices`)");
  } else {
    for (const auto& d : devs)
      if (d.name == spec) found = &d;
    if (!found) {
      for (const auto& d : devs) {
        if (d.name.find(spec) == std::string::npos) continue;
        if (found) throw std::runtime_error("--device \"" + spec + "\" matches several devices (see `anc devices`)");
        found = &d;
      }
    }
    if (!found) throw std::runtime_error("--device \"" + spec + "\": no such device (see `anc devices`)");
  }
  if (!fits(*found)) throw std::runtime_error("--device " + spec + ": " + need(*found));
  return found->index;
}

DuplexStream::DuplexStream(const AudioSystem&, const StreamOptions& options, BlockProcessor& processor)
    : options_(options),
      processor_(processor),
      in_planar_(static_cast<std::size_t>(options.inputs) * options.max_frames, 0.f),
      out_planar_(static_cast<std::size_t>(options.outputs) * options.max_frames, 0.f),
      records_(options.record_capacity) {
  if (options.inputs < 1 || options.outputs < 1) throw std::runtime_error("a duplex stream needs inputs and outputs");
  const PaDeviceInfo* info = Pa_GetDeviceInfo(options.device);
  if (!info) throw std::runtime_error("audio device " + std::to_string(options.device) + " does not exist");
  PaStreamParameters in{};
  in.device = options.device;
  in.channelCount = options.inputs;
  in.sampleFormat = paFloat32;
  in.suggestedLatency = info->defaultLowInputLatency;
  PaStreamParameters out{};
  out.device = options.device;
  out.channelCount = options.outputs;
  out.sampleFormat = paFloat32;
  out.suggestedLatency = info->defaultLowOutputLatency;
  const unsigned long fpb =
      options.frames_per_block ? static_cast<unsigned long>(options.frames_per_block) : paFramesPerBufferUnspecified;
  PaStream* s = nullptr;
  check(Pa_OpenStream(&s, &in, &out, options.sample_rate, fpb, paClipOff, &trampoline, this),
        "opening \"" + std::string(info->name) + "\" at " + std::to_string(options.sample_rate) + " Hz with " +
            std::to_string(options.inputs) + " inputs, " + std::to_string(options.outputs) + " outputs");
  stream_ = s;
  if (const PaStreamInfo* si = Pa_GetStreamInfo(s)) {
    input_latency_ = si->inputLatency;
    output_latency_ = si->outputLatency;
  }
}

DuplexStream::~DuplexStream() {
  if (!stream_) return;
  bool stopped = false;
  try {
    stopped = stop(2.0);
  } catch (const std::runtime_error&) {
    stopped = false;
  }
  if (!stopped) {
    abandon();
    return;
  }
  Pa_CloseStream(static_cast<PaStream*>(stream_));
}

void DuplexStream::abandon() noexcept {
  abandoned_ = true;
  g_abandoned.store(true);
}

void DuplexStream::start() { check(Pa_StartStream(static_cast<PaStream*>(stream_)), "starting the audio stream"); }

bool DuplexStream::stop(double timeout_s) {
  if (abandoned_) return false;
  PaStream* s = static_cast<PaStream*>(stream_);
  if (Pa_IsStreamStopped(s) != 0) return true;
  // The helper thread owns a share of the state, so it may outlive this call
  // (and this object) when the deadline passes.
  struct Pending {
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    PaError err = paNoError;
  };
  auto pending = std::make_shared<Pending>();
  std::thread([pending, s] {
    const PaError err = Pa_StopStream(s);
    const std::lock_guard<std::mutex> lock(pending->m);
    pending->err = err;
    pending->done = true;
    pending->cv.notify_one();
  }).detach();
  std::unique_lock<std::mutex> lock(pending->m);
  if (!pending->cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return pending->done; })) {
    abandon();
    return false;
  }
  check(pending->err, "stopping the audio stream");
  return true;
}

bool DuplexStream::active() const { return !abandoned_ && Pa_IsStreamActive(static_cast<PaStream*>(stream_)) == 1; }

ANC_REALTIME int DuplexStream::callback(const float* in, float* out, unsigned long frames,
                                        unsigned long status) noexcept {
  platform::rt_enter();
  const auto t0 = std::chrono::steady_clock::now();
  {
    platform::ScopedNoDenormals no_denormals;
    const std::size_t ni = static_cast<std::size_t>(options_.inputs);
    const std::size_t no = static_cast<std::size_t>(options_.outputs);
    const std::size_t stride = options_.max_frames;
    const std::size_t n = frames;
    if (n > stride || !in || !out) {
      if (out)
        for (std::size_t i = 0; i < n * no; ++i) out[i] = 0.f;
      oversize_.fetch_add(1, std::memory_order_relaxed);
    } else {
      float* planar_in = in_planar_.data();
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t c = 0; c < ni; ++c) planar_in[c * stride + i] = in[i * ni + c];
      processor_.process({planar_in, stride}, {out_planar_.data(), stride}, n);
      const float* planar_out = out_planar_.data();
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t c = 0; c < no; ++c) out[i * no + c] = planar_out[c * stride + i];
    }
  }
  constexpr unsigned long kXrun = paInputUnderflow | paInputOverflow | paOutputUnderflow | paOutputOverflow;
  if (status & kXrun) xruns_.fetch_add(1, std::memory_order_relaxed);
  CallbackRecord r;
  r.index = callbacks_.fetch_add(1, std::memory_order_relaxed);
  r.frames = static_cast<std::uint32_t>(frames);
  r.status = static_cast<std::uint32_t>(status);
  r.us = std::chrono::duration<float, std::micro>(std::chrono::steady_clock::now() - t0).count();
  if (!records_.try_push(r)) dropped_.fetch_add(1, std::memory_order_relaxed);
  platform::rt_exit();
  return paContinue;
}

}  // namespace anc::audio
