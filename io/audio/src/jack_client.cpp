// SPDX-License-Identifier: Apache-2.0
#include "anc/audio/jack_client.hpp"

#include <jack/jack.h>

#include <cstdlib>
#include <stdexcept>

#include "anc/platform/denormals.hpp"

namespace anc::audio {
namespace {

jack_client_t* jc(void* c) { return static_cast<jack_client_t*>(c); }
jack_port_t* jp(void* p) { return static_cast<jack_port_t*>(p); }

int process_trampoline(jack_nframes_t frames, void* arg) { return static_cast<JackClient*>(arg)->on_process(frames); }
int xrun_trampoline(void* arg) {
  static_cast<JackClient*>(arg)->on_xrun();
  return 0;
}
void shutdown_trampoline(void* arg) { static_cast<JackClient*>(arg)->on_shutdown(); }

}  // namespace

JackClient::JackClient(const std::string& name) {
  jack_status_t status{};
  client_ = jack_client_open(name.c_str(), JackNoStartServer, &status);
  if (!client_)
    throw std::runtime_error(
        "cannot connect to the JACK server (is jackd running? JACK_DEFAULT_SERVER=" +
        std::string(std::getenv("JACK_DEFAULT_SERVER") ? std::getenv("JACK_DEFAULT_SERVER") : "default") + ")");
}

JackClient::~JackClient() {
  if (client_) {
    jack_deactivate(jc(client_));
    jack_client_close(jc(client_));
  }
}

double JackClient::sample_rate() const { return jack_get_sample_rate(jc(client_)); }
std::size_t JackClient::period() const { return jack_get_buffer_size(jc(client_)); }
std::string JackClient::name() const { return jack_get_client_name(jc(client_)); }

std::size_t JackClient::add_input(const std::string& port) {
  if (processor_) throw std::logic_error("JackClient: ports are fixed once active");
  jack_port_t* p = jack_port_register(jc(client_), port.c_str(), JACK_DEFAULT_AUDIO_TYPE, JackPortIsInput, 0);
  if (!p) throw std::runtime_error("cannot register JACK port " + port);
  in_ports_.push_back(p);
  in_buf_.push_back(nullptr);
  return in_ports_.size() - 1;
}

std::size_t JackClient::add_output(const std::string& port) {
  if (processor_) throw std::logic_error("JackClient: ports are fixed once active");
  jack_port_t* p = jack_port_register(jc(client_), port.c_str(), JACK_DEFAULT_AUDIO_TYPE, JackPortIsOutput, 0);
  if (!p) throw std::runtime_error("cannot register JACK port " + port);
  out_ports_.push_back(p);
  out_buf_.push_back(nullptr);
  return out_ports_.size() - 1;
}

std::string JackClient::input_name(std::size_t i) const { return jack_port_name(jp(in_ports_[i])); }
std::string JackClient::output_name(std::size_t i) const { return jack_port_name(jp(out_ports_[i])); }

void JackClient::activate(JackProcessor& p) {
  processor_ = &p;
  jack_set_process_callback(jc(client_), &process_trampoline, this);
  jack_set_xrun_callback(jc(client_), &xrun_trampoline, this);
  jack_on_shutdown(jc(client_), &shutdown_trampoline, this);
  if (jack_activate(jc(client_))) throw std::runtime_error("cannot activate the JACK client");
  active_ = true;
}

void JackClient::deactivate() {
  if (active_) jack_deactivate(jc(client_));
  active_ = false;
}

ANC_REALTIME int JackClient::on_process(std::uint32_t frames) noexcept {
  platform::ScopedNoDenormals no_denormals;
  for (std::size_t i = 0; i < in_ports_.size(); ++i)
    in_buf_[i] = static_cast<const float*>(jack_port_get_buffer(jp(in_ports_[i]), frames));
  for (std::size_t i = 0; i < out_ports_.size(); ++i)
    out_buf_[i] = static_cast<float*>(jack_port_get_buffer(jp(out_ports_[i]), frames));
  processor_->process(in_buf_, out_buf_, frames);
  return 0;
}

std::vector<std::string> JackClient::find_ports(const std::string& pattern, bool inputs) const {
  std::vector<std::string> out;
  if (const char** ports =
          jack_get_ports(jc(client_), pattern.c_str(), nullptr, inputs ? JackPortIsInput : JackPortIsOutput)) {
    for (const char** p = ports; *p; ++p) out.emplace_back(*p);
    jack_free(ports);
  }
  return out;
}

bool JackClient::port_exists(const std::string& port) const {
  return jack_port_by_name(jc(client_), port.c_str()) != nullptr;
}

bool JackClient::connect_only_source(const std::string& src, const std::string& dst) {
  jack_client_t* c = jc(client_);
  jack_port_t* dp = jack_port_by_name(c, dst.c_str());
  if (!dp) return false;
  if (const char** conns = jack_port_get_all_connections(c, dp)) {
    for (const char** q = conns; *q; ++q)
      if (src != *q) jack_disconnect(c, *q, dst.c_str());
    jack_free(conns);
  }
  if (!jack_port_connected_to(jack_port_by_name(c, src.c_str()), dst.c_str()))
    jack_connect(c, src.c_str(), dst.c_str());
  return true;
}

bool JackClient::connect_only_destination(const std::string& src, const std::string& dst) {
  jack_client_t* c = jc(client_);
  jack_port_t* sp = jack_port_by_name(c, src.c_str());
  if (!sp) return false;
  if (const char** conns = jack_port_get_all_connections(c, sp)) {
    for (const char** q = conns; *q; ++q)
      if (dst != *q) jack_disconnect(c, src.c_str(), *q);
    jack_free(conns);
  }
  if (!jack_port_connected_to(sp, dst.c_str())) jack_connect(c, src.c_str(), dst.c_str());
  return true;
}

}  // namespace anc::audio
