// SPDX-License-Identifier: Apache-2.0
// The wire format of the node exchange (anc/net/wire.hpp): a valid message
// round-trips exactly; every malformed class is rejected with its own
// reason and never fills the values (truncated at every length, oversized,
// bad magic, wrong version, unknown kind, corrupted bytes at every offset,
// wrong sizes and sample type, NaN/Inf payloads, unknown or own sender,
// another target); random bytes never decode.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "anc/net/wire.hpp"

using namespace anc::net;

namespace {

WireExpect expect_for(std::uint32_t self) {
  WireExpect x;
  x.self = self;
  x.m1 = 5;
  x.m2 = 3;
  x.type = SampleType::f64;
  x.sender_ok = {1, 1, 0, 1};  // node 2 is no neighbour
  return x;
}

std::vector<unsigned char> estimate(std::uint32_t sender, std::uint64_t step, const std::vector<double>& v,
                                    std::uint32_t m1 = 5, std::uint32_t m2 = 3) {
  WireHeader h;
  h.kind = MsgKind::estimate;
  h.sender = sender;
  h.step = step;
  h.m1 = m1;
  h.m2 = m2;
  std::vector<unsigned char> out;
  encode<double>(h, v.data(), out);
  return out;
}

/// Rewrites the checksum after a deliberate change, so that the decoder's
/// other checks are what rejects it.
void reseal(std::vector<unsigned char>& b) {
  const std::uint32_t c = fnv1a(b.data(), b.size() - kWireTrailer);
  std::memcpy(b.data() + b.size() - kWireTrailer, &c, 4);
}

Reject decode_d(const std::vector<unsigned char>& b, const WireExpect& x, std::vector<double>& out) {
  WireHeader h;
  out.assign(8, -7.0);
  return decode<double>(b, x, h, out.data());
}

const std::vector<double> kValues{0.5, -1.25, 3e-9, 7.0, -0.0, 1e300, -2.5, 0.125};

}  // namespace

