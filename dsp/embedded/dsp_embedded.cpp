// SPDX-License-Identifier: Apache-2.0
// Freestanding build check of dsp/ for Cortex-M (tools/cross-check): one
// translation unit instantiating the Q15 and float kernels with static,
// caller-owned storage. Built with -fno-exceptions -fno-rtti, no heap, no
// iostreams; tools/cross-check asserts the object has no undefined reference
// to an allocator, exception or I/O symbol, and reports its .text size.
#include <cstddef>
#include <cstdint>
#include <span>

#include "anc/dsp/decimator.hpp"
#include "anc/dsp/fir.hpp"
#include "anc/dsp/kernels.hpp"
#include "anc/dsp/q15.hpp"
#include "anc/dsp/q15_combine.hpp"
#include "anc/dsp/q15_decimator.hpp"
#include "anc/dsp/q15_fir.hpp"
#include "anc/dsp/q15_lms.hpp"
#include "anc/dsp/q15_two_rate_regressor.hpp"
#include "anc/dsp/two_rate_regressor.hpp"

namespace {

using anc::dsp::q15_t;
constexpr std::size_t kM1 = 16, kM2 = 8, kLd = 33, kLs = 8, kDelta = 2;
constexpr anc::dsp::TwoRateShape kShape{kM1, kM2, kDelta, 0, kLd, kLs};

q15_t q_dec[kLd], q_model[kLs], q_w[kM1], q_h[kM2];
q15_t q_fir_state[anc::dsp::FirQ15::state_size(kLs)];
q15_t q_reg_state[512];
float f_dec[kLd], f_model[kLs], f_w[kM1], f_h[kM2];
float f_fir_state[anc::dsp::Fir<float>::state_size(kLs)];
float f_reg_state[512];

}  // namespace

/// One Q15 node step: regressor, output, plant, adapt (plain and NLMS), combine.
extern "C" std::int16_t anc_q15_node_step(std::int16_t x, std::int16_t d, std::int16_t mu, int normalized) {
  static anc::dsp::TwoRateRegressorQ15 reg(kShape, q_dec, q_model, q_reg_state);
  static anc::dsp::FirQ15 plant(q_model, q_fir_state);
  reg.step(x, x);
  const q15_t y = anc::dsp::lms_output_q15(q_w, reg.fast(), kM1, q_h, reg.slow(), kM2, 2);
  const q15_t e = anc::dsp::sub_sat_q15(d, plant.step(y));
  const std::int64_t power =
      anc::dsp::energy_q15(reg.filtered_fast(), kM1) + anc::dsp::energy_q15(reg.filtered_slow(), kM2);
  const auto st = normalized ? anc::dsp::nlms_step_q15(mu, e, power, 1024, 0, 2) : anc::dsp::lms_step_q15(mu, e, 0, 2);
  anc::dsp::lms_update_q15_fast(q_w, q_w, reg.filtered_fast(), kM1, st);
  anc::dsp::lms_update_q15_fast(q_h, q_h, reg.filtered_slow(), kM2, st);
  static q15_t phi[2 * kM1], out[kM1];
  static const std::uint32_t idx[2] = {0, 1};
  static const std::int32_t c[2] = {16384, 16384};
  anc::dsp::combine_q15(out, kM1, phi, kM1, idx, c, 2);
  return e;
}

extern "C" std::size_t anc_q15_decimate(const std::int16_t* in, std::size_t n, std::int16_t* out) {
  static q15_t state[anc::dsp::DecimatorQ15::state_size(kLd)];
  static anc::dsp::DecimatorQ15 dec(q_dec, kDelta, 1, state);
  return dec.process({in, n}, {out, anc::dsp::DecimatorQ15::max_outputs(n, kDelta)});
}

/// The float path: same node step in f32.
extern "C" float anc_f32_node_step(float x, float d, float mu) {
  static anc::dsp::TwoRateRegressor<float> reg(kShape, f_dec, f_model, f_reg_state);
  static anc::dsp::Fir<float> plant(f_model, f_fir_state);
  reg.step(x, x);
  const float y = anc::dsp::dot(f_w, reg.fast(), kM1) + anc::dsp::dot(f_h, reg.slow(), kM2);
  const float e = d - plant.step(y);
  anc::dsp::lms_adapt(f_w, f_w, reg.filtered_fast(), 1.0f, mu * e, kM1);
  anc::dsp::lms_adapt(f_h, f_h, reg.filtered_slow(), 1.0f, mu * e, kM2);
  return e;
}

extern "C" std::size_t anc_f32_decimate(const float* in, std::size_t n, float* out) {
  static float state[anc::dsp::PolyphaseDecimator<float>::state_size(kLd)];
  static anc::dsp::PolyphaseDecimator<float> dec(f_dec, kDelta, 1, state);
  return dec.process({in, n}, {out, anc::dsp::PolyphaseDecimator<float>::max_outputs(n, kDelta)});
}