TEST(Wire, EstimateRoundTripsExactly) {
  const auto b = estimate(1, 123456789012ull, kValues);
  EXPECT_EQ(b.size(), kWireHeader + 8 * 8 + kWireTrailer);
  WireHeader h;
  std::vector<double> out(8);
  ASSERT_EQ(decode<double>(b, expect_for(0), h, out.data()), Reject::ok);
  EXPECT_EQ(h.kind, MsgKind::estimate);
  EXPECT_EQ(h.sender, 1u);
  EXPECT_EQ(h.step, 123456789012ull);
  EXPECT_EQ(h.phase, 0u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(std::memcmp(&out[i], &kValues[i], 8), 0) << i;
}

TEST(Wire, HelloCarriesTheConfigHash) {
  WireHeader h;
  h.kind = MsgKind::hello;
  h.sender = 3;
  h.config_hash = config_hash("[network]\nnodes = 4\n");
  std::vector<unsigned char> b;
  encode<double>(h, nullptr, b);
  EXPECT_EQ(b.size(), kWireHeader + kWireTrailer);
  WireHeader got;
  ASSERT_EQ(decode<double>(b, expect_for(0), got, nullptr), Reject::ok);
  EXPECT_EQ(got.kind, MsgKind::hello);
  EXPECT_EQ(got.config_hash, h.config_hash);
  EXPECT_NE(config_hash("a"), config_hash("b"));
}

TEST(Wire, EveryTruncationIsRejected) {
  const auto b = estimate(1, 9, kValues);
  std::vector<double> out;
  for (std::size_t len = 0; len < b.size(); ++len) {
    const std::vector<unsigned char> cut(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(len));
    const Reject r = decode_d(cut, expect_for(0), out);
    EXPECT_NE(r, Reject::ok) << len;
    // Short of a header: truncated; with a header, the sizes it claims
    // are longer than the message (or, for the hello-sized prefix, the
    // checksum fails).
    if (len < kWireHeader + kWireTrailer) {
      EXPECT_EQ(r, Reject::truncated) << len;
    }
  }
}

TEST(Wire, OversizedAndHugeSizesAreRejected) {
  std::vector<double> out;
  auto b = estimate(1, 9, kValues);
  b.push_back(0);  // one byte more than its sizes say
  EXPECT_EQ(decode_d(b, expect_for(0), out), Reject::oversized);
  // A header that claims 2^32 − 1 values: rejected before any payload read.
  auto huge = estimate(1, 9, kValues);
  const std::uint32_t big = 0xFFFFFFFFu;
  std::memcpy(huge.data() + 28, &big, 4);
  reseal(huge);
  EXPECT_EQ(decode_d(huge, expect_for(0), out), Reject::oversized);
  // Far longer than any valid message.
  std::vector<unsigned char> long_msg(1 << 20, 0);
  EXPECT_EQ(decode_d(long_msg, expect_for(0), out), Reject::oversized);
}

TEST(Wire, HeaderFieldsAreChecked) {
  std::vector<double> out;
  auto magic = estimate(1, 9, kValues);
  magic[0] ^= 0xFF;
  reseal(magic);
  EXPECT_EQ(decode_d(magic, expect_for(0), out), Reject::bad_magic);
  auto version = estimate(1, 9, kValues);
  version[4] = 2;
  reseal(version);
  EXPECT_EQ(decode_d(version, expect_for(0), out), Reject::wrong_version);
  auto kind = estimate(1, 9, kValues);
  kind[6] = 9;
  reseal(kind);
  EXPECT_EQ(decode_d(kind, expect_for(0), out), Reject::bad_kind);
  auto type = estimate(1, 9, kValues);
  type[7] = static_cast<unsigned char>(SampleType::f32);
  reseal(type);
  EXPECT_EQ(decode_d(type, expect_for(0), out), Reject::wrong_type);
  // Sizes of another network (same total, split differently).
  const auto split = estimate(1, 9, kValues, 4, 4);
  EXPECT_EQ(decode_d(split, expect_for(0), out), Reject::wrong_size);
  const auto fewer = estimate(1, 9, std::vector<double>(kValues.begin(), kValues.begin() + 6), 3, 3);
  EXPECT_EQ(decode_d(fewer, expect_for(0), out), Reject::wrong_size);
}

// A message is read only as the sample type it carries: an f64 estimate of
// 8 values is 64 payload bytes, and read as float it would give 16 values
// of garbage (or, with an f32 expectation, pass every size check). Each
// mismatch of message, expectation and T is counted as wrong_type, and
// nothing is written to the values.
TEST(Wire, SampleTypeMustMatchTheDecodersType) {
  const auto f64 = estimate(1, 9, kValues);
  WireHeader h;
  std::vector<float> f(16, -7.f);
  WireExpect as_f32 = expect_for(0);
  as_f32.type = SampleType::f32;
  EXPECT_EQ(decode<float>(f64, as_f32, h, f.data()), Reject::wrong_type);         // message f64, T float
  EXPECT_EQ(decode<float>(f64, expect_for(0), h, f.data()), Reject::wrong_type);  // expectation f64, T float
  for (float v : f) EXPECT_EQ(v, -7.f);
  std::vector<std::int16_t> q(16, 7);
  WireExpect as_q15 = expect_for(0);
  as_q15.type = SampleType::q15;
  EXPECT_EQ(decode<std::int16_t>(f64, as_q15, h, q.data()), Reject::wrong_type);
  for (std::int16_t v : q) EXPECT_EQ(v, 7);
  // An f32 message of the network's sizes, read as double.
  WireHeader hf;
  hf.kind = MsgKind::estimate;
  hf.sender = 1;
  hf.m1 = 5;
  hf.m2 = 3;
  const std::vector<float> fv(8, 0.25f);
  std::vector<unsigned char> f32;
  encode<float>(hf, fv.data(), f32);
  std::vector<double> out;
  EXPECT_EQ(decode_d(f32, expect_for(0), out), Reject::wrong_type);
  for (double v : out) EXPECT_EQ(v, -7.0);
  EXPECT_EQ(decode<float>(f32, as_f32, h, f.data()), Reject::ok);  // the same message, read as what it is
  EXPECT_EQ(f[0], 0.25f);
  // Counted by class.
  RejectCounts counts;
  counts.add(decode<float>(f64, as_f32, h, f.data()));
  EXPECT_EQ(counts.n[static_cast<std::size_t>(Reject::wrong_type)], 1u);
  EXPECT_EQ(counts.total(), 1u);
  EXPECT_STREQ(to_string(Reject::wrong_type), "wrong_type");
}

TEST(Wire, EveryCorruptedByteIsRejected) {
  // A flipped bit anywhere: the checksum (or an earlier check) catches it.
  const auto b = estimate(1, 9, kValues);
  std::vector<double> out;
  for (std::size_t i = 0; i < b.size(); ++i) {
    auto c = b;
    c[i] ^= 0x10;
    EXPECT_NE(decode_d(c, expect_for(0), out), Reject::ok) << "byte " << i;
  }
}

TEST(Wire, NonFinitePayloadsAreRejected) {
  std::vector<double> out;
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()}) {
    auto v = kValues;
    v[6] = bad;
    EXPECT_EQ(decode_d(estimate(1, 9, v), expect_for(0), out), Reject::non_finite);
  }
}

TEST(Wire, SendersAndTargetsAreChecked) {
  std::vector<double> out;
  EXPECT_EQ(decode_d(estimate(2, 9, kValues), expect_for(0), out), Reject::unknown_sender);  // no neighbour
  EXPECT_EQ(decode_d(estimate(7, 9, kValues), expect_for(0), out), Reject::unknown_sender);  // no such node
  EXPECT_EQ(decode_d(estimate(0, 9, kValues), expect_for(0), out), Reject::unknown_sender);  // itself
  auto other = estimate(1, 9, kValues);
  const std::uint32_t target = 3;
  std::memcpy(other.data() + 12, &target, 4);
  reseal(other);
  EXPECT_EQ(decode_d(other, expect_for(0), out), Reject::wrong_target);
  EXPECT_EQ(decode_d(other, expect_for(3), out), Reject::ok);  // node 3 takes what is addressed to it
}

TEST(Wire, RandomBytesNeverDecode) {
  std::mt19937_64 rng(42);
  std::vector<double> out;
  RejectCounts counts;
  for (int i = 0; i < 20000; ++i) {
    std::vector<unsigned char> b(rng() % 200);
    for (auto& c : b) c = static_cast<unsigned char>(rng());
    if (i % 2 && b.size() >= 4) std::memcpy(b.data(), &kWireMagic, 4);  // past the magic check too
    const Reject r = decode_d(b, expect_for(0), out);
    ASSERT_NE(r, Reject::ok);
    counts.add(r);
  }
  EXPECT_EQ(counts.total(), 20000u);
}
